"""The lookup table over P = F x S: predicted power and reaction distance for every (f, s_max) pair.

Interchange format (CSV, one row per pair, any row order)::

    f_hz,s_max,power_w,rd_m[,extra columns...]

f_hz is the CPU frequency [Hz], s_max the local planner's speed cap [m/s], power_w the predicted total
power [W] and rd_m the predicted reaction distance [m]. Extra columns are allowed: one whose every cell
is a finite number (e.g. avg_speed_mps) is kept in Profile.extra; any other (a note, a label) is ignored
and named in Profile.ignored_columns, except the numeric columns the code uses (NUMERIC_EXTRA_COLUMNS),
whose every cell must be a number. Lines starting with '#' before the header are comments (provenance).

Loading validates the table and raises ProfileError as ``FILE:LINE: field: what`` (FILE: what where no
line applies). Each field must lie in a plausible range (PLAUSIBLE_RANGES: f 10 MHz-10 GHz, s_max
0.01-10 m/s, power 0-2 kW, RD 0-100 m), wide enough for any CPU and ground robot, narrow enough to catch
a unit slip (sysfs speaks kHz and mW): a value that looks like kHz, MHz, GHz or mW says so. The file
must be UTF-8 text (a leading BOM is accepted) of at most MAX_PROFILE_BYTES.
"""
import csv
import io
import math
import os
import re
from typing import Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

from pecc_ros1.pair_grid import MAX_PLAUSIBLE_F_HZ, MIN_PLAUSIBLE_F_HZ

REQUIRED_COLUMNS = ('f_hz', 's_max', 'power_w', 'rd_m')
# Extra columns that calibration and the oracle read: a bad cell there is an error, not a text column.
NUMERIC_EXTRA_COLUMNS = ('avg_speed_mps', 'latency_mean_s')


# Plausible (low, high) per field; low is exclusive for f_hz, s_max and power_w, inclusive for rd_m.
PLAUSIBLE_RANGES = {'f_hz': (MIN_PLAUSIBLE_F_HZ, MAX_PLAUSIBLE_F_HZ), 's_max': (0.01, 10.0), 'power_w': (0.0, 2000.0),
                    'rd_m': (0.0, 100.0)}
UNITS = {'f_hz': 'Hz', 's_max': 'm/s', 'power_w': 'W', 'rd_m': 'm'}
# A 16 x 51 table is ~40 kB; 16 MiB is ~300 000 pairs, far more than a decision can sweep at each tick.
MAX_PROFILE_BYTES = 16 * 1024 * 1024
RAILS_COMMENT = 'rails: '  # the '#' line naming the rails power_w sums (rails_comment, profile_rails)
# The shipped reference profile, relative to the package's directory.
REFERENCE_PROFILE = os.path.join('config', 'profiles', 'xavier_reference.csv')


class ProfileError(ValueError):
    """A profile that cannot be used; the message is FILE:LINE: field: what (FILE: what without a line)."""


class Profile(object):
    """A rectangular grid F x S with power_w[i, j] and rd_m[i, j] for f_hz[i], s_max_mps[j].

    f_hz and s_max_mps are strictly increasing. Flat views (pair order: frequency-major) are
    precomputed because the decision code evaluates every pair at each decision.
    """

    def __init__(self, f_hz, s_max_mps, power_w, rd_m, extra=None, source='<memory>', comments=None):
        # type: (Union[Sequence[float], np.ndarray], Union[Sequence[float], np.ndarray], np.ndarray, np.ndarray, Optional[Dict[str, np.ndarray]], str, Optional[List[str]]) -> None
        self.f_hz = np.asarray(f_hz, dtype=float)
        self.s_max_mps = np.asarray(s_max_mps, dtype=float)
        self.power_w = np.asarray(power_w, dtype=float)
        self.rd_m = np.asarray(rd_m, dtype=float)
        self.extra = {k: np.asarray(v, dtype=float) for k, v in (extra or {}).items()}
        self.source = source
        self.comments = list(comments or [])
        self.ignored_columns = []  # type: List[str]  # non-numeric extra CSV columns, not loaded
        self._check()
        f_grid, s_grid = np.meshgrid(self.f_hz, self.s_max_mps, indexing='ij')
        self.pair_f_hz = f_grid.ravel()
        self.pair_s_max_mps = s_grid.ravel()
        self.pair_power_w = self.power_w.ravel()
        self.pair_rd_m = self.rd_m.ravel()
        self.pair_j_per_m = self.pair_power_w / self.pair_s_max_mps

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_functions(cls, f_hz, s_max_mps, power_fn, rd_fn, source='<functions>', comments=None):
        """Build a profile by evaluating vectorised power_fn(f_hz, s_mps) and rd_fn(f_hz, s_mps)."""
        f_grid, s_grid = np.meshgrid(np.asarray(f_hz, float), np.asarray(s_max_mps, float), indexing='ij')
        return cls(f_hz, s_max_mps, power_fn(f_grid, s_grid), rd_fn(f_grid, s_grid),
                   source=source, comments=comments)

    def _check(self):
        shape = (self.f_hz.size, self.s_max_mps.size)
        if self.f_hz.ndim != 1 or self.s_max_mps.ndim != 1 or 0 in shape:
            raise ProfileError('%s: the profile needs at least one frequency and one speed' % self.source)
        for name, axis in (('f_hz', self.f_hz), ('s_max', self.s_max_mps)):
            if not np.all(np.isfinite(axis)) or np.any(axis <= 0):
                raise ProfileError('%s: %s: must be finite and positive' % (self.source, name))
            if np.any(np.diff(axis) <= 0):
                raise ProfileError('%s: %s: must be strictly increasing' % (self.source, name))
        for name, table in [('power_w', self.power_w), ('rd_m', self.rd_m)] + sorted(self.extra.items()):
            if table.shape != shape:
                raise ProfileError('%s: %s: has shape %s, the grid is %s' % (self.source, name, table.shape, shape))
        if not np.all(np.isfinite(self.power_w)) or np.any(self.power_w <= 0):
            raise ProfileError('%s: power_w: must be finite and positive' % self.source)
        if not np.all(np.isfinite(self.rd_m)) or np.any(self.rd_m < 0):
            raise ProfileError('%s: rd_m: must be finite and non-negative' % self.source)

    # ------------------------------------------------------------------ lookups
    @property
    def f_max_hz(self):
        # type: () -> float
        return float(self.f_hz[-1])

    @property
    def s_max_limit_mps(self):
        # type: () -> float
        """S_max of the paper: the highest speed cap in the table."""
        return float(self.s_max_mps[-1])

    @property
    def pair_count(self):
        # type: () -> int
        return self.pair_f_hz.size

    def index_of(self, f_hz, s_max_mps):
        # type: (float, float) -> Tuple[int, int]
        """Grid indices of the pair nearest to (f_hz, s_max_mps)."""
        return (int(np.argmin(np.abs(self.f_hz - f_hz))), int(np.argmin(np.abs(self.s_max_mps - s_max_mps))))

    def lookup(self, f_hz, s_max_mps):
        # type: (float, float) -> Tuple[float, float]
        """(power_w, rd_m) of the table pair nearest to (f_hz, s_max_mps)."""
        i, j = self.index_of(f_hz, s_max_mps)
        return float(self.power_w[i, j]), float(self.rd_m[i, j])

    def restricted(self, max_s_max_mps):
        # type: (float) -> Profile
        """A new profile with only the speed caps <= max_s_max_mps (a robot's safe top speed), so every
        decision, and every prediction made for it, stays within that speed. ProfileError when no speed
        is left."""
        ceiling_mps = float(max_s_max_mps)
        if not (math.isfinite(ceiling_mps) and ceiling_mps > 0):
            raise ProfileError('%s: a speed ceiling must be finite and positive, got %r' % (self.source, max_s_max_mps))
        # A tolerance so that a ceiling typed as 1.2 keeps a column stored as 1.2000000000000002.
        keep = self.s_max_mps <= ceiling_mps + 1e-9
        if not np.any(keep):
            raise ProfileError('%s: no speed cap at or below %g m/s (the lowest is %g m/s)'
                               % (self.source, ceiling_mps, self.s_max_mps[0]))
        return Profile(self.f_hz, self.s_max_mps[keep], self.power_w[:, keep], self.rd_m[:, keep],
                       extra={name: table[:, keep] for name, table in self.extra.items()}, source=self.source,
                       comments=self.comments + ['restricted to s_max <= %g m/s' % ceiling_mps])

    # ------------------------------------------------------------------ CSV
    @classmethod
    def from_csv(cls, path):
        # type: (str) -> Profile
        return cls.from_csv_text(read_text(path, MAX_PROFILE_BYTES, 'profile', ProfileError), source=path)

    @classmethod
    def from_csv_text(cls, text, source='<text>'):
        # type: (str, str) -> Profile
        if text.startswith(u'\ufeff'):
            text = text[1:]  # a UTF-8 BOM (spreadsheet exports)
        if u'\x00' in text:
            raise ProfileError('%s: a binary file, not a profile CSV (it holds NUL bytes)' % source)
        lines = text.splitlines()
        comments = []
        while lines and lines[0].lstrip().startswith('#'):
            comments.append(lines.pop(0).lstrip()[1:].strip())
        # Row numbers in messages are the file's line numbers (1-based), so a user can jump to them.
        first_line = len(comments) + 1
        try:
            header, records = _split_records(lines, source, first_line)
        except csv.Error as error:  # e.g. a quote left open
            raise ProfileError('%s: not a CSV table: %s' % (source, error))
        ignored = _text_columns(header, records)
        numeric_header = [name for name in header if name not in ignored]
        rows = {}  # type: Dict[Tuple[float, float], Dict[str, float]]
        for line, record in records:
            values = _parse_record(record, header, numeric_header, source, line)
            key = (values['f_hz'], values['s_max'])
            if key in rows:
                raise ProfileError('%s:%d: f_hz, s_max: duplicate pair f_hz=%g, s_max=%g'
                                   % (source, line, key[0], key[1]))
            rows[key] = values
        profile = cls._from_rows(rows, numeric_header, source, comments)
        profile.ignored_columns = ignored
        return profile

    @classmethod
    def _from_rows(cls, rows, header, source, comments):
        f_values = sorted({key[0] for key in rows})
        s_values = sorted({key[1] for key in rows})
        absent = [(f, s) for f in f_values for s in s_values if (f, s) not in rows]
        if absent:
            raise ProfileError('%s: the grid is not rectangular: %d pair(s) missing, e.g. f_hz=%g, s_max=%g'
                               % (source, len(absent), absent[0][0], absent[0][1]))
        tables = {name: np.array([[rows[(f, s)][name] for s in s_values] for f in f_values])
                  for name in header if name not in ('f_hz', 's_max')}
        power_w = tables.pop('power_w')
        rd_m = tables.pop('rd_m')
        return cls(f_values, s_values, power_w, rd_m, extra=tables, source=source, comments=comments)

    def to_csv_text(self):
        # type: () -> str
        out = io.StringIO()
        for comment in self.comments:
            out.write(u'# %s\n' % comment)
        extra_names = sorted(self.extra)
        out.write(u','.join(list(REQUIRED_COLUMNS) + extra_names) + u'\n')
        for i, f_hz in enumerate(self.f_hz):
            for j, s_mps in enumerate(self.s_max_mps):
                values = [f_hz, s_mps, self.power_w[i, j], self.rd_m[i, j]] + [self.extra[n][i, j] for n in extra_names]
                out.write(u','.join(_format_number(v) for v in values) + u'\n')
        return out.getvalue()

    def write_csv(self, path):
        # type: (str) -> None
        with io.open(path, 'w', encoding='utf-8') as stream:
            stream.write(self.to_csv_text())


def default_profile_path():
    # type: () -> str
    """The package's reference profile: in the source tree (a devel space runs the sources), else in an
    install space's share/pecc_ros1, else in a pecc_ros1 on ROS_PACKAGE_PATH; the source tree's path when
    none has it (loading it then names the missing file). Found by path, not rospkg: the core imports no ROS."""
    package_dir = os.path.dirname(os.path.abspath(__file__))
    source = os.path.join(os.path.dirname(package_dir), REFERENCE_PROFILE)
    # an install space: <prefix>/lib/python3/dist-packages/pecc_ros1
    prefix = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(package_dir))))
    candidates = [source, os.path.join(prefix, 'share', 'pecc_ros1', REFERENCE_PROFILE)]
    for root in os.environ.get('ROS_PACKAGE_PATH', '').split(os.pathsep):
        if root:
            candidates += [os.path.join(root, REFERENCE_PROFILE), os.path.join(root, 'pecc_ros1', REFERENCE_PROFILE)]
    return next((path for path in candidates if os.path.isfile(path)), source)


def rails_comment(rail_names):
    # type: (Sequence[str]) -> str
    """The profile's '#' line naming the rails its power_w sums (train_models writes it)."""
    return RAILS_COMMENT + ', '.join(rail_names)


def profile_rails(comments):
    # type: (Sequence[str]) -> Optional[List[str]]
    """The rails a profile's power_w sums, from its 'rails: a, b' comment; None when it does not say."""
    for comment in comments:
        if comment.startswith(RAILS_COMMENT):
            return [name.strip() for name in comment[len(RAILS_COMMENT):].split(',') if name.strip()]
    return None


def rails_mismatch(profile_rail_names, metered_rail_names):
    # type: (Optional[Sequence[str]], Sequence[str]) -> str
    """What differs between the rails a profile's power sums and the rails metered against it ('' when
    they agree or the profile does not say), names compared as ina_publisher's topics (case, separators).
    A rail the profile has and the meter lacks makes the metered energy fall short of the predictions
    (budgets overspent); a rail metered but not profiled makes the controller think it overspends."""
    if profile_rail_names is None:
        return ''
    profiled = dict((_rail_key(name), name) for name in profile_rail_names)
    metered = dict((_rail_key(name), name) for name in metered_rail_names)
    problems = []
    missing = sorted(profiled[key] for key in set(profiled) - set(metered))
    if missing:
        problems.append('the profile\'s power includes %s, which is not metered' % ', '.join(missing))
    extra = sorted(metered[key] for key in set(metered) - set(profiled))
    if extra:
        problems.append('%s is metered but not in the profile\'s power' % ', '.join(extra))
    return '; '.join(problems)


def _rail_key(name):
    # type: (str) -> str
    return re.sub(r'[^a-z0-9]+', '_', name.strip().lower()).strip('_')


def read_text(path, max_bytes, what, error_type):
    # type: (str, int, str, type) -> str
    """The UTF-8 text of the regular file path (at most max_bytes); error_type naming the file otherwise."""
    try:
        with io.open(path, 'rb') as stream:
            data = stream.read(max_bytes + 1)
    except (IOError, OSError) as error:
        raise error_type('%s: cannot read the %s: %s' % (path, what, error.strerror or error))
    if len(data) > max_bytes:
        raise error_type('%s: larger than %d bytes: not a %s' % (path, max_bytes, what))
    try:
        return data.decode('utf-8')
    except UnicodeDecodeError as error:
        line = data[:error.start].count(b'\n') + 1
        raise error_type('%s:%d: not UTF-8 text (byte 0x%02x at offset %d): not a %s'
                         % (path, line, data[error.start], error.start, what))


def _split_records(lines, source, first_line):
    # type: (List[str], str, int) -> Tuple[List[str], List[Tuple[int, List[str]]]]
    """The header and the non-blank records with their line numbers; ProfileError for a bad header."""
    reader = csv.reader(lines)
    try:
        header = [name.strip() for name in next(reader)]
    except StopIteration:
        raise ProfileError('%s: empty profile, expected the header %s' % (source, ','.join(REQUIRED_COLUMNS)))
    missing = [name for name in REQUIRED_COLUMNS if name not in header]
    if missing:
        raise ProfileError('%s:%d: header: lacks the field(s) %s' % (source, first_line, ', '.join(missing)))
    repeated = sorted({name for name in header if header.count(name) > 1})
    if repeated:
        raise ProfileError('%s:%d: %s: the header repeats this column' % (source, first_line, ', '.join(repeated)))
    records = []  # type: List[Tuple[int, List[str]]]
    for offset, record in enumerate(reader, start=1):
        if record and any(cell.strip() for cell in record):
            records.append((first_line + offset, record))
    if not records:
        raise ProfileError('%s: the profile has a header but no rows' % source)
    return header, records


def _unit_hint(name, value):
    # type: (str, float) -> str
    """A guess at the unit slip behind an implausible value, or ''."""
    low, high = PLAUSIBLE_RANGES[name]
    if name == 'f_hz':
        for factor, unit in ((1e3, 'kHz (sysfs cpufreq\'s unit)'), (1e6, 'MHz'), (1e9, 'GHz')):
            if low < value * factor <= high:
                return '; it looks like %s: %s Hz is %g GHz' % (unit, _format_number(value * factor),
                                                                value * factor / 1e9)
    if name == 'power_w' and low < value / 1e3 <= high:
        return '; it looks like mW (the INA sysfs unit): %g W' % (value / 1e3)
    return ''


def _check_range(name, value, source, line):
    # type: (str, float, str, int) -> None
    low, high = PLAUSIBLE_RANGES[name]
    inclusive_low = name == 'rd_m'
    if (value >= low if inclusive_low else value > low) and value <= high:
        return
    unit = UNITS[name]
    raise ProfileError('%s:%d: %s: %g %s is outside the plausible range %s%g, %g] %s%s' % (
        source, line, name, value, unit, '[' if inclusive_low else '(', low, high, unit, _unit_hint(name, value)))


def _is_finite_number(cell):
    # type: (str) -> bool
    try:
        return math.isfinite(float(cell))
    except ValueError:
        return False


def _text_columns(header, records):
    # type: (Sequence[str], Sequence[Tuple[int, List[str]]]) -> List[str]
    """The extra columns that are not all finite numbers (rows of the wrong width are left to
    _parse_record, which names them)."""
    protected = set(REQUIRED_COLUMNS) | set(NUMERIC_EXTRA_COLUMNS)
    text = []
    for index, name in enumerate(header):
        if name in protected:
            continue
        cells = [record[index] for _, record in records if len(record) == len(header)]
        if not all(_is_finite_number(cell) for cell in cells):
            text.append(name)
    return text


def _parse_record(record, header, numeric_header, source, line):
    if len(record) != len(header):
        raise ProfileError('%s:%d: fields: %d fields, the header has %d' % (source, line, len(record), len(header)))
    values = {}
    for name, cell in zip(header, record):
        if name not in numeric_header:
            continue
        try:
            value = float(cell)
        except ValueError:
            raise ProfileError('%s:%d: %s: %r is not a number' % (source, line, name, cell.strip()))
        if not math.isfinite(value):
            raise ProfileError('%s:%d: %s: %s is not finite' % (source, line, name, cell.strip()))
        values[name] = value
    for name in REQUIRED_COLUMNS:
        _check_range(name, values[name], source, line)
    return values


def _format_number(value):
    # type: (float) -> str
    if float(value).is_integer() and abs(value) < 1e15:
        return '%d' % value
    return repr(float(value))
