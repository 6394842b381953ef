"""The profiling sweep's loop: every (f, s_max, run) of a plan not yet in the log, one SweepLog row per run.

The loop is ROS-free; a backend runs one route at one pair. A backend is any object with
    run_pair(f_hz, s_max_mps, run_index) -> dict   one run's record: the SweepLog columns (see
                                                   pecc_ros1.sweep_log) except f_hz, s_max_mps and run,
                                                   which the loop fills in; 'route' defaults to route_name
and optionally
    route_name                         the route it drives (str; recorded in each row)
    available_frequencies_hz() -> list  the frequencies it can set [Hz] (None: any)
    rail_names() -> list               the rails it meters (checked against an existing log's columns)
    close()                            restore what it changed; called once at the end, also on errors.
run_pair raises BackendError when it cannot drive at all (a run that fails to reach its goal is a
record with succeeded False, not an error). Backends: pecc_ros1.profiling.sim_backend (the simulated AGR,
in process); pecc_ros1.ros.tools.sweep_backend (a robot with move_base, or the simulated AGR's ROS node).

Resumable: runs already in the log are skipped, each finished run is appended and fsynced at once, so
a crash (or Ctrl-C) loses at most the run in progress; re-run the same command to go on. The grid and
the driving order: pecc_ros1.profiling.grid; the command line: pecc_ros1.profiling.cli.
"""
import logging
import sys
import time
from typing import Any, Callable, Dict, Optional, Sequence, Tuple

from tqdm import tqdm

from pecc_ros1.sweep_log import SweepLog, rail_column, run_key

LOGGER = logging.getLogger(__name__)
# The progress bar redraws at most this often on a terminal; into a log file (not a tty) far less often.
BAR_INTERVAL_S = 0.1
BAR_INTERVAL_NOT_A_TTY_S = 30.0

SweepPoint = Tuple[float, float, int]  # (f_hz, s_max_mps, run index)


class SweepError(ValueError):
    """A sweep that cannot start or go on (empty grid, bad option, a log of another route...)."""


class BackendError(RuntimeError):
    """A backend cannot drive (move_base or an actuator unreachable...); the finished runs stay logged."""

class SweepResult(object):
    """What a sweep did: planned runs, those found done in the log, recorded now, failed among them."""

    def __init__(self, planned, already_done):
        # type: (int, int) -> None
        self.planned = planned
        self.already_done = already_done
        self.recorded = 0
        self.failed = 0
        self.elapsed_s = 0.0

    @property
    def complete(self):
        # type: () -> bool
        return self.already_done + self.recorded >= self.planned

    def __repr__(self):
        return ('SweepResult(planned=%d, already_done=%d, recorded=%d, failed=%d, elapsed_s=%.1f)'
                % (self.planned, self.already_done, self.recorded, self.failed, self.elapsed_s))


def check_log_matches(log, route_name, rail_names):
    # type: (SweepLog, str, Optional[Sequence[str]]) -> None
    """A resumed log must be of the same route and rails: mixing them would corrupt the training data."""
    routes = sorted({run['route'] for run in log.runs()})
    if routes and routes != [route_name]:
        raise SweepError('%s holds runs of route %s; this sweep drives %r: use another --out'
                         % (log.path, ', '.join(repr(r) for r in routes), route_name))
    if rail_names is not None and log.rail_columns:
        wanted = sorted(rail_column(name) for name in rail_names)
        if wanted != sorted(log.rail_columns):
            raise SweepError('%s was recorded with the rails %s; the backend meters %s: use another --out'
                             % (log.path, ', '.join(sorted(log.rail_columns)), ', '.join(wanted)))


def run_sweep(backend, log, plan, route_name=None, progress=True, stream=None, clock=None):
    # type: (Any, SweepLog, Sequence[SweepPoint], Optional[str], bool, Any, Optional[Callable[[], float]]) -> SweepResult
    """Drive every point of plan not yet in log, appending one row per run. Backend errors propagate
    (after the finished runs are safely in the log); so does KeyboardInterrupt. The progress bar (tqdm, on
    stream, default stderr) starts at the runs already done, so its rate and ETA are this session's."""
    clock = clock or time.monotonic
    route_name = route_name or getattr(backend, 'route_name', None) or ''
    rail_names = backend.rail_names() if hasattr(backend, 'rail_names') else None
    check_log_matches(log, route_name, rail_names)
    done_keys = log.completed_keys()
    todo = [point for point in plan if run_key(*point) not in done_keys]
    result = SweepResult(len(plan), len(plan) - len(todo))
    if result.already_done:
        LOGGER.info('%s: %d of %d runs already recorded, %d to go', log.path, result.already_done, len(plan), len(todo))
    stream = sys.stderr if stream is None else stream
    interactive = bool(getattr(stream, 'isatty', lambda: False)())
    bar = tqdm(total=len(plan), initial=result.already_done, desc='sweep', unit='run', file=stream,
               disable=not progress,
               mininterval=BAR_INTERVAL_S if interactive else BAR_INTERVAL_NOT_A_TTY_S,
               postfix='resuming' if result.already_done else None)
    started = clock()
    try:
        for f_hz, s_max_mps, run in todo:
            record = _complete_record(backend.run_pair(f_hz, s_max_mps, run), f_hz, s_max_mps, run, route_name)
            log.append(record)
            result.recorded += 1
            if not record['succeeded']:
                result.failed += 1
                LOGGER.warning('run f=%.4g GHz s_max=%.2f m/s #%d did not reach its goal (recorded as failed)',
                               f_hz / 1e9, s_max_mps, run)
            bar.set_postfix_str(_note(record), refresh=False)
            bar.update(1)
    finally:
        result.elapsed_s = clock() - started
        bar.close()
    return result


def _complete_record(record, f_hz, s_max_mps, run, route_name):
    # type: (Dict[str, Any], float, float, int, str) -> Dict[str, Any]
    if not isinstance(record, dict):
        raise SweepError('the backend returned %r for f=%.0f Hz, s_max=%g m/s, run %d: expected a dict'
                         % (record, f_hz, s_max_mps, run))
    complete = dict(record)
    complete.update({'f_hz': f_hz, 's_max_mps': s_max_mps, 'run': run})
    complete.setdefault('route', route_name)
    return complete


def _note(record):
    # type: (Dict[str, Any]) -> str
    return 'f %.3f GHz s_max %.2f run %d: %s, %.1f s, %.0f J' % (
        record['f_hz'] / 1e9, record['s_max_mps'], record['run'], 'ok' if record['succeeded'] else 'FAILED',
        float(record.get('duration_s', float('nan'))), float(record.get('energy_j', float('nan'))))
