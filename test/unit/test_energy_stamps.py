"""The energy meter against badly stamped samples (issue 11, item 2): a stamp behind the rail's last one
is dropped and counted, never taken for a clock reset; a reset is told by the owner's clock; a stamp
ahead of the clock is dropped and counted; no sample adds energy over more than stale_after_s of a gap."""
import pytest

from pecc_ros1.energy import AHEAD_TOLERANCE_S, EnergyMeter


def steady(meter, rail, start_s, end_s, power_w, dt_s=0.1, tick=True):
    """Samples at power_w, stamped and received at the same time, with an update at each."""
    k = 0
    while start_s + k * dt_s <= end_s + 1e-9:
        t = start_s + k * dt_s
        meter.add_sample(rail, t, power_w, received_s=t)
        if tick:
            meter.update(t)
        k += 1


def test_a_stamp_seconds_in_the_past_is_dropped_not_a_reset():
    meter = EnergyMeter(['a'], stale_after_s=1.0)
    steady(meter, 'a', 100.0, 110.0, 6.0)
    assert not meter.add_sample('a', 105.0, 6.0, received_s=110.05)  # 5 s behind the rail's last one
    steady(meter, 'a', 110.1, 120.0, 6.0)
    assert meter.energy_j == pytest.approx(6.0 * 20.0)  # not 6 W x 5 s more: the gap is not integrated twice
    counts = meter.counters()['a']
    assert (counts['dropped_out_of_order'], counts['clock_resets']) == (1, 0)


def test_a_stamp_far_ahead_of_the_clock_is_dropped_and_counted():
    meter = EnergyMeter(['a'], stale_after_s=1.0)
    steady(meter, 'a', 0.0, 10.0, 6.0)
    assert not meter.add_sample('a', 110.0, 6.0, received_s=10.05)  # 100 s ahead
    assert meter.add_sample('a', 10.05 + AHEAD_TOLERANCE_S * 0.5, 6.0, received_s=10.05), 'within the tolerance'
    assert meter.counters()['a']['dropped_ahead'] == 1
    assert meter.energy_j == pytest.approx(6.0 * (10.05 + AHEAD_TOLERANCE_S * 0.5))


def test_a_clock_reset_is_told_by_the_clock_and_restarts_every_rail():
    meter = EnergyMeter(['a', 'b'], stale_after_s=1.0)
    for t in (100.0, 100.5, 101.0):
        meter.add_sample('a', t, 10.0, received_s=t)
        meter.add_sample('b', t, 2.0, received_s=t)
    assert meter.energy_j == pytest.approx(12.0)
    # The clock starts again at 0 (a bag played again): the first sample of the new clock says so.
    assert meter.add_sample('a', 0.0, 10.0, received_s=0.0)
    assert meter.add_sample('b', 0.0, 2.0, received_s=0.0)
    for t in (0.5, 1.0):
        meter.add_sample('a', t, 10.0, received_s=t)
        meter.add_sample('b', t, 2.0, received_s=t)
    assert meter.energy_j == pytest.approx(24.0)
    assert meter.clock_resets == 1
    assert [meter.counters()[name]['clock_resets'] for name in 'ab'] == [1, 1]


def test_an_update_on_a_clock_gone_back_is_a_reset():
    meter = EnergyMeter(['a'], stale_after_s=1.0)
    steady(meter, 'a', 50.0, 51.0, 4.0)
    meter.update(2.0)
    assert meter.clock_resets == 1 and meter.stale_rails() == []
    meter.add_sample('a', 2.0, 4.0, received_s=2.0)
    meter.add_sample('a', 3.0, 4.0, received_s=3.0)
    assert meter.energy_j == pytest.approx(8.0)


def test_one_sample_on_the_clock_adds_at_most_stale_after_s_of_a_gap():
    meter = EnergyMeter(['a'], stale_after_s=1.0)
    meter.add_sample('a', 0.0, 6.0, received_s=0.0)
    meter.add_sample('a', 1.0, 6.0, received_s=1.0)
    meter.add_sample('a', 101.0, 6.0, received_s=101.0)  # no update in between: nothing estimated the gap
    assert meter.energy_j == pytest.approx(6.0 + 6.0 * 1.0)
    offline = EnergyMeter(['a'], stale_after_s=1.0)  # a recorded stream without a clock: taken as it is
    for t in (0.0, 1.0, 101.0):
        offline.add_sample('a', t, 6.0)
    assert offline.energy_j == pytest.approx(6.0 * 101.0)


def test_a_gap_that_was_estimated_is_not_charged_again():
    meter = EnergyMeter(['a'], stale_after_s=0.5)
    steady(meter, 'a', 0.0, 1.0, 10.0)
    for k in range(1, 31):  # 3 s of silence, estimated at 10 W by the updates
        meter.update(1.0 + k * 0.1, estimated_total_power_w=10.0)
    meter.add_sample('a', 4.05, 10.0, received_s=4.05)
    assert meter.energy_j == pytest.approx(10.0 * 4.05)
