"""Energy meter over any number of power rails.

Each rail's energy is the trapezoid integral of its samples over its own timestamps; the total is the
sum over rails. Samples that cannot be real (NaN, inf, negative, above max_power_w) are dropped and
counted, as are samples older than the rail's last one and samples stamped ahead of the owner's clock
by more than AHEAD_TOLERANCE_S. A clock reset (sim time restarted, a bag played again) is told by the
owner's clock going back (observe_clock, and every update), never by one sample's stamp: every rail
then starts a new integration from its next sample. A sample that arrives on the owner's clock (the
node's path, updated every tick) adds energy over at most stale_after_s of a gap: the stale estimate
covers longer ones. A rail with no sample for stale_after_s is
stale: from then until data returns, its power is estimated (the caller supplies the estimate for the
total, typically the profile's prediction for the chosen pair; the meter gives each stale rail its share
of it) so the energy keeps growing, the flag is visible, and metering resumes with the next sample.
A rail that has sent nothing for stale_after_s (+ first_sample_grace_s) since metering started (the
first update()) is stale too: a rail configured but never published is flagged, not silently left at
0 J (its estimate: see _silent_rail_power_w). The grace is for publishers that connect after the
meter's owner starts (ROS subscriptions take a moment); a rail flagged after it is still charged from
the start of metering.
"""
import logging
import math
from typing import Dict, Iterable, List, Optional

LOG = logging.getLogger(__name__)

# A clock that jumps back by more than this is a restart (sim time reset, bag loop), not jitter.
CLOCK_RESET_S = 1.0
# A sample stamped further ahead of the owner's clock than this is dropped (a sender's clock gone wrong).
AHEAD_TOLERANCE_S = 1.0


class RailState(object):
    """Integration state of one rail."""

    __slots__ = ('name', 'last_stamp_s', 'last_power_w', 'covered_until_s', 'measured_energy_j',
                 'estimated_energy_j', 'samples', 'dropped_invalid', 'dropped_out_of_order', 'dropped_ahead',
                 'clock_resets', 'stale', 'stale_periods', 'stale_share')

    def __init__(self, name):
        self.name = name
        self.last_stamp_s = None  # type: Optional[float]
        self.last_power_w = 0.0
        self.covered_until_s = None  # type: Optional[float]  # energy accounted up to here
        self.measured_energy_j = 0.0
        self.estimated_energy_j = 0.0
        self.samples = 0
        self.dropped_invalid = 0
        self.dropped_out_of_order = 0
        self.dropped_ahead = 0
        self.clock_resets = 0
        self.stale = False
        self.stale_periods = 0
        self.stale_share = 0.0  # its share of the total power when it went stale

    @property
    def energy_j(self):
        return self.measured_energy_j + self.estimated_energy_j


class EnergyMeter(object):
    """Integrates power rails into energy [J]; see the module docstring for the rules."""

    def __init__(self, rail_names, stale_after_s=1.0, max_power_w=2000.0, first_sample_grace_s=0.0):
        # type: (Iterable[str], float, float, float) -> None
        names = list(rail_names)
        if not names:
            raise ValueError('the energy meter needs at least one rail')
        if len(set(names)) != len(names):
            raise ValueError('rail names must be unique: %s' % names)
        self.stale_after_s = float(stale_after_s)
        self.max_power_w = float(max_power_w)
        self.first_sample_grace_s = float(first_sample_grace_s)
        self.rails = {name: RailState(name) for name in names}  # type: Dict[str, RailState]
        # When metering started (the first update()): a rail with no sample at all is silent since then.
        self.started_s = None  # type: Optional[float]
        self._clock_s = None  # type: Optional[float]  # the owner's clock, as last observed
        self.clock_resets = 0

    # ------------------------------------------------------------------ input
    def observe_clock(self, now_s):
        # type: (float) -> bool
        """The owner's clock (the ROS clock when a sample arrived, or at a tick); True when it went back
        by more than CLOCK_RESET_S: a clock reset. Every rail then restarts its integration from its
        next sample (the energy so far is kept) and counts the reset; silence counts from now_s."""
        last_s, self._clock_s = self._clock_s, now_s
        if last_s is None or now_s >= last_s - CLOCK_RESET_S:
            return False
        self.clock_resets += 1
        for state in self.rails.values():
            state.clock_resets += 1
            state.last_stamp_s = None
            state.covered_until_s = None
            state.stale = False
        self.started_s = now_s
        LOG.warning('clock reset: the clock went back from %.3f s to %.3f s; every rail starts a new integration',
                    last_s, now_s)
        return True

    def add_sample(self, rail, stamp_s, power_w, received_s=None):
        # type: (str, float, float, Optional[float]) -> bool
        """Account one sample; returns False (and counts it) when it is dropped. received_s: the owner's
        clock when it arrived (observed for resets; a stamp further ahead of it is dropped)."""
        state = self.rails[rail]
        if received_s is not None:
            self.observe_clock(received_s)
        if not (math.isfinite(power_w) and 0.0 <= power_w <= self.max_power_w) or not math.isfinite(stamp_s):
            state.dropped_invalid += 1
            return False
        if received_s is not None and stamp_s > received_s + AHEAD_TOLERANCE_S:
            state.dropped_ahead += 1
            return False
        if state.last_stamp_s is not None and stamp_s == state.last_stamp_s:
            # Two samples on one stamp (stamped on arrival within one clock tick): no time passed, so
            # nothing to integrate; the later value is the rail's latest.
            state.last_power_w = power_w
            state.samples += 1
            return True
        if state.last_stamp_s is not None and stamp_s < state.last_stamp_s:
            state.dropped_out_of_order += 1  # one stamp behind is not a clock reset: observe_clock tells those
            return False
        capped = received_s is not None
        if state.last_stamp_s is not None:
            self._integrate(state, stamp_s, power_w, capped)
        elif state.stale and state.covered_until_s is not None:
            # The first sample of a rail estimated since metering started: as after any stale period, the
            # part estimated stays estimated and the rest of the gap is taken at this sample's power.
            state.measured_energy_j += power_w * self._uncovered_s(state.covered_until_s, stamp_s, capped)
        state.last_stamp_s = stamp_s
        state.last_power_w = power_w
        state.covered_until_s = stamp_s
        state.samples += 1
        if state.stale:
            state.stale = False
            LOG.info('rail %s: data is back, metering resumes', rail)
        return True

    def _integrate(self, state, stamp_s, power_w, capped):
        start_s = max(state.last_stamp_s, state.covered_until_s)
        if stamp_s - state.last_stamp_s <= self.stale_after_s:
            state.measured_energy_j += 0.5 * (state.last_power_w + power_w) * (stamp_s - start_s)
        else:
            # After a stale period, the part already estimated stays estimated; the rest of the gap
            # is taken at the new sample's power (the best measured value we have for it).
            state.measured_energy_j += power_w * self._uncovered_s(start_s, stamp_s, capped)

    def _uncovered_s(self, start_s, stamp_s, capped):
        # type: (float, float, bool) -> float
        """The part of a gap one sample accounts for; capped (a sample on the owner's clock, whose
        updates estimate a silent rail): at most stale_after_s, the rest is the stale estimate's."""
        gap_s = max(0.0, stamp_s - start_s)
        return min(gap_s, self.stale_after_s) if capped else gap_s

    def update(self, now_s, estimated_total_power_w=None):
        # type: (float, Optional[float]) -> List[str]
        """Mark rails stale and estimate their energy up to now_s; returns the stale rail names.

        estimated_total_power_w: the predicted total power [W] (e.g. the profile's value for the chosen
        pair); each stale rail is charged its share of it (its share of the rails' latest values when it
        went stale; a rail never heard from: see _silent_rail_power_w). None: stale rails are charged
        their last value (0 W for a rail never heard from: there is nothing to estimate it from).
        """
        self._note_update_time(now_s)
        stale = []  # type: List[RailState]
        for state in self.rails.values():
            silent_since_s = self._silent_since_s(state)
            if now_s - silent_since_s <= self._silence_limit_s(state):
                continue
            if not state.stale:
                state.stale = True
                state.stale_periods += 1
                state.stale_share = self._share_of_total(state) if state.last_stamp_s is not None else 0.0
                if state.last_stamp_s is None:
                    LOG.warning('rail %s: nothing received in %.2f s since metering started, estimating its power',
                                state.name, now_s - silent_since_s)
                else:
                    LOG.warning('rail %s: no sample for %.2f s, estimating its power', state.name,
                                now_s - silent_since_s)
            stale.append(state)
        # Estimated once every rail is marked: a silent rail's estimate depends on which rails are live.
        for state in stale:
            power_w = self._estimate_rail_power_w(state, estimated_total_power_w)
            silent_since_s = self._silent_since_s(state)
            start_s = silent_since_s if state.covered_until_s is None else max(state.covered_until_s, silent_since_s)
            if now_s > start_s:
                state.estimated_energy_j += power_w * (now_s - start_s)
                state.covered_until_s = now_s
        return [state.name for state in stale]

    def _note_update_time(self, now_s):
        # type: (float) -> None
        """Metering starts at the first update; a clock that jumps back is a reset (observe_clock)."""
        self.observe_clock(now_s)
        if self.started_s is None:
            self.started_s = now_s

    def _silence_limit_s(self, state):
        # type: (RailState) -> float
        return self.stale_after_s + (self.first_sample_grace_s if state.last_stamp_s is None else 0.0)

    def _silent_since_s(self, state):
        # type: (RailState) -> float
        if state.last_stamp_s is not None:
            return state.last_stamp_s
        assert self.started_s is not None, 'metering starts at the first update'
        return self.started_s

    def _share_of_total(self, state):
        # type: (RailState) -> float
        total_w = sum(rail.last_power_w for rail in self.rails.values())
        return state.last_power_w / total_w if total_w > 0.0 else 1.0 / len(self.rails)

    def _estimate_rail_power_w(self, state, estimated_total_power_w):
        # type: (RailState, Optional[float]) -> float
        if estimated_total_power_w is None:
            return state.last_power_w
        if state.last_stamp_s is None:
            return self._silent_rail_power_w(estimated_total_power_w)
        return state.stale_share * estimated_total_power_w

    def _silent_rail_power_w(self, estimated_total_power_w):
        # type: (float) -> float
        """The estimate of each stale rail never heard from [W].

        It has no measured share of the total to scale, so it gets what the prediction leaves once
        every other rail is counted: the predicted total minus the live rails' latest values and the
        estimates of the stale rails that did report, clipped at 0 (live rails above the prediction
        say nothing is left), split evenly among the rails never heard from. So while such a rail is
        stale the meter's total is the prediction (the live rails being within it), as it is when a
        rail that did report goes stale; the profile's power is the robot's total over its rails.
        """
        silent = 0
        accounted_w = 0.0
        for state in self.rails.values():
            if state.stale and state.last_stamp_s is None:
                silent += 1
            elif state.stale:
                accounted_w += state.stale_share * estimated_total_power_w
            else:
                accounted_w += state.last_power_w
        return max(0.0, estimated_total_power_w - accounted_w) / max(silent, 1)

    # ------------------------------------------------------------------ output
    @property
    def energy_j(self):
        # type: () -> float
        """Total energy so far [J], measured plus estimated."""
        return sum(state.energy_j for state in self.rails.values())

    @property
    def estimated_energy_j(self):
        # type: () -> float
        return sum(state.estimated_energy_j for state in self.rails.values())

    def total_power_w(self, estimated_total_power_w=None):
        # type: (Optional[float]) -> float
        """Sum of the rails' latest values; stale rails contribute their estimate."""
        total = 0.0
        for state in self.rails.values():
            if state.stale:
                total += self._estimate_rail_power_w(state, estimated_total_power_w)
            else:
                total += state.last_power_w
        return total

    def stale_rails(self):
        # type: () -> List[str]
        return sorted(name for name, state in self.rails.items() if state.stale)

    def never_seen_rails(self):
        # type: () -> List[str]
        return sorted(name for name, state in self.rails.items() if state.last_stamp_s is None)

    def counters(self):
        # type: () -> Dict[str, Dict[str, int]]
        """Per rail: samples accepted, dropped invalid, dropped out of order, dropped ahead of the clock,
        clock resets, stale periods."""
        return {name: {'samples': s.samples, 'dropped_invalid': s.dropped_invalid,
                       'dropped_out_of_order': s.dropped_out_of_order, 'dropped_ahead': s.dropped_ahead,
                       'clock_resets': s.clock_resets, 'stale_periods': s.stale_periods}
                for name, s in self.rails.items()}


def integrate_trapezoid_j(stamps_s, powers_w):
    # type: (List[float], List[float]) -> float
    """Plain trapezoid integral of one rail's samples: the reference a test compares the meter with."""
    energy_j = 0.0
    for k in range(1, len(stamps_s)):
        energy_j += 0.5 * (powers_w[k - 1] + powers_w[k]) * (stamps_s[k] - stamps_s[k - 1])
    return energy_j

