"""The simulated drive on its own: re-arm pulses, the watchdog's release and brake, exact energy, windows."""
import math

import pytest

from pecc_ros1.sim import compute
from pecc_ros1.sim.drive import (PHASE_BRAKE, PHASE_COAST, PHASE_DRIVE, PHASE_STOPPED, MotorDrive, RailEnergy,
                                 SpeedSamples, time_to_cover_s)
from pecc_ros1.sim.params import DEFAULT_PARAMS

PARAMS = DEFAULT_PARAMS


def _drive_until(drive, now_s, until_s, max_piece_s=math.inf):
    """Advance the drive alone from now_s to until_s event by event, as AgrSim does; the new now_s."""
    while now_s < until_s - 1e-9:
        accel_mps2, ramp_left_s = drive.acceleration()
        next_s = min(until_s, now_s + max_piece_s, now_s + ramp_left_s, drive.next_event_s(now_s))
        tau_s = max(next_s - now_s, 0.0)
        distance_m = drive.speed_mps * tau_s + 0.5 * accel_mps2 * tau_s * tau_s
        drive.move(now_s, tau_s, accel_mps2, ramp_left_s, distance_m)
        now_s += tau_s
        drive.handle_events(now_s)
    return now_s


def test_a_command_from_standstill_rearms_with_the_breakaway_pulse():
    drive = MotorDrive()
    assert drive.phase == PHASE_STOPPED and drive.power_w(0.0) == PARAMS.motor_standby_w
    drive.command(1.0, 0.0)
    pulse_w = (PARAMS.rearm_energy_j + PARAMS.breakaway_energy_j) / PARAMS.restart_pulse_s
    assert drive.phase == PHASE_DRIVE and drive.rearms == 1
    assert drive.power_w(0.0) == pytest.approx(PARAMS.motor_energized_w + pulse_w)
    assert drive.next_event_s(0.0) == PARAMS.restart_pulse_s
    drive.command(1.0, 0.1)   # armed already: no new pulse
    assert drive.rearms == 1


def test_the_watchdog_releases_brakes_and_stops_the_robot():
    drive = MotorDrive()
    drive.command(1.2, 0.0)
    now_s = _drive_until(drive, 0.0, 0.5)
    assert drive.phase == PHASE_DRIVE and drive.speed_mps == pytest.approx(0.5 * PARAMS.acc_lim_mps2)
    now_s = _drive_until(drive, now_s, PARAMS.watchdog_release_s)
    assert drive.phase == PHASE_COAST and drive.watchdog_releases == 1
    coast_mps = drive.speed_mps
    now_s = _drive_until(drive, now_s, PARAMS.watchdog_brake_s)
    braking_mps = drive.speed_mps
    assert drive.phase == PHASE_BRAKE and 0.0 < braking_mps < coast_mps
    now_s = _drive_until(drive, now_s, now_s + 0.9 * braking_mps / PARAMS.brake_decel_mps2)
    assert drive.phase == PHASE_BRAKE and drive.speed_mps > 0.0
    now_s = _drive_until(drive, now_s, PARAMS.watchdog_brake_s + braking_mps / PARAMS.brake_decel_mps2)
    assert drive.phase == PHASE_STOPPED and drive.speed_mps == 0.0 and drive.full_stops == 1
    now_s = _drive_until(drive, now_s, 5.0)
    assert drive.released_time_s == pytest.approx(5.0 - PARAMS.watchdog_release_s)   # standing counts too
    assert drive.power_w(now_s) == PARAMS.motor_standby_w
    drive.command(1.0, now_s)
    assert drive.phase == PHASE_DRIVE and drive.rearms == 2


def test_motor_energy_is_exact_over_a_piece_and_the_integral_of_power():
    whole, pieces = MotorDrive(), MotorDrive()
    for drive in (whole, pieces):
        drive.command(1.5, 0.0)
    _drive_until(whole, 0.0, 0.8)
    _drive_until(pieces, 0.0, 0.8, max_piece_s=0.001)
    assert whole.speed_mps == pytest.approx(pieces.speed_mps, abs=1e-9)
    assert whole.energy_j == pytest.approx(pieces.energy_j, rel=1e-9)
    sampled, now_s, integral_j = MotorDrive(), 0.0, 0.0
    sampled.command(1.5, 0.0)
    while now_s < 0.8 - 1e-9:
        power_w = sampled.power_w(now_s)
        next_s = _drive_until(sampled, now_s, now_s + 0.0005)
        integral_j += power_w * (next_s - now_s)
        now_s = next_s
    assert integral_j == pytest.approx(whole.energy_j, rel=2e-3)


def test_rail_energy_windows_give_mean_powers():
    drive = MotorDrive()
    rails = RailEnergy(drive, 1.5e9, 1.0)
    static_w, static_total_w = compute.static_rails_w(1.5e9, 1.0)
    drive.command(1.0, 0.0)
    rails.begin_window(0.0)
    rails.add_static(0.6)
    _drive_until(drive, 0.0, 0.6)
    rails.end_window(0.6)
    means_w = rails.window_mean_w
    assert set(means_w) == set(compute.RAILS)
    for rail, power_w in static_w.items():
        assert means_w[rail] == pytest.approx(power_w)
    assert means_w[compute.MOTOR_RAIL] == pytest.approx(drive.energy_j / 0.6)
    assert rails.total_j == pytest.approx(static_total_w * 0.6 + drive.energy_j)
    assert sum(rails.rail_energy_j(0.6).values()) == pytest.approx(rails.total_j)
    rails.begin_window(0.6)
    rails.end_window(0.6)
    assert rails.window_mean_w is None
    rails.set_pair(2.2656e9, 1.0, 0.6)
    assert rails.power_w(0.6) > static_total_w + drive.power_w(0.6)


@pytest.mark.parametrize('speed_mps,accel_mps2', [(1.0, 0.0), (0.2, 1.5), (1.4, -2.0)])
def test_time_to_cover_inverts_the_distance(speed_mps, accel_mps2):
    tau_s = time_to_cover_s(0.3, speed_mps, accel_mps2, 10.0)
    assert speed_mps * tau_s + 0.5 * accel_mps2 * tau_s * tau_s == pytest.approx(0.3)
    assert time_to_cover_s(5.0, 1.0, -2.0, 10.0) == 10.0      # stops before: never covered
    assert time_to_cover_s(0.0, 1.0, 0.0, 10.0) == 0.0


def test_speed_samples_count_only_the_moving_time():
    samples = SpeedSamples(0.05)
    samples.add(1.0, 0.0, 1.0)       # a ramp: 21 pieces below 0.05 m/s each, the first (0.024 m/s) not moving
    samples.add(2.0, 0.5, 0.5)       # cruising
    samples.add(3.0, 0.0, 0.0)       # standing
    assert sum(samples.durations_s) == pytest.approx(20.0 / 21.0 + 2.0)
    assert min(samples.speeds_mps) > 0.05 and samples.speeds_mps[-1] == 0.5
