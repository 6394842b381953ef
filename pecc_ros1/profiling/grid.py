"""The sweep's grid: which (f, s_max) pairs, parsed and checked, and the order they are driven in.

F = the backend's available frequencies within [1.11, 2.27] GHz (the paper's range: below 1.11 GHz the
robot cannot drive at high caps), or --f-hz; S = 0.4..2.4 m/s in 0.4 steps, or --s-max-list.
Order 'run' (default) drives every pair once before any pair a second time: a sweep stopped early still
covers the whole grid, and slow drifts (battery voltage, temperature) spread over all pairs instead of
biasing some. Order 'pair' drives a pair's runs back to back (as the paper).
"""
import math
import zlib
from typing import List, Optional, Sequence, Tuple

from pecc_ros1.pair_grid import F_MATCH_TOLERANCE_HZ, F_WINDOW_HZ, MAX_SPEED_CAPS, MIN_PLAUSIBLE_F_HZ, PAPER_S_MPS
from pecc_ros1.profile import PLAUSIBLE_RANGES
from pecc_ros1.profiling.sweep import SweepError, SweepPoint
from pecc_ros1.sweep_log import run_key

DEFAULT_S_MAX_LIST_MPS = PAPER_S_MPS
DEFAULT_RUNS = 5
ORDERS = ('run', 'pair')
MAX_SWEEP_RUNS = 100000  # the paper drove 480; 100 000 runs of >= 10 s each is more than eleven days


def frequencies_in_window(available_hz, window_hz=F_WINDOW_HZ):
    # type: (Sequence[float], Tuple[float, float]) -> List[float]
    """The available frequencies within window_hz (inclusive), ascending; SweepError if none."""
    low, high = window_hz
    chosen = sorted({float(f) for f in available_hz if low <= float(f) <= high})
    if not chosen:
        shown = ', '.join('%.0f' % f for f in sorted(available_hz)) or 'none'
        raise SweepError('no available frequency lies in %.2f..%.2f GHz (available [Hz]: %s); give --f-hz'
                         % (low / 1e9, high / 1e9, shown))
    return chosen


def parse_frequencies(text):
    # type: (str) -> List[float]
    """--f-hz: comma-separated frequencies in Hz (e.g. 1113600000,1190400000)."""
    values = _parse_numbers(text, '--f-hz')
    implausible = [v for v in values if not v >= MIN_PLAUSIBLE_F_HZ]
    if implausible:
        raise SweepError('--f-hz: %g is below 10 MHz: give frequencies in Hz (sysfs kHz x 1000)' % implausible[0])
    return sorted(set(values))


def parse_speeds(text):
    # type: (str) -> List[float]
    """--s-max-list: comma-separated caps (0.4,0.8,1.2) or a range START:STOP:STEP (0.4:2.4:0.4) [m/s]."""
    if ':' in text:
        parts = _parse_numbers(text.replace(':', ','), '--s-max-list')
        if len(parts) != 3:
            raise SweepError('--s-max-list %r: a range is START:STOP:STEP' % text)
        values = speed_range(*parts)
    else:
        values = _parse_numbers(text, '--s-max-list')
    bad = [v for v in values if not (math.isfinite(v) and v > 0)]
    if bad:
        raise SweepError('--s-max-list: speed caps must be positive, got %g' % bad[0])
    low, high = PLAUSIBLE_RANGES['s_max']
    implausible = [v for v in values if not low < v <= high]
    if implausible:
        raise SweepError('--s-max-list: %g m/s is outside the plausible range (%g, %g] m/s: a profile with it '
                         'would not load' % (implausible[0], low, high))
    return sorted({round(v, 6) for v in values})


def speed_range(start_mps, stop_mps, step_mps):
    # type: (float, float, float) -> List[float]
    """start, start + step, ..., stop; the span must be a whole number of steps."""
    if not (start_mps > 0 and stop_mps >= start_mps and step_mps > 0):
        raise SweepError('speed range: need 0 < START <= STOP and STEP > 0, got %g:%g:%g'
                         % (start_mps, stop_mps, step_mps))
    steps = (stop_mps - start_mps) / step_mps
    if steps + 1 > MAX_SPEED_CAPS:
        raise SweepError('--s-max-list %g:%g:%g is %.4g speed caps, more than %d: take a larger STEP'
                         % (start_mps, stop_mps, step_mps, steps + 1, MAX_SPEED_CAPS))
    if abs(steps - round(steps)) > 1e-6:
        raise SweepError('speed range %g..%g m/s is not a whole number of %g m/s steps'
                         % (start_mps, stop_mps, step_mps))
    return [round(start_mps + step_mps * k, 6) for k in range(int(round(steps)) + 1)]


def _parse_numbers(text, option):
    # type: (str, str) -> List[float]
    try:
        values = [float(cell) for cell in text.split(',') if cell.strip()]
    except ValueError:
        raise SweepError('%s: %r is not a comma-separated list of numbers' % (option, text))
    if not values:
        raise SweepError('%s: no value given' % option)
    return values


def check_against_available(f_hz_list, available_hz):
    # type: (Sequence[float], Optional[Sequence[float]]) -> List[float]
    """Explicit frequencies must be ones the backend can set (a snapped value would be logged wrong)."""
    if not available_hz:
        return list(f_hz_list)
    for f_hz in f_hz_list:
        nearest = min(available_hz, key=lambda f: abs(f - f_hz))
        if abs(nearest - f_hz) > F_MATCH_TOLERANCE_HZ:
            raise SweepError('--f-hz: %.0f Hz is not an available frequency (nearest %.0f Hz)' % (f_hz, nearest))
    return list(f_hz_list)


def sweep_plan(f_hz_list, s_max_list_mps, runs, order='run'):
    # type: (Sequence[float], Sequence[float], int, str) -> List[SweepPoint]
    """Every (f_hz, s_max_mps, run) of the grid in driving order (see the module docstring)."""
    if not f_hz_list or not s_max_list_mps:
        raise SweepError('the sweep grid is empty (%d frequencies x %d speed caps)'
                         % (len(f_hz_list), len(s_max_list_mps)))
    if int(runs) < 1:
        raise SweepError('--runs must be at least 1, got %r' % runs)
    planned = len(f_hz_list) * len(s_max_list_mps) * int(runs)
    if planned > MAX_SWEEP_RUNS:
        raise SweepError('%d frequencies x %d speed caps x %d runs = %d runs, more than %d (weeks of driving): '
                         'a smaller grid or fewer --runs' % (len(f_hz_list), len(s_max_list_mps), int(runs), planned,
                                                             MAX_SWEEP_RUNS))
    if order not in ORDERS:
        raise SweepError('order %r: one of %s' % (order, ', '.join(ORDERS)))
    pairs = [(float(f), float(s)) for f in sorted(f_hz_list) for s in sorted(s_max_list_mps)]
    if order == 'run':
        return [(f, s, run) for run in range(int(runs)) for f, s in pairs]
    return [(f, s, run) for f, s in pairs for run in range(int(runs))]


def run_seed(base_seed, f_hz, s_max_mps, run):
    # type: (int, float, float, int) -> int
    """A reproducible seed for one run, different for every pair and run index (independent of order)."""
    f_hz, s_max_mps, run = run_key(f_hz, s_max_mps, run)
    text = '%d:%d:%.6f:%d' % (int(base_seed), f_hz, s_max_mps, run)
    return zlib.crc32(text.encode('ascii')) & 0x7fffffff
