import math

import pytest
from hypothesis import given, settings, strategies as st

from pecc_ros1.energy import EnergyMeter, integrate_trapezoid_j


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(st.floats(0.001, 0.5), st.floats(0.0, 100.0)), min_size=2, max_size=60))
def test_meter_equals_the_trapezoid_of_each_rail(steps):
    meter = EnergyMeter(['a', 'b'], stale_after_s=1.0)
    stamps, powers, t = [], [], 0.0
    for dt, power in steps:
        t += dt
        stamps.append(t)
        powers.append(power)
        meter.add_sample('a', t, power)
        meter.add_sample('b', t, 2 * power)
    expected = 3 * integrate_trapezoid_j(stamps, powers)
    assert meter.energy_j == pytest.approx(expected, rel=1e-9, abs=1e-9)
    assert meter.estimated_energy_j == 0.0


def test_rails_on_their_own_timestamps():
    meter = EnergyMeter(['cpu', 'motors'])
    for k in range(11):  # 10 W for 1 s at 10 Hz
        meter.add_sample('cpu', k * 0.1, 10.0)
    for k in range(3):  # 20 W for 1 s at 2 Hz
        meter.add_sample('motors', 0.05 + k * 0.5, 20.0)
    assert meter.energy_j == pytest.approx(10.0 + 20.0)
    assert meter.total_power_w() == pytest.approx(30.0)


@pytest.mark.parametrize('bad', [float('nan'), float('inf'), -1.0, 1e6])
def test_impossible_samples_are_dropped_and_counted(bad):
    meter = EnergyMeter(['a'], max_power_w=500.0)
    meter.add_sample('a', 0.0, 10.0)
    assert not meter.add_sample('a', 0.5, bad)
    meter.add_sample('a', 1.0, 10.0)
    assert meter.energy_j == pytest.approx(10.0)
    assert meter.counters()['a']['dropped_invalid'] == 1


def test_a_repeated_stamp_updates_the_power_without_time_passing():
    meter = EnergyMeter(['a'])
    meter.add_sample('a', 0.0, 10.0)
    assert meter.add_sample('a', 0.0, 20.0)
    meter.add_sample('a', 1.0, 20.0)
    assert meter.energy_j == pytest.approx(20.0)
    assert meter.counters()['a']['dropped_out_of_order'] == 0


def test_out_of_order_samples_are_dropped_and_a_clock_restart_is_survived():
    meter = EnergyMeter(['a'])
    meter.add_sample('a', 10.0, 10.0)
    meter.add_sample('a', 11.0, 10.0)
    assert not meter.add_sample('a', 10.9, 10.0)
    assert meter.counters()['a']['dropped_out_of_order'] == 1
    assert meter.observe_clock(11.0) is False
    assert meter.observe_clock(0.0) is True  # the owner's clock restarted (bag loop, sim reset)
    assert meter.add_sample('a', 0.0, 10.0)
    meter.add_sample('a', 1.0, 10.0)
    assert meter.energy_j == pytest.approx(20.0)
    assert meter.counters()['a']['clock_resets'] == 1


def test_stale_rail_is_estimated_then_resumes():
    meter = EnergyMeter(['cpu', 'motors'], stale_after_s=0.5)
    for k in range(11):
        meter.add_sample('cpu', k * 0.1, 10.0)
        meter.add_sample('motors', k * 0.1, 30.0)
    assert meter.energy_j == pytest.approx(40.0)
    # motors goes silent from t=1.0; cpu keeps reporting.
    t = 1.0
    while t < 3.0 - 1e-9:
        t += 0.1
        meter.add_sample('cpu', t, 10.0)
        stale = meter.update(t, estimated_total_power_w=40.0)
    assert stale == ['motors']
    assert meter.stale_rails() == ['motors']
    # Estimated share of motors: 30/40 of 40 W = 30 W from its last sample (t=1.0) to 3.0.
    assert meter.estimated_energy_j == pytest.approx(60.0, rel=1e-6)
    assert meter.total_power_w(40.0) == pytest.approx(10.0 + 30.0)
    # Data returns: metering resumes, no double counting of the estimated stretch.
    meter.add_sample('motors', 3.0, 30.0)
    meter.add_sample('motors', 4.0, 30.0)
    for k in range(1, 11):
        meter.add_sample('cpu', 3.0 + k * 0.1, 10.0)
    assert meter.stale_rails() == []
    assert meter.energy_j == pytest.approx(4.0 * 40.0, rel=1e-6)
    assert meter.counters()['motors']['stale_periods'] == 1


def test_stale_without_estimate_uses_the_last_value():
    meter = EnergyMeter(['a'], stale_after_s=0.5)
    meter.add_sample('a', 0.0, 5.0)
    meter.update(2.0)
    assert meter.energy_j == pytest.approx(10.0)


def test_configuration_errors():
    with pytest.raises(ValueError):
        EnergyMeter([])
    with pytest.raises(ValueError):
        EnergyMeter(['a', 'a'])
    assert math.isclose(EnergyMeter(['a']).energy_j, 0.0)


# ---------------------------------------------------------------------- rails never heard from
def run(meter, start_s, end_s, live, estimated_total_power_w=None, dt_s=0.1):
    """Samples on the live rails {name: W} and an update every dt_s; returns the last stale list."""
    stale = []
    k = 0
    while start_s + k * dt_s <= end_s + 1e-9:
        t = start_s + k * dt_s
        for name, power_w in live.items():
            meter.add_sample(name, t, power_w)
        stale = meter.update(t, estimated_total_power_w)
        k += 1
    return stale


def test_a_rail_never_heard_from_is_stale_after_stale_after_s_since_metering_started():
    meter = EnergyMeter(['cpu', 'motors'], stale_after_s=0.5)
    # Metering starts at the first update (t = 100 s, not t = 0): silent for 0.4 s is not yet stale.
    assert run(meter, 100.0, 100.4, {'cpu': 10.0}, 30.0) == []
    assert meter.stale_rails() == [] and meter.never_seen_rails() == ['motors']
    assert run(meter, 100.5, 102.0, {'cpu': 10.0}, 30.0) == ['motors']
    assert meter.stale_rails() == ['motors']
    assert meter.counters()['motors']['stale_periods'] == 1
    # No measured share: it is charged the prediction minus the live rails, 30 - 10 = 20 W, from the
    # start of metering (it has been silent since then).
    assert meter.estimated_energy_j == pytest.approx(20.0 * 2.0, rel=1e-9)
    assert meter.rails['motors'].estimated_energy_j == pytest.approx(40.0, rel=1e-9)
    assert meter.energy_j == pytest.approx(10.0 * 2.0 + 40.0, rel=1e-9)
    assert meter.total_power_w(30.0) == pytest.approx(30.0)


def test_the_silent_share_is_clipped_at_zero_and_split_among_the_silent_rails():
    meter = EnergyMeter(['cpu', 'gpu', 'motors', 'fan'], stale_after_s=0.5)
    run(meter, 0.0, 1.0, {'cpu': 10.0, 'gpu': 4.0}, 30.0)
    assert meter.stale_rails() == ['fan', 'motors']
    assert meter.total_power_w(30.0) == pytest.approx(30.0)
    assert meter.rails['motors'].estimated_energy_j == pytest.approx((30.0 - 14.0) / 2.0 * 1.0, rel=1e-9)
    assert meter.rails['fan'].estimated_energy_j == pytest.approx(8.0, rel=1e-9)
    # The live rails draw more than the prediction: nothing is left for the silent ones.
    before_j = meter.estimated_energy_j
    run(meter, 1.1, 2.0, {'cpu': 25.0, 'gpu': 10.0}, 30.0)
    assert meter.estimated_energy_j == pytest.approx(before_j, abs=1e-9)
    assert meter.total_power_w(30.0) == pytest.approx(35.0)


def test_a_silent_rail_counts_what_a_stale_reporting_rail_is_charged():
    meter = EnergyMeter(['cpu', 'gpu', 'motors'], stale_after_s=0.5)
    run(meter, 0.0, 1.0, {'cpu': 10.0, 'gpu': 5.0}, 30.0)
    # gpu (a third of the measured 15 W) goes silent too: 1/3 of 30 W; motors gets 30 - 10 - 10 W.
    run(meter, 1.1, 3.0, {'cpu': 10.0}, 30.0)
    assert meter.stale_rails() == ['gpu', 'motors']
    assert meter.total_power_w(30.0) == pytest.approx(10.0 + 10.0 + 10.0)


def test_without_a_prediction_a_silent_rail_is_flagged_at_zero_watts():
    meter = EnergyMeter(['cpu', 'motors'], stale_after_s=0.5)
    run(meter, 0.0, 2.0, {'cpu': 10.0})
    assert meter.stale_rails() == ['motors']
    assert meter.estimated_energy_j == 0.0
    assert meter.energy_j == pytest.approx(20.0, rel=1e-9)


def test_the_first_sample_of_a_silent_rail_resumes_metering_without_double_counting():
    meter = EnergyMeter(['cpu', 'motors'], stale_after_s=0.5)
    run(meter, 0.0, 2.0, {'cpu': 10.0}, 30.0)
    estimated_j = meter.estimated_energy_j
    assert estimated_j == pytest.approx(40.0, rel=1e-9)
    # motors' first sample comes 0.05 s after the last update: that bit at its own power, then measured.
    assert meter.add_sample('motors', 2.05, 24.0)
    assert meter.stale_rails() == []
    assert meter.never_seen_rails() == []
    run(meter, 2.1, 4.0, {'cpu': 10.0, 'motors': 24.0}, 30.0)
    assert meter.stale_rails() == []
    assert meter.estimated_energy_j == pytest.approx(estimated_j, abs=1e-9)
    assert meter.rails['motors'].measured_energy_j == pytest.approx(24.0 * (4.0 - 2.0), rel=1e-9)
    assert meter.energy_j == pytest.approx(10.0 * 4.0 + 40.0 + 24.0 * 2.0, rel=1e-9)
    assert meter.counters()['motors']['stale_periods'] == 1


def test_a_clock_restart_restarts_the_silence_of_a_rail_never_heard_from():
    meter = EnergyMeter(['cpu', 'motors'], stale_after_s=0.5)
    run(meter, 50.0, 52.0, {'cpu': 10.0}, 30.0)
    assert meter.stale_rails() == ['motors']
    estimated_j = meter.estimated_energy_j
    # A bag loops back to t = 0: motors is silent again from the new start, not from t = 50.
    meter.add_sample('cpu', 0.0, 10.0)
    assert meter.update(0.0, 30.0) == []
    assert meter.stale_rails() == []
    assert run(meter, 0.1, 1.0, {'cpu': 10.0}, 30.0) == ['motors']
    assert meter.estimated_energy_j == pytest.approx(estimated_j + 20.0 * 1.0, rel=1e-9)
    assert meter.counters()['motors']['stale_periods'] == 2


def test_the_ledger_counts_a_silent_rail_as_estimated_energy(xavier_profile, tmp_path):
    from pecc_ros1.controller import TaskController
    from pecc_ros1.policy import Settings
    controller = TaskController(xavier_profile, Settings(mode='fixed', fixed_f_hz=2.2656e9, fixed_s_max_mps=1.0),
                                ['cpu', 'motors'], stale_after_s=0.5, ledger_path=str(tmp_path / 'ledger.jsonl'))
    controller.on_plan([(0.0, 0.0), (100.0, 0.0)])
    controller.on_pose(0.0, 0.0)
    controller.start_task('silent', 0.0)
    t, predicted_w = 0.0, None
    while t <= 3.0 + 1e-9:
        controller.on_rail_sample('cpu', t, 10.0)
        decision = controller.tick(t)
        if decision is not None:
            controller.mark_applied(decision)
            predicted_w = decision.power_w
        t += 0.1
    status = controller.status(3.0)
    assert status['sensor_stale']
    assert status['power_w'] == pytest.approx(predicted_w)
    record = controller.end_task(3.0, 'succeeded')
    # Stale from t = 0.5, estimated from t = 0 (the first update): prediction minus cpu's 10 W. The
    # first tick, at t = 0, had no pair applied yet; the pair is in force from then on.
    assert predicted_w > 10.0
    assert record['estimated_energy_j'] == pytest.approx((predicted_w - 10.0) * 3.0, rel=1e-6)
    assert record['energy_j'] == pytest.approx(10.0 * 3.0 + record['estimated_energy_j'], rel=1e-6)
    assert record['rails']['motors']['stale_periods'] == 1


def test_a_first_sample_grace_delays_the_flag_not_the_charge():
    """Publishers connect a moment after the meter's owner starts: a rail never heard from is flagged only
    after stale_after_s + first_sample_grace_s, then charged from the start of metering all the same."""
    meter = EnergyMeter(['cpu', 'motors'], stale_after_s=0.5, first_sample_grace_s=2.0)
    assert run(meter, 0.0, 2.4, {'cpu': 10.0}, 30.0) == []
    assert meter.estimated_energy_j == 0.0
    assert run(meter, 2.5, 3.0, {'cpu': 10.0}, 30.0) == ['motors']
    assert meter.rails['motors'].estimated_energy_j == pytest.approx(20.0 * 3.0, rel=1e-9)
    # A rail that did report goes stale after stale_after_s alone: the grace is for the first sample only.
    meter.add_sample('motors', 3.05, 20.0)
    assert run(meter, 3.1, 3.5, {'cpu': 10.0}, 30.0) == []
    assert run(meter, 3.6, 3.7, {'cpu': 10.0}, 30.0) == ['motors']
