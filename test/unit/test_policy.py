import math

import numpy as np
import pytest

from pecc_ros1 import calibration
from pecc_ros1.decide import choose_ee, choose_pecc
from pecc_ros1.policy import MODES, ControlState, Settings, make_policy


def state(now_s, budget_j=3000.0, consumed_j=0.0, remaining_m=100.0, travelled_m=0.0):
    return ControlState(now_s, budget_j, consumed_j, remaining_m, travelled_m)


def test_every_mode_has_a_policy(xavier_profile):
    for mode in MODES:
        assert make_policy(xavier_profile, Settings(mode=mode)).name == mode
    with pytest.raises(ValueError):
        Settings(mode='turbo')


def test_off_never_decides(xavier_profile):
    policy = make_policy(xavier_profile, Settings(mode='off'))
    assert policy.update(state(0)) is None and policy.update(state(100)) is None


def test_fixed_and_ee_decide_once(xavier_profile):
    fixed = make_policy(xavier_profile, Settings(mode='fixed', fixed_f_hz=1.5e9, fixed_s_max_mps=1.0))
    first = fixed.update(state(0))
    assert first.s_max_mps == pytest.approx(1.0) and first.f_hz == xavier_profile.f_hz[5]
    assert fixed.update(state(50)) is None
    ee = make_policy(xavier_profile, Settings(mode='ee', rd_des_m=0.5))
    assert ee.update(state(0)).pair_index == choose_ee(xavier_profile, 0.5).pair_index
    assert ee.update(state(50)) is None


def test_fixed_defaults_to_the_fastest_pair(xavier_profile):
    decision = make_policy(xavier_profile, Settings(mode='fixed')).update(state(0))
    assert decision.f_hz == xavier_profile.f_max_hz and decision.s_max_mps == xavier_profile.s_max_limit_mps


def test_pecc0_waits_for_a_distance_then_decides_once(xavier_profile):
    policy = make_policy(xavier_profile, Settings(mode='pecc0', rd_des_m=0.5))
    assert policy.update(state(0, remaining_m=None)) is None
    decision = policy.update(state(1, budget_j=2500.0, remaining_m=100.0))
    assert decision.pair_index == choose_pecc(xavier_profile, 0.5, 25.0).pair_index
    assert policy.update(state(30, consumed_j=2000.0, remaining_m=10.0)) is None


def test_pecc_delta_redecides_every_delta_with_the_energy_left(xavier_profile):
    policy = make_policy(xavier_profile, Settings(mode='pecc_delta', rd_des_m=0.8, delta_s=10.0))
    first = policy.update(state(0, budget_j=3000.0, remaining_m=100.0))
    assert first.budget_j_per_m == pytest.approx(30.0)
    assert policy.update(state(5, consumed_j=2000.0, remaining_m=60.0)) is None  # before delta
    second = policy.update(state(10, consumed_j=2000.0, remaining_m=60.0))
    # E_avail = 1000 J over 60 m: a cheaper pair than the first.
    assert second is not None and second.j_per_m < first.j_per_m
    assert second.budget_j_per_m == pytest.approx(1000.0 / 60.0)
    assert policy.update(state(15, consumed_j=2100.0, remaining_m=55.0)) is None


def test_pecc_delta_holds_without_a_distance(xavier_profile):
    policy = make_policy(xavier_profile, Settings(mode='pecc_delta', delta_s=1.0))
    policy.update(state(0))
    assert policy.update(state(5, remaining_m=None)) is None
    assert policy.update(state(6, remaining_m=float('nan'))) is None


def cal_ticks(policy, start_s, seconds, speed_mps, power_w, budget_j, consumed_j, remaining_m, travelled_m,
              tick_s=0.2, growth_at_s=None, growth_m=0.0):
    """Drive the policy tick by tick as pecc_node does; returns (decisions, final state values)."""
    decisions = []
    for k in range(1, int(round(seconds / tick_s)) + 1):
        t = start_s + k * tick_s
        travelled_m += speed_mps * tick_s
        remaining_m -= speed_mps * tick_s
        consumed_j += power_w * tick_s
        if growth_at_s is not None and abs(t - growth_at_s) < tick_s / 2:
            remaining_m += growth_m
        decision = policy.update(state(t, budget_j, consumed_j, remaining_m, travelled_m))
        if decision is not None:
            decisions.append((t, decision))
    return decisions


def test_pecc_cal_reserves_energy_for_detours_it_has_not_seen(xavier_profile, monkeypatch):
    from pecc_ros1.policy import CalibratedPolicy
    monkeypatch.setattr(CalibratedPolicy, 'BUDGET_AIM', 0.0)
    policy = make_policy(xavier_profile, Settings(mode='pecc_cal', rd_des_m=0.8))
    first = policy.update(state(0, budget_j=3000.0, remaining_m=100.0))
    assert first.budget_j_per_m < 3000.0 / 100.0  # the plan is expected to grow
    assert first.j_per_m <= first.budget_j_per_m
    # More detours expected before any is seen: a larger reserve.
    monkeypatch.setattr(CalibratedPolicy, 'PRIOR_DETOURS', 4.0 * CalibratedPolicy.PRIOR_DETOURS)
    wary = make_policy(xavier_profile, Settings(mode='pecc_cal', rd_des_m=0.8))
    assert wary.update(state(0, budget_j=3000.0, remaining_m=100.0)).budget_j_per_m < first.budget_j_per_m


def test_pecc_cal_learns_the_measured_power(xavier_profile, monkeypatch):
    from pecc_ros1.policy import CalibratedPolicy
    monkeypatch.setattr(CalibratedPolicy, 'PERIOD_S', 10.0)
    settings = Settings(mode='pecc_cal', rd_des_m=0.8, delta_s=10.0, cal_hysteresis=0.0)
    policy = make_policy(xavier_profile, settings)
    first = policy.update(state(0, budget_j=4800.0, remaining_m=100.0))
    # The robot draws 1.5 x the profile's power at the first pair's cap, on a free route.
    decisions = cal_ticks(policy, 0.0, 10.0, first.s_max_mps, 1.5 * first.power_w, 4800.0, 0.0, 100.0, 0.0)
    assert len(decisions) == 1 and decisions[0][0] == pytest.approx(10.0)
    second = decisions[0][1]
    # 10 s measured at 1.5, blended with the profile's 1 over PRIOR_TIME_S (a fraction of a second)
    assert 1.45 < policy.ratio <= 1.5
    index = second.pair_index
    assert second.j_per_m == pytest.approx(policy.ratio * xavier_profile.pair_power_w[index]
                                           / xavier_profile.pair_s_max_mps[index], rel=1e-6)
    assert second.j_per_m <= second.budget_j_per_m and second.s_max_mps < first.s_max_mps


@pytest.mark.parametrize('hysteresis, expect_change', [(0.0, True), (0.5, False)])
def test_pecc_cal_hysteresis_keeps_a_fitting_pair(xavier_profile, hysteresis, expect_change):
    settings = Settings(mode='pecc_cal', rd_des_m=0.8, delta_s=1.0, cal_hysteresis=hysteresis)
    policy = make_policy(xavier_profile, settings)
    first = policy.update(state(0, budget_j=3000.0, remaining_m=100.0))
    # A larger budget allows a faster pair, faster by less than half the fastest pair's time.
    faster = policy.update(state(1, budget_j=3300.0, consumed_j=1.0, remaining_m=99.0, travelled_m=1.0))
    assert (faster is not None) == expect_change
    if faster is not None:
        assert faster.objective < first.objective and faster.s_max_mps > first.s_max_mps
    # Budget nearly gone: the current pair no longer fits, so it changes whatever the hysteresis.
    previous = policy.current
    changed = policy.update(state(2, budget_j=3000.0, consumed_j=1900.0, remaining_m=98.0, travelled_m=2.0))
    assert changed is not None and changed.j_per_m < previous.j_per_m


def test_pecc_cal_decides_at_once_when_a_replan_lengthens_the_path(xavier_profile, monkeypatch):
    from pecc_ros1.policy import CalibratedPolicy
    monkeypatch.setattr(CalibratedPolicy, 'PERIOD_S', 10.0)
    settings = Settings(mode='pecc_cal', rd_des_m=0.8, delta_s=10.0, cal_hysteresis=0.0)
    for mode, expect_early in (('pecc_cal', True), ('pecc_delta', False)):
        policy = make_policy(xavier_profile, settings.copy(mode=mode))
        first = policy.update(state(0, budget_j=3000.0, remaining_m=100.0))
        decisions = cal_ticks(policy, 0.0, 5.0, first.s_max_mps, first.power_w, 3000.0, 0.0, 100.0, 0.0,
                                 growth_at_s=3.0, growth_m=15.0)
        assert bool(decisions) == expect_early
        if decisions:
            t_s, decision = decisions[0]
            assert t_s == pytest.approx(3.0) and decision.s_max_mps < first.s_max_mps


def test_pecc_cal_falls_back_to_the_cheapest_pair_when_nothing_fits(xavier_profile):
    policy = make_policy(xavier_profile, Settings(mode='pecc_cal', rd_des_m=0.8))
    decision = policy.update(state(0, budget_j=100.0, remaining_m=100.0))
    feasible = xavier_profile.pair_rd_m <= 0.8
    assert not decision.budget_feasible and decision.rd_feasible
    assert decision.j_per_m == pytest.approx(xavier_profile.pair_j_per_m[feasible].min())


def test_settings_copy():
    base = Settings(mode='ee', rd_des_m=0.3)
    changed = base.copy(rd_des_m=0.7)
    assert changed.rd_des_m == 0.7 and changed.mode == 'ee' and base.rd_des_m == 0.3


def test_state_usable():
    assert state(0).usable
    assert not state(0, remaining_m=None).usable
    assert not ControlState(0, math.inf, 0, 10, 0).usable


def test_pecc_cal_decides_every_period_s_even_with_a_longer_delta(xavier_profile, monkeypatch):
    from pecc_ros1.policy import CalibratedPolicy
    monkeypatch.setattr(CalibratedPolicy, 'PERIOD_S', 2.0)
    settings = Settings(mode='pecc_cal', rd_des_m=0.8, delta_s=10.0, cal_hysteresis=0.0)
    for mode, period_s in (('pecc_cal', 2.0), ('pecc_delta', 10.0)):
        policy = make_policy(xavier_profile, settings.copy(mode=mode))
        first = policy.update(state(0, budget_j=3000.0, remaining_m=100.0))
        assert policy.period_s() == period_s
        # The robot draws twice the predicted power: the first pair soon no longer fits.
        decisions = cal_ticks(policy, 0.0, 9.0, first.s_max_mps, 2.0 * first.power_w, 3000.0, 0.0, 100.0, 0.0)
        assert bool(decisions) == (mode == 'pecc_cal')
        if decisions:
            assert decisions[0][0] == pytest.approx(2.0) and decisions[0][1].j_per_m < 2.0 * first.j_per_m


def test_pecc_cal_budget_aim_plans_with_more_than_the_budget(xavier_profile, monkeypatch):
    from pecc_ros1.policy import CalibratedPolicy
    policy = make_policy(xavier_profile, Settings(mode='pecc_cal', rd_des_m=0.8))
    monkeypatch.setattr(CalibratedPolicy, 'BUDGET_AIM', 0.0)
    plain = policy.planning_budget_j_per_m(state(0, budget_j=3000.0, consumed_j=1000.0, remaining_m=50.0))
    monkeypatch.setattr(CalibratedPolicy, 'BUDGET_AIM', 0.02)
    aimed = policy.planning_budget_j_per_m(state(0, budget_j=3000.0, consumed_j=1000.0, remaining_m=50.0))
    assert aimed == pytest.approx(plain * (2000.0 + 60.0) / 2000.0)


def _fallback_pick(profile, budget_j, extra):
    """PECC-cal's first pair at budget_j over 100 m with FALLBACK_EXTRA = extra (20 m horizon), and
    whether that pair could fall back to the cheapest one: (decision, fits, policy)."""
    from pecc_ros1.policy import CalibratedPolicy
    CalibratedPolicy.FALLBACK_EXTRA, CalibratedPolicy.FALLBACK_HORIZON_M = extra, 20.0
    policy = make_policy(profile, Settings(mode='pecc_cal', rd_des_m=0.8))
    decision = policy.update(state(0, budget_j=budget_j, remaining_m=100.0))
    cheapest = policy._j_per_m[profile.pair_rd_m <= 0.8].min()
    rest_m = 100.0 * 1.3 - 20.0 + policy.growth.expected_extra_m(100.0)
    available_j = budget_j * (1.0 + CalibratedPolicy.BUDGET_AIM)
    return decision, decision.j_per_m * 20.0 + cheapest * rest_m <= available_j, policy


def test_pecc_cal_keeps_room_to_fall_back_to_the_cheapest_pair(xavier_profile, monkeypatch):
    from pecc_ros1.policy import CalibratedPolicy
    monkeypatch.setattr(CalibratedPolicy, 'FALLBACK_EXTRA', CalibratedPolicy.FALLBACK_EXTRA)
    monkeypatch.setattr(CalibratedPolicy, 'FALLBACK_HORIZON_M', CalibratedPolicy.FALLBACK_HORIZON_M)
    bound = ample = 0
    for budget_j in range(3000, 7001, 20):
        free, free_fits, _ = _fallback_pick(xavier_profile, float(budget_j), 0.0)
        guarded, guarded_fits, policy = _fallback_pick(xavier_profile, float(budget_j), 0.3)
        if guarded.j_per_m == policy._j_per_m[xavier_profile.pair_rd_m <= 0.8].min():
            continue  # nothing fits both: the cheapest pair
        assert guarded_fits  # a pair is only taken if it leaves room to fall back
        if free_fits:
            ample += 1
            assert guarded.pair_index == free.pair_index  # where the budget is ample, nothing changes
        else:
            bound += 1
            assert guarded.j_per_m < free.j_per_m
    assert bound >= 3 and ample >= 3


def _fastest(policy):
    """The fastest RD-feasible pair by the policy's model at its last choice, and its J/m."""
    feasible = np.flatnonzero(policy.profile.pair_rd_m <= policy.settings.rd_des_m)
    index = int(feasible[np.argmin(policy._time_per_m[feasible])])
    return index, float(policy._j_per_m[index])


def _structures_off(monkeypatch):
    """PECC-cal with the fastest-fits start and the end game off: the tail reserve's rule alone."""
    from pecc_ros1.policy import CalibratedPolicy
    monkeypatch.setattr(CalibratedPolicy, 'FASTEST_START', 0.0)
    monkeypatch.setattr(CalibratedPolicy, 'FASTEST_MARGIN', 0.03)
    monkeypatch.setattr(CalibratedPolicy, 'ENDGAME_FASTEST', 0.0)
    monkeypatch.setattr(CalibratedPolicy, 'ENDGAME_MARGIN', 0.03)


def _between_reserve_and_expected(profile, remaining_m=100.0):
    """A budget the fastest pair fits over d_r and the expected detours with 3 % to spare, but not
    with the tail reserve as well: (budget_j, the fastest pair's index)."""
    from pecc_ros1.policy import CalibratedPolicy
    policy = make_policy(profile, Settings(mode='pecc_cal', rd_des_m=0.8))
    policy.update(state(0, budget_j=1e6, remaining_m=remaining_m))
    index, j_per_m = _fastest(policy)
    expected_m = remaining_m + policy.growth.expected_extra_m(remaining_m)
    reserved_m = expected_m + policy.growth.tail_reserve_m(remaining_m, CalibratedPolicy.TAIL_Z)
    aim = 1.0 + CalibratedPolicy.BUDGET_AIM
    low_j, high_j = j_per_m * expected_m * 1.03 / aim, j_per_m * reserved_m / aim
    assert low_j < high_j
    return 0.5 * (low_j + high_j), index


def test_pecc_cal_fastest_fits_start_takes_the_fastest_pair_the_reserve_would_price_out(xavier_profile,
                                                                                        monkeypatch):
    from pecc_ros1.policy import CalibratedPolicy
    _structures_off(monkeypatch)
    budget_j, fastest = _between_reserve_and_expected(xavier_profile)
    usual = make_policy(xavier_profile, Settings(mode='pecc_cal', rd_des_m=0.8))
    assert usual.update(state(0, budget_j=budget_j)).pair_index != fastest  # the reserve holds it back
    monkeypatch.setattr(CalibratedPolicy, 'FASTEST_START', 1.0)
    policy = make_policy(xavier_profile, Settings(mode='pecc_cal', rd_des_m=0.8, cal_hysteresis=0.0))
    first = policy.update(state(0, budget_j=budget_j))
    assert first.pair_index == fastest and first.rd_feasible
    # Held while it fits: on plan, at the profile's power, nothing changes at the next decision (2.5 s).
    assert not cal_ticks(policy, 0.0, 3.0, first.s_max_mps, first.power_w, budget_j, 0.0, 100.0, 0.0)
    # A margin wider than the budget's room: the usual rule from the start.
    monkeypatch.setattr(CalibratedPolicy, 'FASTEST_MARGIN', 0.3)
    wide = make_policy(xavier_profile, Settings(mode='pecc_cal', rd_des_m=0.8))
    assert wide.update(state(0, budget_j=budget_j)).pair_index != fastest


def test_pecc_cal_fastest_fits_start_ends_for_good_once_the_pair_does_not_fit(xavier_profile, monkeypatch):
    from pecc_ros1.policy import CalibratedPolicy
    _structures_off(monkeypatch)
    monkeypatch.setattr(CalibratedPolicy, 'FASTEST_START', 1.0)
    budget_j, fastest = _between_reserve_and_expected(xavier_profile)
    policy = make_policy(xavier_profile, Settings(mode='pecc_cal', rd_des_m=0.8, cal_hysteresis=0.0))
    first = policy.update(state(0, budget_j=budget_j))
    assert first.pair_index == fastest
    # The robot draws 1.3 x the profile's power: the fastest pair no longer fits, the usual rule decides.
    decisions = cal_ticks(policy, 0.0, 3.0, first.s_max_mps, 1.3 * first.power_w, budget_j, 0.0, 100.0, 0.0)
    assert decisions and decisions[-1][1].pair_index != fastest
    assert not policy._committed
    # Later the budget is ample again over the expected path but not over the reserve: no return.
    later = policy.update(state(10.0, budget_j=budget_j, consumed_j=0.0, remaining_m=100.0, travelled_m=1.0))
    assert later is None or later.pair_index != fastest
    assert policy.current.pair_index != fastest


def test_pecc_cal_end_game_takes_the_fastest_pair_whenever_it_fits_the_path_expected(xavier_profile, monkeypatch):
    from pecc_ros1.policy import CalibratedPolicy
    _structures_off(monkeypatch)
    budget_j, fastest = _between_reserve_and_expected(xavier_profile)
    # Starts on a slower pair with an ample budget at first ...
    policy = make_policy(xavier_profile, Settings(mode='pecc_cal', rd_des_m=0.8, delta_s=1.0, cal_hysteresis=0.0))
    tight = policy.update(state(0, budget_j=0.9 * budget_j))
    assert tight.pair_index != fastest
    # ... then the budget is raised to where only the expected path fits: held back without the end game.
    assert (policy.update(state(3.0, budget_j=budget_j)) or policy.current).pair_index != fastest
    monkeypatch.setattr(CalibratedPolicy, 'ENDGAME_FASTEST', 1.0)
    assert policy.update(state(6.0, budget_j=budget_j)).pair_index == fastest


def test_pecc_cal_end_game_drops_the_tail_reserve_in_the_last_metres(xavier_profile, monkeypatch):
    from pecc_ros1.policy import CalibratedPolicy
    policy = make_policy(xavier_profile, Settings(mode='pecc_cal', rd_des_m=0.8))
    near = state(0, budget_j=3000.0, consumed_j=2500.0, remaining_m=15.0, travelled_m=85.0)
    usual = policy.planning_budget_j_per_m(near)
    monkeypatch.setattr(CalibratedPolicy, 'ENDGAME_M', 20.0)
    monkeypatch.setattr(CalibratedPolicy, 'ENDGAME_AIM', 0.02)
    spent = policy.planning_budget_j_per_m(near)
    assert spent == pytest.approx((500.0 + 0.02 * 3000.0) / (15.0 + policy.growth.expected_extra_m(15.0)))
    assert spent > usual
    # Farther from the goal than ENDGAME_M: the usual plan.
    far = state(0, budget_j=3000.0, consumed_j=1000.0, remaining_m=60.0, travelled_m=40.0)
    monkeypatch.setattr(CalibratedPolicy, 'ENDGAME_M', 0.0)
    before = policy.planning_budget_j_per_m(far)
    monkeypatch.setattr(CalibratedPolicy, 'ENDGAME_M', 20.0)
    assert policy.planning_budget_j_per_m(far) == pytest.approx(before)


def test_pecc_cal_chance_constraint_reserves_for_the_energy_spread_as_well(xavier_profile, monkeypatch):
    from pecc_ros1.calibration import normal_quantile
    from pecc_ros1.policy import CalibratedPolicy
    policy = make_policy(xavier_profile, Settings(mode='pecc_cal', rd_des_m=0.8))
    assert policy.tail_reserve_m(80.0) == pytest.approx(policy.growth.tail_reserve_m(80.0, CalibratedPolicy.TAIL_Z))
    monkeypatch.setattr(CalibratedPolicy, 'CHANCE_ALPHA', 0.05)
    detours_m, energy_m = policy.growth.detour_spread_m(80.0), policy.spread.energy_spread_m(80.0)
    assert detours_m > 0.0 and energy_m > 0.0
    assert policy.tail_reserve_m(80.0) == pytest.approx(normal_quantile(0.95) * math.hypot(detours_m, energy_m))
    # A smaller alpha: a larger reserve, a smaller planning budget.
    near = state(0, budget_j=3000.0, consumed_j=1000.0, remaining_m=80.0, travelled_m=20.0)
    loose = policy.planning_budget_j_per_m(near)
    monkeypatch.setattr(CalibratedPolicy, 'CHANCE_ALPHA', 0.01)
    assert policy.tail_reserve_m(80.0) > normal_quantile(0.95) * math.hypot(detours_m, energy_m)
    assert policy.planning_budget_j_per_m(near) < loose


def test_pecc_cal_measures_the_energy_spread_only_for_the_chance_constraint(xavier_profile, monkeypatch):
    from pecc_ros1.policy import CalibratedPolicy
    calls = []
    monkeypatch.setattr(calibration.PerMetreSpread, 'observe', lambda self, *args: calls.append(args))
    policy = make_policy(xavier_profile, Settings(mode='pecc_cal', rd_des_m=0.8))
    policy.update(state(0, budget_j=3000.0, consumed_j=0.0, remaining_m=80.0, travelled_m=0.0))
    assert calls == []
    monkeypatch.setattr(CalibratedPolicy, 'CHANCE_ALPHA', 0.05)
    policy.update(state(1, budget_j=3000.0, consumed_j=10.0, remaining_m=79.0, travelled_m=1.0))
    assert len(calls) == 1
