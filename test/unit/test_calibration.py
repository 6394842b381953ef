"""The online calibrations: one J/m ratio, the per-pair route model, and the plan-growth estimate."""
import math

import numpy as np
import pytest

from pecc_ros1.calibration import (PRIOR_SPREAD, PRIOR_SPREAD_CHUNKS, PerMetreCalibration, PerMetreSpread,
                                   PlanGrowth, RouteEnergyModel, STARTUP_MAX_M, normal_quantile,
                                   profile_time_per_m)
from pecc_ros1.profile import Profile

CAPS_MPS = [0.4, 0.5, 1.0, 2.0]
F_HZ = [1.0e9, 2.0e9]


def flat_profile(avg_speed=None):
    """Power 10 W at 1 GHz and 20 W at 2 GHz, whatever the cap; RD 0."""
    power = np.array([[10.0] * len(CAPS_MPS), [20.0] * len(CAPS_MPS)])
    extra = {'avg_speed_mps': np.asarray(avg_speed)} if avg_speed is not None else None
    return Profile(F_HZ, CAPS_MPS, power, np.zeros_like(power), extra=extra)


def pair(profile, f_hz, s_mps):
    i, j = profile.index_of(f_hz, s_mps)
    return i * profile.s_max_mps.size + j


def drive(model, stretches, pair_index, start=(0.0, 0.0, 0.0), tick_s=0.2):
    """Feed ticks: stretches of (duration_s, speed_mps, power_w); returns the final (t, d, e)."""
    t, d, e = start
    model.observe(t, d, e, pair_index)
    for duration_s, speed_mps, power_w in stretches:
        for _ in range(int(round(duration_s / tick_s))):
            t, d, e = t + tick_s, d + speed_mps * tick_s, e + power_w * tick_s
            model.observe(t, d, e, pair_index)
    return t, d, e


def test_per_metre_ratio_after_min_distance():
    calibration = PerMetreCalibration(min_distance_m=5.0)
    calibration.start(0.0, 0.0)
    assert calibration.advance(30.0, 2.0, 10.0) == 1.0  # 2 m: too little data
    assert calibration.advance(90.0, 6.0, 10.0) == pytest.approx(1.5)  # 90 J for 60 J predicted
    calibration.advance(95.0, 8.0, None)  # metres without a pair: not counted
    assert calibration.ratio == pytest.approx(1.5)


def test_profile_time_per_metre_uses_the_average_speed_column():
    assert np.allclose(profile_time_per_m(flat_profile()), 1.0 / np.tile(CAPS_MPS, 2))
    speeds = [[0.4, 0.5, 0.9, 1.0], [0.4, 0.5, 0.9, 0.0]]  # 0: never moved, falls back to the cap
    tau = profile_time_per_m(flat_profile(speeds))
    assert tau[pair(flat_profile(), 1e9, 2.0)] == pytest.approx(1.0)
    assert tau[pair(flat_profile(), 2e9, 2.0)] == pytest.approx(0.5)


def test_route_model_without_data_is_the_profile():
    profile = flat_profile()
    model = RouteEnergyModel(profile)
    assert np.allclose(model.j_per_m(), profile.pair_power_w / profile.pair_s_max_mps)
    assert model.power_ratio() == 1.0


def test_route_model_at_the_cap_on_a_free_route_predicts_the_profile():
    profile = flat_profile()
    model = RouteEnergyModel(profile, prior_distance_m=0.0, prior_time_s=0.0)
    index = pair(profile, 1e9, 1.0)
    drive(model, [(10.0, 1.0, 10.0)], index)
    assert np.allclose(model.time_per_m(), 1.0 / profile.pair_s_max_mps)
    assert np.allclose(model.j_per_m(), profile.pair_power_w / profile.pair_s_max_mps)


def test_route_model_learns_where_the_route_limits_the_speed():
    profile = flat_profile()
    model = RouteEnergyModel(profile, prior_distance_m=0.0, prior_time_s=0.0)
    index = pair(profile, 1e9, 1.0)
    # 5 m at the cap, then 5 m held at 0.5 m/s by the route (corners, obstacles).
    drive(model, [(5.0, 1.0, 10.0), (10.0, 0.5, 10.0)], index)
    tau = dict(zip(CAPS_MPS, model.time_per_m_by_cap()))
    assert tau[0.4] == pytest.approx(1.0 / 0.4)              # slower than every stretch: the cap binds
    assert tau[0.5] == pytest.approx(0.5 * 2.0 + 0.5 * 2.0)  # 0.5 m/s everywhere
    assert tau[1.0] == pytest.approx(0.5 * 1.0 + 0.5 * 2.0)  # what was driven
    assert tau[2.0] == pytest.approx(0.5 * 0.5 + 0.5 * 2.0)  # only the free half gets faster
    # A fast cap loses much more to the route than a slow one: a single ratio could not say so.
    ratio = model.time_per_m_by_cap() * np.asarray(CAPS_MPS)
    assert ratio[-1] > ratio[2] > ratio[1] == pytest.approx(ratio[0]) == pytest.approx(1.0)


def test_route_model_power_ratio_and_prior_blend():
    profile = flat_profile()
    index = pair(profile, 2e9, 1.0)
    exact = RouteEnergyModel(profile, prior_distance_m=0.0, prior_time_s=0.0)
    drive(exact, [(20.0, 1.0, 24.0)], index)  # 1.2 x the profile's 20 W
    assert exact.power_ratio() == pytest.approx(1.2)
    assert exact.j_per_m()[index] == pytest.approx(24.0)
    assert exact.j_per_m()[pair(profile, 1e9, 0.5)] == pytest.approx(1.2 * 10.0 / 0.5)
    blended = RouteEnergyModel(profile, prior_time_s=5.0)
    drive(blended, [(20.0, 1.0, 24.0)], index)
    assert blended.power_ratio() == pytest.approx((20 * 24.0 + 5 * 20.0) / (20 * 20.0 + 5 * 20.0))


def test_route_model_believes_a_dearer_robot_within_seconds_by_default():
    # A robot that draws 1.2 x its profile: two seconds at its cap must show most of that. With the
    # old prior of 5 s the ratio was still 1.06 here, and the first decisions spent as if it were 1.
    profile = flat_profile()
    index = pair(profile, 2e9, 1.0)
    model = RouteEnergyModel(profile)
    drive(model, [(2.0, 1.0, 24.0)], index)
    assert model.power_ratio() == pytest.approx(1.2, abs=0.03)


def test_route_model_starts_from_a_carried_ratio_and_hands_on_only_a_measured_one():
    profile = flat_profile()
    index = pair(profile, 2e9, 1.0)
    model = RouteEnergyModel(profile, prior_time_s=5.0, power_ratio_prior=1.3)
    assert model.power_ratio() == pytest.approx(1.3)          # nothing measured: the carried ratio
    drive(model, [(5.0, 1.0, 24.0)], index)                   # 5 s at 1.2 x, against 5 s of prior at 1.3
    assert model.power_ratio() == pytest.approx(1.25)
    assert model.measured_power_ratio() is None               # under CARRY_MIN_TIME_S: nothing to carry
    drive(model, [(10.0, 1.0, 24.0)], index, start=(5.0, 5.0, 120.0))
    assert model.measured_power_ratio() == pytest.approx(1.2)  # the measurements alone
    assert RouteEnergyModel(profile, power_ratio_prior=float('nan')).power_ratio() == 1.0


def test_route_model_skips_the_standing_start():
    profile = flat_profile()
    model = RouteEnergyModel(profile, prior_distance_m=0.0, prior_time_s=0.0)
    index = pair(profile, 1e9, 1.0)
    # 2 s standing (first latency) at 30 W, then at the cap at 10 W: only the cruise is learnt.
    drive(model, [(2.0, 0.0, 30.0), (10.0, 1.0, 10.0)], index)
    assert model.distance_m == pytest.approx(10.0)
    assert model.power_ratio() == pytest.approx(1.0)
    assert model.time_per_m()[index] == pytest.approx(1.0)


def test_route_model_learns_a_route_that_never_lets_the_robot_reach_its_cap():
    profile = flat_profile()
    model = RouteEnergyModel(profile, prior_distance_m=0.0, prior_time_s=0.0)
    index = pair(profile, 1e9, 2.0)
    drive(model, [(10.0, 0.5, 10.0)], index)  # 5 m, always held at 0.5 m/s
    assert model.distance_m == pytest.approx(5.0 - STARTUP_MAX_M, abs=0.11)
    assert model.time_per_m()[index] == pytest.approx(2.0)


def test_route_model_keeps_the_profiles_stop_and_go_penalty():
    # At 1 GHz and 2 m/s the profiled robot averaged 1 m/s (stop-and-go), at 2 GHz 2 m/s.
    speeds = [[0.4, 0.5, 1.0, 1.0], [0.4, 0.5, 1.0, 2.0]]
    profile = flat_profile(speeds)
    model = RouteEnergyModel(profile, prior_distance_m=0.0, prior_time_s=0.0)
    drive(model, [(10.0, 1.0, 20.0)], pair(profile, 2e9, 1.0))
    tau = model.time_per_m()
    assert tau[pair(profile, 2e9, 2.0)] == pytest.approx(0.5)
    assert tau[pair(profile, 1e9, 2.0)] == pytest.approx(1.0)


def test_route_model_ignores_intervals_without_a_pair_or_time():
    model = RouteEnergyModel(flat_profile())
    model.observe(0.0, 0.0, 0.0, None)
    model.observe(1.0, 1.0, 10.0, None)
    model.observe(1.0, 1.5, 12.0, 0)  # no time elapsed
    assert model.distance_m == 0.0 and model.measured_j == 0.0


def test_plan_growth_prior_then_detours():
    growth = PlanGrowth(prior_detours=0.5, prior_span_m=30.0, prior_detour_m=6.0, detour_min_m=1.0)
    growth.observe(0.0, 100.0)
    assert growth.detour_rate_per_m() == pytest.approx(0.5 / 30.0)
    assert growth.expected_extra_m(100.0) == pytest.approx(100.0 * 6.0 * 0.5 / 30.0)
    growth.observe(10.0, 90.0)    # on plan
    growth.observe(20.0, 88.0)    # +8 m: a detour
    growth.observe(30.0, 78.5)    # +0.5 m: small growth
    growth.observe(40.0, 66.0)    # shorter: ignored
    assert growth.detours == 1 and growth.detour_growth_m == pytest.approx(8.0)
    assert growth.small_growth_m == pytest.approx(0.5)
    rate = 1.5 / 70.0
    length = (8.0 + 6.0) / 2.0
    assert growth.detour_rate_per_m() == pytest.approx(rate)
    assert growth.detour_length_m() == pytest.approx(length)
    assert growth.expected_extra_m(50.0) == pytest.approx((rate * length + 0.5 / 40.0) * 50.0)
    assert growth.tail_reserve_m(50.0, 2.0) == pytest.approx(2.0 * length * math.sqrt(rate * 50.0))
    assert growth.tail_reserve_m(0.0, 2.0) == 0.0


def test_plan_growth_one_early_detour_barely_moves_the_default_prior():
    # The default prior carries the weight of many metres: a detour met in the first metres must not
    # multiply the detours expected on the rest of the route (it held PECC-cal at its cheapest pair).
    growth = PlanGrowth()
    growth.observe(0.0, 71.0)
    prior_rate = growth.detour_rate_per_m()
    growth.observe(2.7, 78.3)     # +10 m: a detour 2.7 m into the task
    assert growth.detours == 1
    assert prior_rate < growth.detour_rate_per_m() < 1.5 * prior_rate


def test_plan_growth_ignores_unknown_distances():
    growth = PlanGrowth()
    growth.observe(0.0, None)
    growth.observe(1.0, float('nan'))
    assert growth.length_m is None and growth.detours == 0


def spread_drive(spread, profile, index, ratios, chunk_m=5.0, tick_m=0.5):
    """Feed stretches of chunk_m, each measured at ratio x the profile's raw J/m of pair index."""
    raw = float(profile.pair_power_w[index]) / float(profile.pair_s_max_mps[index])
    d = e = 0.0
    spread.observe(d, e, index)
    for ratio in ratios:
        for _ in range(int(round(chunk_m / tick_m))):
            d, e = d + tick_m, e + ratio * raw * tick_m
            spread.observe(d, e, index)


def test_per_metre_spread_is_the_prior_until_stretches_are_measured():
    profile = flat_profile()
    spread = PerMetreSpread(profile, chunk_m=5.0, prior_spread=0.05, prior_chunks=4.0)
    assert spread.relative_spread() == pytest.approx(0.05)
    assert spread.energy_spread_m(100.0) == pytest.approx(0.05 * 100.0 * math.sqrt(1.0 / 4.0 + 5.0 / 100.0))
    assert spread.energy_spread_m(0.0) == 0.0
    spread.observe(0.0, 0.0, None)  # no pair in force: nothing is measured
    spread.observe(10.0, 100.0, None)
    assert spread.ratios == []


def test_per_metre_spread_learns_a_steady_and_a_varying_route():
    profile = flat_profile()
    index = pair(profile, 1.0e9, 1.0)
    steady, varying = PerMetreSpread(profile), PerMetreSpread(profile)
    spread_drive(steady, profile, index, [1.2] * 20)
    spread_drive(varying, profile, index, [0.9, 1.5] * 10)
    assert len(steady.ratios) == 20 and steady.ratios[0] == pytest.approx(1.2)
    # A steady J/m (whatever its level) shrinks the spread below the prior; a varying one raises it.
    assert steady.relative_spread() < 0.5 * PRIOR_SPREAD < varying.relative_spread()
    relative = np.array([0.9, 1.5] * 10) / 1.2 - 1.0
    expected = math.sqrt((PRIOR_SPREAD_CHUNKS * PRIOR_SPREAD ** 2 + (relative ** 2).sum()) / (PRIOR_SPREAD_CHUNKS + 19))
    assert varying.relative_spread() == pytest.approx(expected)
    # More stretches measured: the mean is better known, the energy still to spend less uncertain.
    assert steady.energy_spread_m(50.0) < PerMetreSpread(profile).energy_spread_m(50.0)


@pytest.mark.parametrize('p, z', [(0.5, 0.0), (0.975, 1.959964), (0.8, 0.841621), (0.01, -2.326348)])
def test_normal_quantile(p, z):
    assert normal_quantile(p) == pytest.approx(z, abs=1e-5)


@pytest.mark.parametrize('p', [0.0, 1.0, -0.1, float('nan')])
def test_normal_quantile_rejects_what_is_not_a_probability(p):
    with pytest.raises(ValueError, match='normal_quantile'):
        normal_quantile(p)
