"""The profiling sweep's CSV log: one row per run of the robot (or the simulator) at one (f, s_max) pair.

In the core because two sides share it: pecc_ros1.profiling writes it, train_models (pecc_ros1.models) reads it.

Columns, in this order (the header is the first line)::

    f_hz,s_max_mps,run,route,duration_s,distance_m,energy_j,power_w,power_<RAIL>_w...,
    latency_mean_s,latency_p95_s,latency_max_s,avg_speed_mps,rd_m,succeeded

- f_hz: CPU frequency [Hz]; s_max_mps: the local planner's speed cap [m/s]; run: index of the repetition
  (0, 1, ...) at that pair; route: a free-text route name (e.g. "AB").
- duration_s [s], distance_m [m], energy_j [J]: the run's travel time, travelled distance and total energy;
  power_w [W]: its average total power; power_<RAIL>_w [W]: the average power of each rail (any number of
  rails, e.g. power_VDD_IN_w; the set is fixed by the header).
- latency_mean_s, latency_p95_s, latency_max_s [s]: end-to-end latency statistics; avg_speed_mps [m/s];
  rd_m [m]: the reaction distance (speed x e2e latency); succeeded: 1 if the run reached its goal, else 0.

Measurements may be 'nan' (e.g. no latency sample in a failed run); they are never negative.

The log is resumable: SweepLog.completed_keys() gives the (f_hz, s_max_mps, run) already recorded, so a
re-started sweep skips them. append() flushes and fsyncs each row, so a crash loses at most the run in
progress; a truncated last line (a crash mid-write: no final newline) is ignored with a warning, and cut
off before the next append. Errors name the file, the line and the field (SweepLogError).
"""
import csv
import io
import logging
import math
import os
import re
from typing import Any, Dict, List, Optional, Sequence, Set, Tuple

LOGGER = logging.getLogger(__name__)

KEY_COLUMNS = ('f_hz', 's_max_mps', 'run')
COLUMNS_BEFORE_RAILS = ('f_hz', 's_max_mps', 'run', 'route', 'duration_s', 'distance_m', 'energy_j', 'power_w')
COLUMNS_AFTER_RAILS = ('latency_mean_s', 'latency_p95_s', 'latency_max_s', 'avg_speed_mps', 'rd_m', 'succeeded')
BASE_COLUMNS = COLUMNS_BEFORE_RAILS + COLUMNS_AFTER_RAILS
# Non-negative measurements; 'nan' is allowed for them (a failed run may lack some).
MEASUREMENT_COLUMNS = ('duration_s', 'distance_m', 'energy_j', 'power_w', 'latency_mean_s', 'latency_p95_s',
                       'latency_max_s', 'avg_speed_mps', 'rd_m')
_RAIL_COLUMN = re.compile(r'^power_([A-Za-z0-9_]+)_w$')
# A run's row is ~300 bytes: 64 MiB is ~200 000 runs, twice the most a sweep plans (profiling.grid).
MAX_SWEEP_LOG_BYTES = 64 * 1024 * 1024

RunKey = Tuple[int, float, int]


class SweepLogError(ValueError):
    """A sweep log that cannot be used; the message names the file, the line and the field."""


def rail_column(rail_name):
    # type: (str) -> str
    """The column name of a rail's average power: 'VDD IN' -> 'power_VDD_IN_w'."""
    cleaned = re.sub(r'[^A-Za-z0-9_]+', '_', rail_name.strip()).strip('_')
    if not cleaned:
        raise SweepLogError('rail name %r has no usable characters' % rail_name)
    return 'power_%s_w' % cleaned


def is_rail_column(name):
    # type: (str) -> bool
    return name != 'power_w' and _RAIL_COLUMN.match(name) is not None


def run_key(f_hz, s_max_mps, run):
    # type: (float, float, int) -> RunKey
    """The key a run is recorded under. Rounded so that 0.4 + 0.04 * k style arithmetic still matches."""
    return (int(round(float(f_hz))), round(float(s_max_mps), 6), int(run))


def header_for(rail_columns):
    # type: (Sequence[str]) -> List[str]
    return list(COLUMNS_BEFORE_RAILS) + sorted(rail_columns) + list(COLUMNS_AFTER_RAILS)


class SweepLog(object):
    """An append-only, resumable sweep log at path (created on the first append)."""

    def __init__(self, path):
        # type: (str) -> None
        self.path = path
        self._header = None  # type: Optional[List[str]]
        self._runs = []  # type: List[Dict[str, Any]]
        self._keys = set()  # type: Set[RunKey]
        self._complete_bytes = 0  # file length up to the last complete line
        if os.path.exists(path):
            self._header, self._runs, self._complete_bytes = _read(path)
            self._keys = {run_key(r['f_hz'], r['s_max_mps'], r['run']) for r in self._runs}

    @property
    def rail_columns(self):
        # type: () -> List[str]
        """The power_<RAIL>_w columns of this log ([] before the first row is written)."""
        return [name for name in (self._header or []) if is_rail_column(name)]

    def completed_keys(self):
        # type: () -> Set[RunKey]
        """The run_key(f_hz, s_max_mps, run) of every run recorded (succeeded or not)."""
        return set(self._keys)

    def has_run(self, f_hz, s_max_mps, run):
        # type: (float, float, int) -> bool
        return run_key(f_hz, s_max_mps, run) in self._keys

    def runs(self):
        # type: () -> List[Dict[str, Any]]
        """The recorded runs, as read_runs() returns them."""
        return [dict(r) for r in self._runs]

    def append(self, record):
        # type: (Dict[str, Any]) -> None
        """Write one run (a dict with every column; rails as power_<RAIL>_w keys), flushed and fsynced."""
        header = self._header or header_for([k for k in record if is_rail_column(k)])
        row = _row_for(record, header, self.path)
        key = run_key(row['f_hz'], row['s_max_mps'], row['run'])
        if key in self._keys:
            raise SweepLogError('%s: run f_hz=%d, s_max_mps=%g, run=%d is already recorded' % ((self.path,) + key))
        out = io.StringIO()
        writer = csv.writer(out, lineterminator='\n')
        if self._header is None:
            writer.writerow(header)
        writer.writerow([_format_cell(row[name]) for name in header])
        try:
            self._write(out.getvalue(), creating=self._header is None)
        except (IOError, OSError) as error:
            raise SweepLogError('%s: cannot write the sweep log: %s' % (self.path, error))
        self._header = header
        self._runs.append(row)
        self._keys.add(key)

    def _write(self, text, creating):
        # type: (str, bool) -> None
        existed = os.path.exists(self.path)
        if existed:
            self._cut_truncated_tail()
        data = text.encode('utf-8')
        with io.open(self.path, 'ab') as stream:
            stream.write(data)
            stream.flush()
            os.fsync(stream.fileno())
        self._complete_bytes += len(data)
        if creating and not existed:
            _fsync_directory(os.path.dirname(os.path.abspath(self.path)))

    def _cut_truncated_tail(self):
        # A crash mid-write leaves a partial line: appending behind it would glue two rows together.
        if os.path.getsize(self.path) > self._complete_bytes:
            LOGGER.warning('%s: cutting off a truncated last line before appending', self.path)
            with io.open(self.path, 'r+b') as stream:
                stream.truncate(self._complete_bytes)
                stream.flush()
                os.fsync(stream.fileno())


def read_runs(path):
    # type: (str) -> List[Dict[str, Any]]
    """The runs of a sweep log: numeric fields as float, run as int, route as str, succeeded as bool."""
    if not os.path.exists(path):
        raise SweepLogError('%s: no such sweep log' % path)
    return _read(path)[1]


def check_log_path(path):
    # type: (str) -> None
    """SweepLogError unless path is absent or a regular file: a device (/dev/full, /dev/zero), a pipe or
    a directory is no log to resume from or append to."""
    if os.path.exists(path) and not os.path.isfile(path):
        raise SweepLogError('%s: not a regular file (a directory, a device or a pipe): a sweep log must be a file'
                            % path)


def _read(path):
    # type: (str) -> Tuple[Optional[List[str]], List[Dict[str, Any]], int]
    check_log_path(path)
    try:
        with io.open(path, 'rb') as stream:
            data = stream.read(MAX_SWEEP_LOG_BYTES + 1)
    except (IOError, OSError) as error:
        raise SweepLogError('%s: cannot read the sweep log: %s' % (path, error))
    if len(data) > MAX_SWEEP_LOG_BYTES:
        raise SweepLogError('%s: larger than %d bytes: not a sweep log' % (path, MAX_SWEEP_LOG_BYTES))
    try:
        text = data.decode('utf-8')
    except UnicodeDecodeError as error:
        raise SweepLogError('%s: not UTF-8 text: %s' % (path, error))
    lines = text.splitlines(True)
    complete_bytes = len(data)
    if lines and not lines[-1].endswith('\n'):
        LOGGER.warning('%s: line %d is truncated (no final newline, a crash mid-write?): ignored',
                       path, len(lines))
        complete_bytes -= len(lines[-1].encode('utf-8'))
        lines.pop()
    if not lines:
        return None, [], complete_bytes
    header = _parse_header(lines[0], path)
    runs = []  # type: List[Dict[str, Any]]
    seen = {}  # type: Dict[RunKey, int]
    for number, line in enumerate(lines[1:], start=2):
        if not line.strip():
            continue
        try:
            cells = next(csv.reader([line]))
        except csv.Error as error:  # a cell beyond csv's field limit; NUL bytes before Python 3.11
            raise SweepLogError('%s: line %d: not a CSV row: %s' % (path, number, error))
        run = _parse_row(cells, header, path, number)
        key = run_key(run['f_hz'], run['s_max_mps'], run['run'])
        if key in seen:
            raise SweepLogError('%s: line %d: run f_hz=%d, s_max_mps=%g, run=%d repeats line %d'
                                % ((path, number) + key + (seen[key],)))
        seen[key] = number
        runs.append(run)
    return header, runs, complete_bytes


def _parse_header(line, path):
    # type: (str, str) -> List[str]
    try:
        header = [name.strip() for name in next(csv.reader([line]))]
    except csv.Error as error:
        raise SweepLogError('%s: line 1: not a CSV header: %s' % (path, error))
    missing = [name for name in BASE_COLUMNS if name not in header]
    if missing:
        raise SweepLogError('%s: line 1: the header lacks the field(s) %s' % (path, ', '.join(missing)))
    unknown = [name for name in header if name not in BASE_COLUMNS and not is_rail_column(name)]
    if unknown:
        raise SweepLogError('%s: line 1: unknown field(s) %s (rails are named power_<RAIL>_w)'
                            % (path, ', '.join(unknown)))
    if len(set(header)) != len(header):
        raise SweepLogError('%s: line 1: the header repeats a field' % path)
    return header


def _parse_row(cells, header, path, line):
    # type: (List[str], List[str], str, int) -> Dict[str, Any]
    if len(cells) != len(header):
        raise SweepLogError('%s: line %d: %d fields, the header has %d' % (path, line, len(cells), len(header)))
    return _row_for(dict(zip(header, cells)), header, '%s: line %d' % (path, line))


def _row_for(record, header, where):
    # type: (Dict[str, Any], List[str], str) -> Dict[str, Any]
    """Validate and convert one run; `where` prefixes error messages (file, or file: line)."""
    record_rails = sorted(k for k in record if is_rail_column(k))
    header_rails = sorted(k for k in header if is_rail_column(k))
    if record_rails != header_rails:
        raise SweepLogError('%s: the run has rail columns [%s], the log header has [%s]'
                            % (where, ', '.join(record_rails), ', '.join(header_rails)))
    missing = [name for name in header if name not in record]
    if missing:
        raise SweepLogError('%s: the run lacks the field(s) %s' % (where, ', '.join(missing)))
    unknown = sorted(name for name in record if name not in header)
    if unknown:
        raise SweepLogError('%s: unknown field(s) %s' % (where, ', '.join(unknown)))
    row = {}  # type: Dict[str, Any]
    for name in header:
        row[name] = _convert(name, record[name], where)
    return row


def _convert(name, value, where):
    # type: (str, Any, str) -> Any
    if name == 'route':
        text = str(value)
        if '\n' in text or '\r' in text:
            raise SweepLogError('%s: field route must be one line, got %r' % (where, text))
        return text.strip()
    if name == 'succeeded':
        return _convert_flag(value, where)
    if name == 'run':
        number = _as_float(name, value, where)
        if not number.is_integer() or number < 0:
            raise SweepLogError('%s: field run must be a non-negative integer, got %r' % (where, value))
        return int(number)
    number = _as_float(name, value, where)
    if name in ('f_hz', 's_max_mps'):
        if math.isnan(number) or number <= 0:
            raise SweepLogError('%s: field %s must be positive, got %r' % (where, name, value))
    elif number < 0:
        raise SweepLogError('%s: field %s must not be negative, got %r' % (where, name, value))
    return number


def _as_float(name, value, where):
    # type: (str, Any, str) -> float
    if isinstance(value, bool):
        raise SweepLogError('%s: field %s: %r is not a number' % (where, name, value))
    try:
        number = float(value.strip() if hasattr(value, 'strip') else value)
    except (TypeError, ValueError):
        raise SweepLogError('%s: field %s: %r is not a number' % (where, name, value))
    if math.isinf(number):
        raise SweepLogError('%s: field %s: %r is not finite' % (where, name, value))
    return number


def _convert_flag(value, where):
    # type: (Any, str) -> bool
    if isinstance(value, bool):
        return value
    text = str(value).strip().lower()
    if text in ('1', '1.0', 'true'):
        return True
    if text in ('0', '0.0', 'false'):
        return False
    raise SweepLogError('%s: field succeeded must be 0 or 1, got %r' % (where, value))


def _format_cell(value):
    # type: (Any) -> str
    if isinstance(value, bool):
        return '1' if value else '0'
    if isinstance(value, int):
        return '%d' % value
    if isinstance(value, float):
        if math.isnan(value):
            return 'nan'
        if value.is_integer() and abs(value) < 1e15:
            return '%d' % value
        return repr(value)
    return str(value)


def _fsync_directory(directory):
    # type: (str) -> None
    # Makes the new file's directory entry durable; not every platform can open a directory.
    try:
        descriptor = os.open(directory, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(descriptor)
    except OSError:
        pass
    finally:
        os.close(descriptor)
