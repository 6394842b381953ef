"""Pin the CPU frequency through the Linux cpufreq sysfs interface.

Layout (kernel admin-guide/pm/cpufreq): one directory per policy, ``<root>/cpufreq/policyN/``, shared by
the CPUs listed in ``related_cpus``; ``<root>/cpuN/cpufreq`` links to it. Older kernels have only the
per-CPU directories. Frequencies on disk are kHz; everything this module returns or accepts is Hz.

Two ways to pin a frequency f (both need root or a udev/group rule):

* ``userspace``: ``scaling_governor = userspace`` then ``scaling_setspeed = f``. The kernel clamps the
  set speed into [scaling_min_freq, scaling_max_freq], so the limits are widened first when f lies
  outside them (nvpmodel's MAXN sets a 1.2 GHz floor on the Xavier).
* ``minmax``: ``scaling_min_freq = scaling_max_freq = f`` under whatever governor runs (what nvpmodel
  does). Older kernels reject a write that would make min > max, so the order of the two writes
  depends on the direction of the change.

The Jetson AGX Xavier has 4 policies (policy0, 2, 4, 6) for 8 Carmel cores: every policy is written.
A policy whose CPUs are all offline (nvpmodel's 2- and 4-core modes) is inactive and skipped: its limits
do not matter while it is down. Kernel 4.9 leaves its affected_cpus empty; newer kernels answer EBUSY to
every file of an inactive policy (drivers/cpufreq/cpufreq.c show()/store()). So a policy is inactive
when related_cpus answers EBUSY, when none of its related_cpus is online (<root>/cpuN/online; a CPU
without that file, such as cpu0, cannot go offline), or when affected_cpus is empty; and EBUSY from a
policy whose CPUs turn out offline is the policy going down, not a failed write.

A snapshot (what restore() writes back) goes to and from a plain dict, JSON types and Hz only, with a
format name and version (to_dict/from_dict), so a node killed before its restore leaves a readable file.
"""
import errno
import glob
import logging
import math
import os
import re
from typing import Any, Dict, List, Optional, Tuple

from . import _sysfs

LOG = logging.getLogger(__name__)

DEFAULT_ROOT = '/sys/devices/system/cpu'
METHODS = ('userspace', 'minmax')
UNSUPPORTED_SETSPEED = '<unsupported>'  # what scaling_setspeed shows under other governors
SNAPSHOT_FORMAT = 'pecc-cpufreq-snapshot'
SNAPSHOT_VERSION = 1


class CpuFreqError(Exception):
    """A cpufreq file that cannot be read or written as needed; the message names the file. errno: the
    OSError's number when there was one."""

    errno = None  # type: Optional[int]


class CpuFreqPermissionError(CpuFreqError):
    """Writing cpufreq needs root (EACCES/EPERM): the node logs once and falls back to speed-only."""


def khz_to_hz(khz):
    # type: (int) -> float
    return float(khz) * 1000.0


def hz_to_khz(f_hz):
    # type: (float) -> int
    return int(round(f_hz / 1000.0))


def cpu_root_of(sysfs_root):
    # type: (str) -> str
    """The CpuFreq root under a sysfs root ('/sys' -> '/sys/devices/system/cpu')."""
    return os.path.join(sysfs_root, 'devices', 'system', 'cpu')


def _trailing_number(path):
    # type: (str) -> int
    match = re.search(r'(\d+)$', path.rstrip('/').replace('/cpufreq', ''))
    return int(match.group(1)) if match else -1


def discover_policy_dirs(root):
    # type: (str) -> List[str]
    """The cpufreq policy directories under root: policyN/ when present, else the distinct cpuN/cpufreq/."""
    if not os.path.isdir(root):
        raise CpuFreqError('%s: cpufreq root does not exist or is not a directory' % root)
    policies = [p for p in glob.glob(os.path.join(root, 'cpufreq', 'policy[0-9]*')) if os.path.isdir(p)]
    if policies:
        return sorted(policies, key=_trailing_number)
    per_cpu = {}  # type: Dict[str, str]
    for path in sorted(glob.glob(os.path.join(root, 'cpu[0-9]*', 'cpufreq')), key=_trailing_number):
        if os.path.isdir(path):
            # cpuN/cpufreq of CPUs sharing a policy are links to one directory: keep the first.
            per_cpu.setdefault(os.path.realpath(path), path)
    if not per_cpu:
        raise CpuFreqError('%s: no cpufreq policy found (neither cpufreq/policy*/ nor cpu*/cpufreq/)' % root)
    return sorted(per_cpu.values(), key=_trailing_number)


class PolicyState(object):
    """One policy's settings as found: governor, limits [Hz] and, under userspace, the set speed [Hz]."""

    __slots__ = ('policy_dir', 'governor', 'min_freq_hz', 'max_freq_hz', 'setspeed_hz')

    def __init__(self, policy_dir, governor, min_freq_hz, max_freq_hz, setspeed_hz=None):
        # type: (str, str, float, float, Optional[float]) -> None
        self.policy_dir = policy_dir
        self.governor = governor
        self.min_freq_hz = min_freq_hz
        self.max_freq_hz = max_freq_hz
        self.setspeed_hz = setspeed_hz

    def __eq__(self, other):
        return isinstance(other, PolicyState) and all(
            getattr(self, name) == getattr(other, name) for name in self.__slots__)

    def __ne__(self, other):
        return not self == other

    def __repr__(self):
        return 'PolicyState(%r, governor=%r, min=%.0f Hz, max=%.0f Hz, setspeed=%s)' % (
            self.policy_dir, self.governor, self.min_freq_hz, self.max_freq_hz,
            'None' if self.setspeed_hz is None else '%.0f Hz' % self.setspeed_hz)

    def to_dict(self):
        # type: () -> Dict[str, Any]
        return {'policy_dir': self.policy_dir, 'governor': self.governor, 'min_freq_hz': self.min_freq_hz,
                'max_freq_hz': self.max_freq_hz, 'setspeed_hz': self.setspeed_hz}

    @classmethod
    def from_dict(cls, data, where='policy'):
        # type: (Any, str) -> PolicyState
        """The state to_dict() gave; SnapshotFormatError names the field (where.name) that is wrong."""
        if not isinstance(data, dict):
            raise SnapshotFormatError(where, 'expected an object, read %r' % (data,))
        setspeed = data.get('setspeed_hz')
        return cls(_text_field(data, 'policy_dir', where), _text_field(data, 'governor', where),
                   _hz_field(data, 'min_freq_hz', where), _hz_field(data, 'max_freq_hz', where),
                   None if setspeed is None else _hz_field(data, 'setspeed_hz', where))


class CpuFreqSnapshot(object):
    """Every active policy's settings at one moment; CpuFreq.restore() writes them back."""

    def __init__(self, policies):
        # type: (List[PolicyState]) -> None
        self.policies = list(policies)

    def __eq__(self, other):
        return isinstance(other, CpuFreqSnapshot) and self.policies == other.policies

    def __ne__(self, other):
        return not self == other

    def __repr__(self):
        return 'CpuFreqSnapshot(%r)' % (self.policies,)

    def to_dict(self):
        # type: () -> Dict[str, Any]
        """JSON types only, frequencies in Hz, with the format and its version."""
        return {'format': SNAPSHOT_FORMAT, 'version': SNAPSHOT_VERSION,
                'policies': [policy.to_dict() for policy in self.policies]}

    @classmethod
    def from_dict(cls, data, where='snapshot'):
        # type: (Any, str) -> CpuFreqSnapshot
        """The snapshot to_dict() gave; SnapshotFormatError names the field that is wrong."""
        check_snapshot_format(data, SNAPSHOT_FORMAT, SNAPSHOT_VERSION, where)
        policies = data.get('policies')
        if not isinstance(policies, list):
            raise SnapshotFormatError(where + '.policies', 'expected a list, read %r' % (policies,))
        return cls([PolicyState.from_dict(policy, '%s.policies[%d]' % (where, index))
                    for index, policy in enumerate(policies)])


class SnapshotFormatError(ValueError):
    """A snapshot dict (from a state file) that is not what to_dict() writes: field names the key
    ('snapshot.policies[0].min_freq_hz'), reason what is wrong with it."""

    def __init__(self, field, reason):
        # type: (str, str) -> None
        ValueError.__init__(self, '%s: %s' % (field, reason))
        self.field = field
        self.reason = reason


def check_snapshot_format(data, name, version, where):
    # type: (Any, str, int, str) -> None
    """SnapshotFormatError unless data is a dict of format name and version version."""
    if not isinstance(data, dict):
        raise SnapshotFormatError(where, 'expected an object, read %r' % (data,))
    if data.get('format') != name:
        raise SnapshotFormatError(where + '.format', 'expected %r, read %r' % (name, data.get('format')))
    if data.get('version') != version:
        raise SnapshotFormatError(where + '.version', 'expected %d, read %r' % (version, data.get('version')))


def _text_field(data, name, where):
    # type: (Dict[str, Any], str, str) -> str
    value = data.get(name)
    if not isinstance(value, str) or not value:
        raise SnapshotFormatError('%s.%s' % (where, name), 'expected a non-empty string, read %r' % (value,))
    return value


def _hz_field(data, name, where):
    # type: (Dict[str, Any], str, str) -> float
    value = data.get(name)  # type: Any
    if not (is_finite_number(value) and value > 0):
        raise SnapshotFormatError('%s.%s' % (where, name),
                                  'expected a finite positive frequency [Hz], read %r' % (value,))
    return float(value)


def is_finite_number(value):
    # type: (Any) -> bool
    """A JSON number a float holds finitely: not a bool, NaN, infinity, nor an integer past 1e308."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return False
    try:
        return math.isfinite(value)
    except OverflowError:
        return False


class CpuFreqStatus(object):
    """What the CPU runs under cpufreq: the CPUs online, the measured frequency (scaling_cur_freq of the
    first active policy [Hz], governor and thermal caps included) and its cap (scaling_max_freq [Hz]).
    Same face as nvpmodel's NvpModelStatus, with no mode (id -1, name '')."""

    __slots__ = ('online_cpus', 'cur_freq_hz', 'cap_hz')
    mode_id = -1
    name = ''

    def __init__(self, online_cpus, cur_freq_hz, cap_hz):
        # type: (List[int], float, float) -> None
        self.online_cpus = online_cpus
        self.cur_freq_hz = cur_freq_hz
        self.cap_hz = cap_hz

    @property
    def cores_online(self):
        # type: () -> int
        return len(self.online_cpus)

    def as_dict(self):
        # type: () -> Dict[str, object]
        return {'mode_id': self.mode_id, 'mode': self.name, 'cores_online': self.cores_online,
                'online_cpus': self.online_cpus, 'cur_freq_hz': self.cur_freq_hz, 'cap_hz': self.cap_hz}

    def describe(self):
        # type: () -> str
        """'cpufreq: 8 cores online (0,...,7), running 1.19 GHz (scaling_cur_freq), cap 2.266 GHz'."""
        return 'cpufreq: %d cores online (%s), running %.4g GHz (scaling_cur_freq), cap %.4g GHz' % (
            self.cores_online, ','.join(str(cpu) for cpu in self.online_cpus), self.cur_freq_hz / 1e9,
            self.cap_hz / 1e9)

    def __repr__(self):
        return 'CpuFreqStatus(%s)' % self.describe()


class CpuFreq(object):
    """Sets one CPU frequency on every cpufreq policy under root, and puts the old settings back.

    The frequency tables are read from scaling_available_frequencies (never assumed); a policy without
    that file accepts any frequency within [cpuinfo_min_freq, cpuinfo_max_freq].
    """

    def __init__(self, root=DEFAULT_ROOT, method='userspace'):
        # type: (str, str) -> None
        if method not in METHODS:
            raise CpuFreqError('cpufreq method %r: must be one of %s' % (method, ', '.join(METHODS)))
        self.root = root
        self.method = method
        self.policy_dirs = discover_policy_dirs(root)
        self._tables = {}  # type: Dict[str, Tuple[List[float], bool]]
        self._initial = None  # type: Optional[CpuFreqSnapshot]

    def __repr__(self):
        return 'CpuFreq(%r, method=%r, policies=%s)' % (
            self.root, self.method, [os.path.basename(p.rstrip('/')) for p in self.policy_dirs])

    # ------------------------------------------------------------------ file access
    def _path(self, policy_dir, name):
        # type: (str, str) -> str
        return os.path.join(policy_dir, name)

    def _read(self, path):
        # type: (str) -> str
        try:
            return _sysfs.read_text(path)
        except (OSError, UnicodeDecodeError) as error:
            raise self._error(path, 'read', error)

    def _write(self, path, text):
        # type: (str, str) -> None
        try:
            _sysfs.write_text(path, text)
        except OSError as error:
            raise self._error(path, 'write %r to' % text, error)
        LOG.debug('%s <- %s', path, text)

    @staticmethod
    def _error(path, action, error):
        # type: (str, str, BaseException) -> CpuFreqError
        cls = CpuFreqPermissionError if _sysfs.is_permission_error(error) else CpuFreqError
        reason = _sysfs.describe_os_error(error) if isinstance(error, OSError) else str(error)
        result = cls('%s: cannot %s it: %s' % (path, action, reason))
        result.errno = error.errno if isinstance(error, OSError) else None
        return result

    def _read_khz(self, path):
        # type: (str) -> int
        text = self._read(path)
        try:
            return int(text)
        except ValueError:
            raise CpuFreqError('%s: expected a frequency in kHz, read %r' % (path, text))

    def _read_limits_khz(self, policy_dir):
        # type: (str) -> Tuple[int, int]
        return (self._read_khz(self._path(policy_dir, 'scaling_min_freq')),
                self._read_khz(self._path(policy_dir, 'scaling_max_freq')))

    # ------------------------------------------------------------------ policies and tables
    def cpu_online(self, cpu, known=None):
        # type: (int, Optional[Dict[int, bool]]) -> bool
        """<root>/cpuN/online is 1 (a CPU without the file cannot be taken offline: online). known: the
        answers already read by the same caller, reused and added to (status() reads each file once)."""
        if known is not None and cpu in known:
            return known[cpu]
        path = os.path.join(self.root, 'cpu%d' % cpu, 'online')
        online = not os.path.exists(path) or self._read(path) != '0'
        if known is not None:
            known[cpu] = online
        return online

    def online_cpus(self, known=None):
        # type: (Optional[Dict[int, bool]]) -> List[int]
        """The CPUs under root (cpuN/) that are online, ascending (known: as for cpu_online)."""
        cpus = [_trailing_number(path) for path in glob.glob(os.path.join(self.root, 'cpu[0-9]*'))
                if os.path.isdir(path)]
        return sorted(cpu for cpu in cpus if cpu >= 0 and self.cpu_online(cpu, known))

    def _cpu_list(self, policy_dir, name):
        # type: (str, str) -> Optional[List[int]]
        """The CPUs a policy file lists; None without the file; CpuFreqError (errno EBUSY) if inactive."""
        path = self._path(policy_dir, name)
        if not os.path.exists(path):
            return None
        text = self._read(path)
        try:
            return [int(word) for word in text.split()]
        except ValueError:
            raise CpuFreqError('%s: expected CPU numbers, read %r' % (path, text))

    def policy_active(self, policy_dir, known=None):
        # type: (str, Optional[Dict[int, bool]]) -> bool
        """False when the policy is inactive: related_cpus answers EBUSY, none of its CPUs is online, or
        affected_cpus is empty (kernel 4.9). known: as for cpu_online."""
        try:
            related = self._cpu_list(policy_dir, 'related_cpus')
            affected = self._cpu_list(policy_dir, 'affected_cpus')
        except CpuFreqError as error:
            if error.errno == errno.EBUSY:
                return False
            raise
        if related is not None and not any(self.cpu_online(cpu, known) for cpu in related):
            return False
        return affected is None or bool(affected)

    def active_policy_dirs(self, known=None, first_only=False):
        # type: (Optional[Dict[int, bool]], bool) -> List[str]
        """Policies with at least one online CPU (see policy_active; known: as for cpu_online), or only
        the first of them."""
        active = []
        for policy_dir in self.policy_dirs:
            if not self.policy_active(policy_dir, known):
                LOG.debug('%s: all CPUs offline, skipped', policy_dir)
                continue
            active.append(policy_dir)
            if first_only:
                break
        if not active:
            raise CpuFreqError('%s: every cpufreq policy has all its CPUs offline' % self.root)
        return active

    def _went_offline(self, policy_dir, error):
        # type: (str, CpuFreqError) -> bool
        """An EBUSY from a policy that is inactive now: it went down, which is no failed write."""
        if error.errno != errno.EBUSY or self.policy_active(policy_dir):
            return False
        LOG.info('%s: went offline (EBUSY); skipped', policy_dir)
        return True

    def _table(self, policy_dir):
        # type: (str) -> Tuple[List[float], bool]
        """(ascending frequencies [Hz], True) from the table, or ([cpuinfo_min, cpuinfo_max], False)."""
        cached = self._tables.get(policy_dir)
        if cached is not None:
            return cached
        table_path = self._path(policy_dir, 'scaling_available_frequencies')
        if os.path.exists(table_path):
            text = self._read(table_path)
            try:
                table = sorted(set(khz_to_hz(int(word)) for word in text.split()))
            except ValueError:
                raise CpuFreqError('%s: expected frequencies in kHz, read %r' % (table_path, text))
            if not table:
                raise CpuFreqError('%s: the frequency table is empty' % table_path)
            result = (table, True)
        else:
            low = khz_to_hz(self._read_khz(self._path(policy_dir, 'cpuinfo_min_freq')))
            high = khz_to_hz(self._read_khz(self._path(policy_dir, 'cpuinfo_max_freq')))
            if not 0 < low <= high:
                raise CpuFreqError('%s: cpuinfo_min_freq/cpuinfo_max_freq %.0f/%.0f kHz are not a range'
                                   % (policy_dir, low / 1e3, high / 1e3))
            result = ([low, high], False)
        self._tables[policy_dir] = result
        return result

    def has_frequency_table(self):
        # type: () -> bool
        """False when the first policy only gives cpuinfo bounds (any frequency between is accepted)."""
        return self._table(self.policy_dirs[0])[1]

    def available_frequencies_hz(self):
        # type: () -> List[float]
        """The first policy's frequencies [Hz], ascending; [min, max] when it has no table."""
        return list(self._table(self.policy_dirs[0])[0])

    def _snap_for(self, policy_dir, f_hz):
        # type: (str, float) -> float
        table, discrete = self._table(policy_dir)
        if not discrete:
            return min(max(f_hz, table[0]), table[-1])
        # Nearest entry; on a tie the lower one (cheaper in energy).
        return min(table, key=lambda entry: (abs(entry - f_hz), entry))

    def snap(self, f_hz):
        # type: (float) -> float
        """The available frequency [Hz] nearest to f_hz (clamped into range when there is no table)."""
        self._check_f(f_hz)
        return self._snap_for(self.policy_dirs[0], f_hz)

    @staticmethod
    def _check_f(f_hz):
        # type: (float) -> None
        try:
            valid = math.isfinite(f_hz) and f_hz > 0
        except TypeError:
            valid = False
        if not valid:
            raise CpuFreqError('frequency %r Hz: must be a finite positive number' % (f_hz,))

    # ------------------------------------------------------------------ reading state
    def _policy_state(self, policy_dir):
        # type: (str) -> PolicyState
        governor = self._read(self._path(policy_dir, 'scaling_governor'))
        min_khz, max_khz = self._read_limits_khz(policy_dir)
        setspeed_hz = None
        setspeed_path = self._path(policy_dir, 'scaling_setspeed')
        if governor == 'userspace' and os.path.exists(setspeed_path):
            text = self._read(setspeed_path)
            if text != UNSUPPORTED_SETSPEED:
                try:
                    setspeed_hz = khz_to_hz(int(text))
                except ValueError:
                    raise CpuFreqError('%s: expected a frequency in kHz, read %r' % (setspeed_path, text))
        return PolicyState(policy_dir, governor, khz_to_hz(min_khz), khz_to_hz(max_khz), setspeed_hz)

    def snapshot(self):
        # type: () -> CpuFreqSnapshot
        """Governor, scaling_min/max_freq and (under userspace) scaling_setspeed of every active policy."""
        states = []
        for policy_dir in self.active_policy_dirs():
            try:
                states.append(self._policy_state(policy_dir))
            except CpuFreqError as error:
                if not self._went_offline(policy_dir, error):
                    raise
        return CpuFreqSnapshot(states)

    def current_frequency_hz(self):
        # type: () -> float
        """scaling_cur_freq of the first active policy [Hz] (what the kernel last set, thermal caps included)."""
        policy_dir = self.active_policy_dirs()[0]
        return khz_to_hz(self._read_khz(self._path(policy_dir, 'scaling_cur_freq')))

    def status(self):
        # type: () -> CpuFreqStatus
        """The CPUs online, the measured frequency and the cap of the first active policy (a few sysfs
        reads, each CPU's online file once: pecc_node calls this at its status rate)."""
        known = {}  # type: Dict[int, bool]
        online = self.online_cpus(known)
        policy_dir = self.active_policy_dirs(known, first_only=True)[0]
        return CpuFreqStatus(online,
                             khz_to_hz(self._read_khz(self._path(policy_dir, 'scaling_cur_freq'))),
                             khz_to_hz(self._read_khz(self._path(policy_dir, 'scaling_max_freq'))))

    # ------------------------------------------------------------------ writing
    def _write_limits(self, policy_dir, min_khz, max_khz):
        # type: (str, int, int) -> None
        """Move [scaling_min_freq, scaling_max_freq] to [min_khz, max_khz] keeping min <= max at every step."""
        current_min_khz, current_max_khz = self._read_limits_khz(policy_dir)
        min_path = self._path(policy_dir, 'scaling_min_freq')
        max_path = self._path(policy_dir, 'scaling_max_freq')
        if min_khz > current_max_khz:
            # Raising past the old max: widen the top first.
            order = [(max_path, max_khz, current_max_khz), (min_path, min_khz, current_min_khz)]
        else:
            order = [(min_path, min_khz, current_min_khz), (max_path, max_khz, current_max_khz)]
        for path, khz, current_khz in order:
            if khz != current_khz:
                self._write(path, str(khz))

    def _set_governor(self, policy_dir, governor):
        # type: (str, str) -> None
        path = self._path(policy_dir, 'scaling_governor')
        if self._read(path) == governor:
            return
        available_path = self._path(policy_dir, 'scaling_available_governors')
        if os.path.exists(available_path) and governor not in self._read(available_path).split():
            raise CpuFreqError('%s: governor %r is not available (kernel built without it?)'
                               % (available_path, governor))
        self._write(path, governor)

    def _pin_policy(self, policy_dir, f_hz):
        # type: (str, float) -> float
        applied_hz = self._snap_for(policy_dir, f_hz)
        khz = hz_to_khz(applied_hz)
        if self.method == 'minmax':
            self._write_limits(policy_dir, khz, khz)
            return applied_hz
        self._set_governor(policy_dir, 'userspace')
        min_khz, max_khz = self._read_limits_khz(policy_dir)
        if not min_khz <= khz <= max_khz:
            # The kernel would clamp setspeed into the limits: widen them just enough.
            self._write_limits(policy_dir, min(min_khz, khz), max(max_khz, khz))
        self._write(self._path(policy_dir, 'scaling_setspeed'), str(khz))
        return applied_hz

    def set_frequency(self, f_hz):
        # type: (float) -> float
        """Pin every active policy to the available frequency nearest f_hz; returns it [Hz] (first policy).

        The settings found before the first write are kept, so restore() without argument undoes all.
        """
        self._check_f(f_hz)
        policies = self.active_policy_dirs()
        if self._initial is None:
            self._initial = self.snapshot()
        applied = []
        for policy_dir in policies:
            try:
                applied.append(self._pin_policy(policy_dir, f_hz))
            except CpuFreqError as error:
                if not self._went_offline(policy_dir, error):
                    raise
        if not applied:
            raise CpuFreqError('%s: every cpufreq policy went offline while being set' % self.root)
        return applied[0]

    def restore(self, snapshot=None):
        # type: (Optional[CpuFreqSnapshot]) -> None
        """Write a snapshot back (default: the settings found before this object's first write).

        Every policy is attempted; the first error is raised after all were tried, so one failing
        policy does not leave the others pinned.
        """
        snapshot = snapshot if snapshot is not None else self._initial
        if snapshot is None:
            return
        first_error = None  # type: Optional[CpuFreqError]
        for state in snapshot.policies:
            try:
                self._restore_policy(state)
            except CpuFreqError as error:
                if self._went_offline(state.policy_dir, error):
                    continue   # down now: nvpmodel or hotplug brings it back with its own limits
                LOG.error('cpufreq restore: %s', error)
                first_error = first_error or error
        if first_error is not None:
            raise first_error

    def _restore_policy(self, state):
        # type: (PolicyState) -> None
        policy_dir = state.policy_dir
        if os.path.realpath(policy_dir) not in set(os.path.realpath(path) for path in self.policy_dirs):
            # A snapshot read from a file names its own directories: only this tree's are written.
            raise CpuFreqError('%s: not a cpufreq policy under %s; not restored' % (policy_dir, self.root))
        self._write_limits(policy_dir, hz_to_khz(state.min_freq_hz), hz_to_khz(state.max_freq_hz))
        self._set_governor(policy_dir, state.governor)
        if state.governor == 'userspace' and state.setspeed_hz is not None:
            self._write(self._path(policy_dir, 'scaling_setspeed'), str(hz_to_khz(state.setspeed_hz)))
