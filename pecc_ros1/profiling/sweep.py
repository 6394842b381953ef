"""The profiling sweep: every (f, s_max) pair of a grid, N runs each, one SweepLog row per run.

    rosrun pecc_ros1 profile_sweep --out SWEEP.csv [--route NAME] [--f-hz LIST] [--s-max-list LIST]
        [--runs 5] [--order run|pair] [--backend sim|ros] [--dry-run] [--quiet] [backend options]

The loop is ROS-free; a backend runs one route at one pair. A backend is any object with
    run_pair(f_hz, s_max_mps, run_index) -> dict   one run's record: the SweepLog columns (see
                                                   pecc_ros1.profiling.sweep_log) except f_hz, s_max_mps and run,
                                                   which the loop fills in; 'route' defaults to route_name
and optionally
    route_name                         the route it drives (str; recorded in each row)
    available_frequencies_hz() -> list  the frequencies it can set [Hz] (None: any)
    rail_names() -> list               the rails it meters (checked against an existing log's columns)
    close()                            restore what it changed; called once at the end, also on errors.
run_pair raises BackendError when it cannot drive at all (a run that fails to reach its goal is a
record with succeeded False, not an error). Backends: SimSweepBackend here (the simulated AGR, in process); pecc_ros1.ros.tools.sweep_backend (a robot with
move_base, or the simulated AGR's ROS node).

The grid: F = the backend's available frequencies within [1.11, 2.27] GHz (the paper's range: below
1.11 GHz the robot cannot drive at high caps), or --f-hz; S = 0.4..2.4 m/s in 0.4 steps, or --s-max-list.
Resumable: runs already in the log are skipped, each finished run is appended and fsynced at once, so
a crash (or Ctrl-C) loses at most the run in progress; re-run the same command to go on.
Order 'run' (default) drives every pair once before any pair a second time: a sweep stopped early still
covers the whole grid, and slow drifts (battery voltage, temperature) spread over all pairs instead of
biasing some. Order 'pair' drives a pair's runs back to back (as the paper).
"""
import argparse
import logging
import math
import sys
import time
import zlib
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple

from pecc_ros1.run_stats import percentile, reaction_distance_m, weighted_percentile
from pecc_ros1.progress import ProgressBar, format_seconds
from pecc_ros1.profiling.sweep_log import SweepLog, SweepLogError, rail_column, run_key

LOGGER = logging.getLogger(__name__)

F_WINDOW_HZ = (1.11e9, 2.27e9)
DEFAULT_S_MAX_LIST_MPS = (0.4, 0.8, 1.2, 1.6, 2.0, 2.4)
DEFAULT_RUNS = 5
DEFAULT_SIM_ROUTE = 'profiling'
ORDERS = ('run', 'pair')
# Below this a value given as a frequency in Hz is surely kHz (sysfs), MHz or GHz.
MIN_PLAUSIBLE_F_HZ = 1e7
# An explicit frequency matches an available one within this (sysfs is in kHz).
F_MATCH_TOLERANCE_HZ = 500.0

SweepPoint = Tuple[float, float, int]  # (f_hz, s_max_mps, run index)


class SweepError(ValueError):
    """A sweep that cannot start or go on (empty grid, bad option, a log of another route...)."""


class BackendError(RuntimeError):
    """A backend cannot drive (move_base or an actuator unreachable...); the finished runs stay logged."""


# ---------------------------------------------------------------------- the grid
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
    return sorted({round(v, 6) for v in values})


def speed_range(start_mps, stop_mps, step_mps):
    # type: (float, float, float) -> List[float]
    """start, start + step, ..., stop; the span must be a whole number of steps."""
    if not (start_mps > 0 and stop_mps >= start_mps and step_mps > 0):
        raise SweepError('speed range: need 0 < START <= STOP and STEP > 0, got %g:%g:%g'
                         % (start_mps, stop_mps, step_mps))
    steps = (stop_mps - start_mps) / step_mps
    if abs(steps - round(steps)) > 1e-6:
        raise SweepError('speed range %g..%g m/s is not a whole number of %g m/s steps' % (start_mps, stop_mps, step_mps))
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
        raise SweepError('the sweep grid is empty (%d frequencies x %d speed caps)' % (len(f_hz_list), len(s_max_list_mps)))
    if int(runs) < 1:
        raise SweepError('--runs must be at least 1, got %r' % runs)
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


# ---------------------------------------------------------------------- the loop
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
    (after the finished runs are safely in the log); so does KeyboardInterrupt."""
    clock = clock or time.monotonic
    route_name = route_name or getattr(backend, 'route_name', None) or ''
    rail_names = backend.rail_names() if hasattr(backend, 'rail_names') else None
    check_log_matches(log, route_name, rail_names)
    done_keys = log.completed_keys()
    todo = [point for point in plan if run_key(*point) not in done_keys]
    result = SweepResult(len(plan), len(plan) - len(todo))
    if result.already_done:
        LOGGER.info('%s: %d of %d runs already recorded, %d to go', log.path, result.already_done, len(plan), len(todo))
    bar = ProgressBar(len(plan), 'sweep', stream=stream, initial=result.already_done,
                      steps=min(len(plan), 100), clock=clock) if progress else None
    started = clock()
    if bar is not None:
        bar.update(result.already_done, 'resuming' if result.already_done else '')
    try:
        for f_hz, s_max_mps, run in todo:
            record = _complete_record(backend.run_pair(f_hz, s_max_mps, run), f_hz, s_max_mps, run, route_name)
            log.append(record)
            result.recorded += 1
            if not record['succeeded']:
                result.failed += 1
                LOGGER.warning('run f=%.4g GHz s_max=%.2f m/s #%d did not reach its goal (recorded as failed)',
                               f_hz / 1e9, s_max_mps, run)
            if bar is not None:
                bar.update(result.already_done + result.recorded, _note(record))
    finally:
        result.elapsed_s = clock() - started
        if bar is not None:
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


# ---------------------------------------------------------------------- a robot's runs (ROS-free parts)
class Pose2D(object):
    """A goal pose in the route's frame: x_m, y_m [m], yaw_rad [rad]."""

    __slots__ = ('x_m', 'y_m', 'yaw_rad')

    def __init__(self, x_m, y_m, yaw_rad=0.0):
        # type: (float, float, float) -> None
        self.x_m = float(x_m)
        self.y_m = float(y_m)
        self.yaw_rad = float(yaw_rad)

    def __eq__(self, other):
        return isinstance(other, Pose2D) and (self.x_m, self.y_m, self.yaw_rad) == (other.x_m, other.y_m, other.yaw_rad)

    def __repr__(self):
        return 'Pose2D(%g, %g, %g)' % (self.x_m, self.y_m, self.yaw_rad)


class RouteGoals(object):
    """A route for move_base: its name, frame, the goals driven in order, and an optional start pose
    the robot is driven back to (not metered) before each run."""

    def __init__(self, name, goals, frame_id='map', start=None, source='<route>'):
        # type: (str, List[Pose2D], str, Optional[Pose2D], str) -> None
        self.name = name
        self.goals = list(goals)
        self.frame_id = frame_id
        self.start = start
        self.source = source

    def __repr__(self):
        return 'RouteGoals(%r, %d goals, frame %r, start %r)' % (self.name, len(self.goals), self.frame_id, self.start)


def load_route_goals(path):
    # type: (str) -> RouteGoals
    """A route file (YAML)::

        name: AB                 # recorded in the sweep log's route column (default: the file name)
        frame_id: map            # frame of the poses (default map)
        start: {x: 0.0, y: 0.0, yaw: 0.0}   # optional: driven to, unmetered, before each run
        goals:                   # driven in order; one run = all of them
          - {x: 12.5, y: 0.0, yaw: 0.0}
          - {x: 12.5, y: 8.0, yaw: 1.5708}

    SweepError names the file and the field on bad input.
    """
    import io
    import os
    import yaml
    try:
        with io.open(path, encoding='utf-8') as stream:
            data = yaml.safe_load(stream)
    except (IOError, OSError) as error:
        raise SweepError('%s: cannot read the route file: %s' % (path, error))
    except yaml.YAMLError as error:
        raise SweepError('%s: not valid YAML: %s' % (path, error))
    if not isinstance(data, dict):
        raise SweepError('%s: expected a mapping with goals (and name, frame_id, start)' % path)
    unknown = sorted(set(data) - {'name', 'frame_id', 'start', 'goals'})
    if unknown:
        raise SweepError('%s: unknown field(s) %s' % (path, ', '.join(str(k) for k in unknown)))
    goals = data.get('goals')
    if not isinstance(goals, list) or not goals:
        raise SweepError('%s: goals must be a non-empty list of {x, y, yaw} poses' % path)
    name = str(data.get('name') or os.path.splitext(os.path.basename(path))[0])
    frame_id = str(data.get('frame_id') or 'map')
    start = _pose(data['start'], '%s: start' % path) if data.get('start') is not None else None
    return RouteGoals(name, [_pose(goal, '%s: goals[%d]' % (path, index)) for index, goal in enumerate(goals)],
                      frame_id=frame_id, start=start, source=path)


def _pose(value, where):
    # type: (Any, str) -> Pose2D
    if not isinstance(value, dict) or 'x' not in value or 'y' not in value:
        raise SweepError('%s: expected {x: .., y: .., yaw: ..} [m, m, rad], got %r' % (where, value))
    unknown = sorted(set(value) - {'x', 'y', 'yaw'})
    if unknown:
        raise SweepError('%s: unknown field(s) %s (a pose has x, y, yaw)' % (where, ', '.join(str(k) for k in unknown)))
    numbers = []
    for key in ('x', 'y', 'yaw'):
        number = value.get(key, 0.0)
        if isinstance(number, bool) or not isinstance(number, (int, float)) or not math.isfinite(number):
            raise SweepError('%s: %s must be a finite number, got %r' % (where, key, number))
        numbers.append(float(number))
    return Pose2D(*numbers)


# As the simulator's stopped_speed_mps: slower counts as standing (not part of the RD speed).
MOVING_SPEED_MPS = 0.05


class RunRecorder(object):
    """One run's measurements from time-stamped samples, and its SweepLog record.

    The ros backend feeds it from topics; times are ROS times [s]; stop(end_s) ends the run. Rails are
    integrated by the core EnergyMeter over exactly [start_s, end_s]: each rail's last value before the
    start is taken as its value at the start, and its last value as its value at the end; samples and
    latencies after end_s are ignored, odometry only counts for the step that reaches the end pose.
    Percentiles and RD come from pecc_ros1.run_stats, as the simulator's, so robot and sim rows mean the same.
    """

    def __init__(self, rail_names, start_s, last_rail_power_w=None, stale_after_s=1.0):
        # type: (Sequence[str], float, Optional[Dict[str, float]], float) -> None
        from pecc_ros1.energy import EnergyMeter
        self.start_s = float(start_s)
        self.meter = EnergyMeter(list(rail_names), stale_after_s=stale_after_s)
        for rail, power_w in (last_rail_power_w or {}).items():
            if rail in self.meter.rails:
                self.meter.add_sample(rail, self.start_s, power_w)
        self.latencies_s = []  # type: List[float]
        self.distance_m = 0.0
        self._speeds_mps = []  # type: List[float]
        self._weights_s = []  # type: List[float]
        self._last_odom = None  # type: Optional[Tuple[float, float, float, float]]
        self.last_odometry_s = -math.inf  # stamp of the newest odometry sample
        self.end_s = None  # type: Optional[float]
        self.bad_odometry = 0

    def _within(self, stamp_s):
        # type: (float) -> bool
        return stamp_s >= self.start_s and (self.end_s is None or stamp_s <= self.end_s)

    def add_rail_sample(self, rail, stamp_s, power_w):
        # type: (str, float, float) -> None
        if self._within(stamp_s):
            self.meter.add_sample(rail, stamp_s, power_w)

    def add_latency(self, stamp_s, latency_s):
        # type: (float, float) -> None
        """A latency closed at stamp_s (the command's time)."""
        if self._within(stamp_s) and math.isfinite(latency_s) and latency_s >= 0.0:
            self.latencies_s.append(float(latency_s))

    def stop(self, end_s):
        # type: (float) -> None
        self.end_s = max(float(end_s), self.start_s)

    def add_odometry(self, stamp_s, x_m, y_m, speed_mps):
        # type: (float, float, float, float) -> None
        """One odometry sample: the path length grows by the pose step, the speed is weighted by the time
        to the previous sample (time-weighted percentile)."""
        if not all(math.isfinite(v) for v in (stamp_s, x_m, y_m, speed_mps)):
            self.bad_odometry += 1
            return
        if stamp_s < self.start_s or (self.end_s is not None and self.last_odometry_s >= self.end_s):
            return
        self.last_odometry_s = max(self.last_odometry_s, stamp_s)
        previous = self._last_odom
        self._last_odom = (stamp_s, x_m, y_m, abs(speed_mps))
        if previous is None:
            return
        dt_s = stamp_s - previous[0]
        if dt_s <= 0.0:
            self.bad_odometry += 1  # out of order or a clock reset: no step to account
            return
        self.distance_m += math.hypot(x_m - previous[1], y_m - previous[2])
        speed = 0.5 * (previous[3] + abs(speed_mps))
        if speed > MOVING_SPEED_MPS:
            self._speeds_mps.append(speed)
            self._weights_s.append(dt_s)

    def record(self, succeeded, route_name):
        # type: (bool, str) -> Dict[str, Any]
        """The run's SweepLog record (without f_hz, s_max_mps, run: the sweep adds them); after stop()."""
        if self.end_s is None:
            raise ValueError('RunRecorder.record() before stop()')
        end_s = self.end_s
        duration_s = end_s - self.start_s
        for rail, state in self.meter.rails.items():
            if state.last_stamp_s is not None and end_s > state.last_stamp_s:
                self.meter.add_sample(rail, end_s, state.last_power_w)
        stale = self.meter.update(end_s)
        if stale:
            LOGGER.warning('rails %s went silent during the run: their energy is partly estimated', ', '.join(stale))
        missing = self.meter.never_seen_rails()
        nan = float('nan')
        per_second = (lambda value: value / duration_s) if duration_s > 0 else (lambda value: nan)
        latencies = self.latencies_s
        latency_mean_s = sum(latencies) / len(latencies) if latencies else nan
        speed_p95_mps = weighted_percentile(self._speeds_mps, self._weights_s, 95.0) if self._speeds_mps else 0.0
        record = {
            'route': route_name, 'duration_s': duration_s, 'distance_m': self.distance_m,
            'energy_j': nan if missing else self.meter.energy_j,
            'power_w': nan if missing else per_second(self.meter.energy_j),
            'latency_mean_s': latency_mean_s,
            'latency_p95_s': percentile(latencies, 95.0) if latencies else nan,
            'latency_max_s': max(latencies) if latencies else nan,
            'avg_speed_mps': per_second(self.distance_m),
            'rd_m': reaction_distance_m(speed_p95_mps, latency_mean_s) if latencies else nan,
            'succeeded': bool(succeeded),
        }
        for rail, state in self.meter.rails.items():
            record[rail_column(rail)] = nan if state.last_stamp_s is None else per_second(state.energy_j)
        return record


# ---------------------------------------------------------------------- the sim backend
class SimSweepBackend(object):
    """The simulated AGR in process: one pecc_ros1.sim run per call, seeded by (pair, run index)."""

    def __init__(self, route_name=DEFAULT_SIM_ROUTE, base_seed=0, available_khz=None):
        # type: (str, int, Optional[Sequence[int]]) -> None
        from pecc_ros1.testing.fake_sysfs import XAVIER_CARMEL_FREQUENCIES_KHZ
        from pecc_ros1.sim import routes
        try:
            routes.get_route(route_name)
        except routes.UnknownRouteError as error:
            raise SweepError('--route: %s' % error)
        self.route_name = route_name
        self.base_seed = int(base_seed)
        self._available_khz = tuple(available_khz or XAVIER_CARMEL_FREQUENCIES_KHZ)

    def available_frequencies_hz(self):
        # type: () -> List[float]
        """The simulated robot is an AGX Xavier: its Carmel cpufreq table."""
        return [khz * 1000.0 for khz in self._available_khz]

    def rail_names(self):
        # type: () -> List[str]
        from pecc_ros1.sim import compute
        return list(compute.RAILS)

    def run_pair(self, f_hz, s_max_mps, run_index):
        # type: (float, float, int) -> Dict[str, Any]
        from pecc_ros1.sim.run import run_fixed_pair, sweep_row
        seed = run_seed(self.base_seed, f_hz, s_max_mps, run_index)
        return dict(sweep_row(run_fixed_pair(self.route_name, seed, f_hz, s_max_mps), run=run_index))

    def close(self):
        # type: () -> None
        pass


# ---------------------------------------------------------------------- command line
def requested_backend(argv):
    # type: (Sequence[str]) -> str
    """The --backend in argv (default sim), for the script to pick the module without parsing it all."""
    parser = argparse.ArgumentParser(add_help=False)
    parser.add_argument('--backend', default='sim')
    return parser.parse_known_args(list(argv))[0].backend


def build_parser(add_backend_arguments=None):
    # type: (Optional[Callable[[argparse.ArgumentParser], None]]) -> argparse.ArgumentParser
    parser = argparse.ArgumentParser(
        prog='profile_sweep', description='Profile the robot over (f, s_max) pairs: drive a route N times at '
        'each pair and log power, latency, speed, energy and reaction distance per run (resumable CSV).',
        epilog='The ros backend\'s options (goals file, rails, actuators, topics): profile_sweep --backend ros --help.')
    parser.add_argument('--out', required=True, help='the sweep log (CSV); an existing one is resumed')
    parser.add_argument('--backend', choices=('sim', 'ros'), default='sim',
                        help='sim: the simulated AGR in process (default); ros: a robot through move_base')
    parser.add_argument('--route', help='route name recorded in the log (sim: one of pecc_ros1.sim.routes, '
                        'default %s; ros: default the goals file\'s name)' % DEFAULT_SIM_ROUTE)
    parser.add_argument('--f-hz', help='frequencies [Hz], comma-separated (default: the available ones in '
                        '%.2f..%.2f GHz)' % (F_WINDOW_HZ[0] / 1e9, F_WINDOW_HZ[1] / 1e9))
    parser.add_argument('--s-max-list', help='speed caps [m/s]: 0.4,0.8,1.2 or START:STOP:STEP '
                        '(default 0.4:2.4:0.4)')
    parser.add_argument('--runs', type=int, default=DEFAULT_RUNS, help='runs per pair (default %d)' % DEFAULT_RUNS)
    parser.add_argument('--order', choices=ORDERS, default='run',
                        help='run: every pair once, then again (default); pair: all runs of a pair in a row')
    parser.add_argument('--dry-run', action='store_true', help='print the grid and what is left, drive nothing')
    parser.add_argument('--quiet', action='store_true', help='no progress bar')
    if add_backend_arguments is not None:
        add_backend_arguments(parser)
    return parser


def add_sim_arguments(parser):
    # type: (argparse.ArgumentParser) -> None
    group = parser.add_argument_group('sim backend')
    group.add_argument('--seed', type=int, default=0, help='base seed; each run\'s seed derives from it, the pair '
                       'and the run index (default 0)')


def grid_for(args, backend):
    # type: (argparse.Namespace, Any) -> Tuple[List[float], List[float]]
    available = backend.available_frequencies_hz() if hasattr(backend, 'available_frequencies_hz') else None
    if args.f_hz:
        f_hz_list = check_against_available(parse_frequencies(args.f_hz), available)
    elif available:
        f_hz_list = frequencies_in_window(available)
    else:
        raise SweepError('the backend cannot list its frequencies (no scaling_available_frequencies): give --f-hz')
    s_list = parse_speeds(args.s_max_list) if args.s_max_list else list(DEFAULT_S_MAX_LIST_MPS)
    return f_hz_list, s_list


def run_cli(args, backend, stream=None):
    # type: (argparse.Namespace, Any, Any) -> int
    """The sweep for parsed args on backend (closed at the end); exit status 0, or 2 on bad input."""
    stream = stream if stream is not None else sys.stderr
    try:
        f_hz_list, s_list = grid_for(args, backend)
        plan = sweep_plan(f_hz_list, s_list, args.runs, args.order)
        log = SweepLog(args.out)
        if args.dry_run:
            return _dry_run(args, log, plan, f_hz_list, s_list, stream)
        stream.write('profile_sweep: %d frequencies (%.4g..%.4g GHz) x %d speed caps (%g..%g m/s) x %d runs '
                     '= %d runs -> %s\n' % (len(f_hz_list), f_hz_list[0] / 1e9, f_hz_list[-1] / 1e9, len(s_list),
                                            s_list[0], s_list[-1], args.runs, len(plan), args.out))
        result = run_sweep(backend, log, plan, progress=not args.quiet, stream=stream)
    except (SweepError, SweepLogError) as error:
        stream.write('profile_sweep: error: %s\n' % error)
        return 2
    except BackendError as error:
        stream.write('\nprofile_sweep: error: %s\nthe finished runs are in %s: run the same command to go on\n'
                     % (error, args.out))
        return 1
    except KeyboardInterrupt:
        stream.write('\nprofile_sweep: interrupted; the finished runs are in %s: run the same command to go on\n'
                     % args.out)
        return 130
    finally:
        backend.close()
    stream.write('profile_sweep: %d runs recorded now (%d failed), %d were already done, %s; log %s\n'
                 % (result.recorded, result.failed, result.already_done, format_seconds(result.elapsed_s), args.out))
    return 0


def _dry_run(args, log, plan, f_hz_list, s_list, stream):
    done = log.completed_keys()
    left = sum(1 for point in plan if run_key(*point) not in done)
    stream.write('F [Hz]: %s\nS [m/s]: %s\nruns per pair: %d, order %s: %d runs, %d already in %s, %d to drive\n'
                 % (','.join('%.0f' % f for f in f_hz_list), ','.join('%g' % s for s in s_list), args.runs,
                    args.order, len(plan), len(plan) - left, args.out, left))
    return 0


def main(argv=None):
    # type: (Optional[Sequence[str]]) -> int
    """profile_sweep with the sim backend (the ros backend's main is pecc_ros1.ros.tools.sweep_backend.main)."""
    logging.basicConfig(level=logging.WARNING, format='%(levelname)s %(name)s: %(message)s')
    logging.getLogger('pecc_ros1').setLevel(logging.INFO)
    args = build_parser(add_sim_arguments).parse_args(argv)
    if args.backend != 'sim':
        sys.stderr.write('profile_sweep: error: --backend %s runs through scripts/profile_sweep '
                         '(pecc_ros1.ros.tools.sweep_backend.main)\n' % args.backend)
        return 2
    try:
        backend = SimSweepBackend(args.route or DEFAULT_SIM_ROUTE, base_seed=args.seed)
    except SweepError as error:
        sys.stderr.write('profile_sweep: error: %s\n' % error)
        return 2
    return run_cli(args, backend)


# ---------------------------------------------------------------------- the reference profile
def build_reference_parser():
    # type: () -> argparse.ArgumentParser
    parser = argparse.ArgumentParser(
        prog='make_reference_profile', description='Profile the simulated AGR over the paper\'s grid (16 Xavier '
        'frequencies 1113600-2265600 kHz x s_max 0.4..2.4 m/s step 0.4, 5 runs) with the sim backend, train the '
        'models (train_models) and write the lookup table over 16 x 51 pairs (speed step 0.04 m/s).')
    parser.add_argument('--out', required=True, help='the profile CSV to write (e.g. config/profiles/xavier_reference.csv)')
    parser.add_argument('--work-dir', help='sweep log, models, plots and report (default OUT.work/); a sweep '
                        'log already there is resumed')
    parser.add_argument('--route', default=DEFAULT_SIM_ROUTE, help='sim route (default %s)' % DEFAULT_SIM_ROUTE)
    parser.add_argument('--runs', type=int, default=DEFAULT_RUNS, help='runs per pair (default %d)' % DEFAULT_RUNS)
    parser.add_argument('--seed', type=int, default=0, help='sweep and training seed (default 0)')
    parser.add_argument('--s-step', type=float, default=0.04, help='speed step of the table (default 0.04 m/s)')
    parser.add_argument('--epochs', type=int, help='training epochs (default: train_models\' own)')
    parser.add_argument('--no-plots', action='store_true', help='skip the PNG plots of the models')
    parser.add_argument('--quiet', action='store_true', help='no progress bars')
    return parser


REFERENCE_LABEL = (
    'Jetson AGX Xavier reference profile, derived from the figures the PECC paper publishes: made by profiling',
    'the simulated AGR (pecc_ros1.sim, calibrated to those figures: test/unit/test_sim_calibration.py) over the',
    "paper's grid and training the default models. Regenerate: rosrun pecc_ros1 make_reference_profile --out FILE",
)


def make_reference_profile_main(argv=None):
    # type: (Optional[Sequence[str]]) -> int
    """profile_sweep --backend sim over the paper's grid, then train_models, then copy its profile.csv to
    --out: the documented way the shipped reference profile is made."""
    import os
    from pecc_ros1.models import cli as train_cli
    from pecc_ros1.profile import Profile
    args = build_reference_parser().parse_args(argv)
    work_dir = args.work_dir or (os.path.splitext(args.out)[0] + '.work')
    if not os.path.isdir(work_dir):
        os.makedirs(work_dir)
    sweep_path = os.path.join(work_dir, 'sweep.csv')
    models_dir = os.path.join(work_dir, 'models')
    started = time.monotonic()
    sweep_argv = ['--out', sweep_path, '--route', args.route, '--runs', str(args.runs), '--seed', str(args.seed)]
    status = main(sweep_argv + (['--quiet'] if args.quiet else []))
    if status != 0:
        return status
    swept = time.monotonic()
    train_argv = ['--runs', sweep_path, '--out-dir', models_dir, '--f-from-runs', '--s-min', '0.4', '--s-max', '2.4',
                  '--s-step', repr(args.s_step), '--seed', str(args.seed)]
    train_argv += ['--epochs', str(args.epochs)] if args.epochs else []
    train_argv += [flag for flag, given in (('--quiet', args.quiet), ('--no-plots', args.no_plots)) if given]
    status = train_cli.main(train_argv)
    if status != 0:
        return status
    out_dir = os.path.dirname(os.path.abspath(args.out))
    if not os.path.isdir(out_dir):
        os.makedirs(out_dir)
    profile = Profile.from_csv(os.path.join(models_dir, 'profile.csv'))
    profile.comments = list(REFERENCE_LABEL) + profile.comments
    profile.write_csv(args.out)
    done = time.monotonic()
    sys.stderr.write('make_reference_profile: %s written (sweep %s, training %s, total %s; sweep log, models, '
                     'plots and report in %s)\n' % (args.out, format_seconds(swept - started),
                                                     format_seconds(done - swept), format_seconds(done - started),
                                                     work_dir))
    return 0
