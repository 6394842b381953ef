"""NVIDIA nvpmodel power modes as a CPU frequency actuator, interchangeable with CpuFreq.

/etc/nvpmodel.conf declares knobs and modes::

    < PARAM TYPE=CLOCK NAME=CPU_DENVER_0 >
    MAX_FREQ /sys/devices/system/cpu/cpu0/cpufreq/scaling_max_freq
    < POWER_MODEL ID=0 NAME=MAXN >
    CPU_ONLINE CORE_0 1
    CPU_DENVER_0 MAX_FREQ -1          (kHz; -1 = no cap)

A mode's CPU cap is the largest MAX_FREQ among its CPU clocks (a CLOCK param whose files are under
cpufreq/, or, when the conf does not declare it, any CPU_* name but CPU_ONLINE). ``nvpmodel -q`` prints
``NV Power Mode: NAME`` and then the id; ``nvpmodel -m N`` switches; failures print ``NVPM ERROR``
(sometimes with exit status 0).

set_frequency(f_hz) picks the mode whose CPU cap is the smallest >= f (ties: most online cores, then the
lowest id) or follows an explicit {f_hz: mode id} mapping, and returns the cap it applied [Hz]. Caps are
resolved against the cpufreq table when it can be read (1.45 GHz runs at 1.4208 GHz; no cap = the top
entry), since the kernel can only run table frequencies.

nvpmodel is not a frequency knob. A mode is a cap, a number of online cores and other clocks (GPU, EMC,
DLA, TPC gating): on the AGX Xavier the caps the map picks come with 8 cores (1.19 GHz), 6 (1.42), 4
(1.73), 2 (2.04) and 8 again (MAXN), and within a mode the governor still moves the clock between the
mode's floor and its cap. A profile swept with cpufreq pinning (8 cores, fixed frequency) does not
predict latency or power under NvpModel; decisions over it need a profile swept over the modes
(profile_sweep with the nvpmodel backend). status() says what a mode does: its id and name, the cores
online and the measured scaling_cur_freq, beside the cap. The other way is NvpModelCpuFreq: nvpmodel only
enters the uncapped mode with the most cores (MAXN), and cpufreq pins the frequency there.

Snapshots (NvpModeState, CombinedSnapshot) go to and from plain dicts with a format and version
(to_dict/from_dict), for the state file a node killed before its restore leaves.
"""
import logging
import math
import re
import subprocess
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

from .cpufreq import DEFAULT_ROOT as DEFAULT_CPU_ROOT
from .cpufreq import CpuFreq, CpuFreqError, CpuFreqSnapshot, SnapshotFormatError, check_snapshot_format

LOG = logging.getLogger(__name__)

DEFAULT_CONF = '/etc/nvpmodel.conf'
UNCAPPED_HZ = math.inf          # a mode whose CPU MAX_FREQ is -1
_MATCH_SLACK_HZ = 1e3           # f values from a profile and caps from sysfs agree to the kHz
_INT_MAX_KHZ = 2147483647       # what `nvpmodel -p --verbose` shows for -1 (jetson_stats tests/nvpmodel)

_HEADER = re.compile(r'^<\s*(\w+)\s*(.*?)\s*>$')
_ATTRIBUTE = re.compile(r'(\w+)=(\S+)')
_QUERY_NAME = re.compile(r'NV Power Mode:\s*(\S+)')
# nvpmodel -m into a mode needing a reboot prints "NVPM WARN: Reboot required for changing to this power
# mode: N" and "NVPM WARN: DO YOU WANT TO REBOOT NOW? enter YES/yes to confirm:" (NVIDIA forum reports,
# JetPack 5/6), then reads stdin.
_REBOOT_PROMPT = re.compile(r'reboot required|want to reboot', re.IGNORECASE)
MODE_SNAPSHOT_FORMAT = 'pecc-nvpmodel-snapshot'
COMBINED_SNAPSHOT_FORMAT = 'pecc-nvpmodel-cpufreq-snapshot'
SNAPSHOT_VERSION = 1


class NvpModelError(Exception):
    """nvpmodel.conf cannot be used, or the nvpmodel command failed; the message names the file/command."""


class PowerMode(object):
    """One POWER_MODEL block: what switching to it does, not only its CPU cap.

    cpu_max_freq_hz: the CPU cap [Hz] (inf = uncapped, None = not set); cpu_min_freq_hz: the floor the
    governor keeps within the mode (None = not set); online_cores: how many CPU_ONLINE lines say 1;
    tpc_pg_mask: TPC_POWER_GATING TPC_PG_MASK (GPU TPCs gated; applied at boot, so a mode with another
    mask needs a reboot); other_clocks: {'GPU MAX_FREQ': value, 'EMC MAX_FREQ': ...} as written in the
    conf (GPU/EMC in Hz there; 0 or -1 = not capped).
    """

    __slots__ = ('mode_id', 'name', 'cpu_max_freq_hz', 'online_cores', 'tpc_pg_mask', 'cpu_min_freq_hz',
                 'other_clocks')

    def __init__(self, mode_id, name, cpu_max_freq_hz=None, online_cores=None, tpc_pg_mask=None,
                 cpu_min_freq_hz=None, other_clocks=None):
        # type: (int, str, Optional[float], Optional[int], Optional[int], Optional[float], Optional[Dict[str, int]]) -> None
        self.mode_id = mode_id
        self.name = name
        self.cpu_max_freq_hz = cpu_max_freq_hz
        self.online_cores = online_cores
        self.tpc_pg_mask = tpc_pg_mask
        self.cpu_min_freq_hz = cpu_min_freq_hz
        self.other_clocks = dict(other_clocks or {})

    def __repr__(self):
        return 'PowerMode(%d, %r, cpu_max_freq_hz=%r, online_cores=%r, tpc_pg_mask=%r)' % (
            self.mode_id, self.name, self.cpu_max_freq_hz, self.online_cores, self.tpc_pg_mask)

    def describe(self):
        # type: () -> str
        """'MODE_15W (2): CPU 1.2 GHz cap, 1.2 GHz floor, 4 cores online, TPC mask 0, GPU MAX_FREQ ...'."""
        def ghz(f_hz):
            # type: (Optional[float]) -> str
            if f_hz is None:
                return 'not set'
            return 'none' if math.isinf(f_hz) else '%.4g GHz' % (f_hz / 1e9)
        parts = ['CPU cap %s' % ghz(self.cpu_max_freq_hz), 'floor %s' % ghz(self.cpu_min_freq_hz),
                 '%s cores online' % ('?' if self.online_cores is None else self.online_cores)]
        if self.tpc_pg_mask is not None:
            parts.append('TPC mask %d' % self.tpc_pg_mask)
        parts += ['%s %d' % (key, value) for key, value in sorted(self.other_clocks.items())]
        return '%s (%d): %s' % (self.name, self.mode_id, ', '.join(parts))


class NvpModeState(object):
    """What nvpmodel -q reports: the mode id and name. NvpModel's snapshot."""

    __slots__ = ('mode_id', 'name')

    def __init__(self, mode_id, name):
        # type: (int, str) -> None
        self.mode_id = mode_id
        self.name = name

    def __eq__(self, other):
        return isinstance(other, NvpModeState) and (self.mode_id, self.name) == (other.mode_id, other.name)

    def __ne__(self, other):
        return not self == other

    def __repr__(self):
        return 'NvpModeState(%d, %r)' % (self.mode_id, self.name)

    def to_dict(self):
        # type: () -> Dict[str, Any]
        return {'format': MODE_SNAPSHOT_FORMAT, 'version': SNAPSHOT_VERSION, 'mode_id': self.mode_id,
                'name': self.name}

    @classmethod
    def from_dict(cls, data, where='snapshot'):
        # type: (Any, str) -> NvpModeState
        """The state to_dict() gave; SnapshotFormatError names the field that is wrong."""
        check_snapshot_format(data, MODE_SNAPSHOT_FORMAT, SNAPSHOT_VERSION, where)
        mode_id, name = data.get('mode_id'), data.get('name')
        if isinstance(mode_id, bool) or not isinstance(mode_id, int) or mode_id < 0:
            raise SnapshotFormatError(where + '.mode_id', 'expected a mode id >= 0, read %r' % (mode_id,))
        if not isinstance(name, str):
            raise SnapshotFormatError(where + '.name', 'expected a string, read %r' % (name,))
        return cls(mode_id, name)


class NvpModelStatus(object):
    """What the robot runs under nvpmodel: the mode, the CPUs online and the measured frequency.

    cur_freq_hz is scaling_cur_freq of the first active policy (what the kernel runs, governor and
    thermal caps included), None when no cpufreq tree is readable; cap_hz the mode's CPU cap.
    """

    __slots__ = ('mode_id', 'name', 'online_cpus', 'cur_freq_hz', 'cap_hz', 'mode')

    def __init__(self, mode_id, name, online_cpus, cur_freq_hz, cap_hz, mode=None):
        # type: (int, str, Optional[List[int]], Optional[float], Optional[float], Optional[PowerMode]) -> None
        self.mode_id = mode_id
        self.name = name
        self.online_cpus = online_cpus
        self.cur_freq_hz = cur_freq_hz
        self.cap_hz = cap_hz
        self.mode = mode

    def as_dict(self):
        # type: () -> Dict[str, object]
        return {'mode_id': self.mode_id, 'mode': self.name, 'cores_online': self.cores_online,
                'online_cpus': self.online_cpus, 'cur_freq_hz': self.cur_freq_hz, 'cap_hz': self.cap_hz}

    @property
    def cores_online(self):
        # type: () -> Optional[int]
        return None if self.online_cpus is None else len(self.online_cpus)

    def describe(self):
        # type: () -> str
        """'nvpmodel mode 2 MODE_15W: 4 cores online (0-3), running 1.19 GHz (scaling_cur_freq), cap 1.2 GHz'."""
        cores = 'cores online unknown' if self.online_cpus is None else '%d cores online (%s)' % (
            len(self.online_cpus), ','.join(str(cpu) for cpu in self.online_cpus))
        running = 'running ?' if self.cur_freq_hz is None else 'running %.4g GHz (scaling_cur_freq)' % (
            self.cur_freq_hz / 1e9)
        cap = 'no cap' if self.cap_hz is None or math.isinf(self.cap_hz) else 'cap %.4g GHz' % (self.cap_hz / 1e9)
        return 'nvpmodel mode %d %s: %s, %s, %s' % (self.mode_id, self.name, cores, running, cap)

    def __repr__(self):
        return 'NvpModelStatus(%s)' % self.describe()


# ====================================================================== the conf file
class _ModeBuilder(object):
    def __init__(self, mode_id, name):
        # type: (int, str) -> None
        self.mode_id = mode_id
        self.name = name
        self.cpu_caps_khz = []  # type: List[int]
        self.cpu_floors_khz = []  # type: List[int]
        self.online_flags = []  # type: List[bool]
        self.tpc_pg_mask = None  # type: Optional[int]
        self.other_clocks = {}  # type: Dict[str, int]

    def build(self):
        # type: () -> PowerMode
        cap_hz = None  # type: Optional[float]
        if self.cpu_caps_khz:
            cap_hz = UNCAPPED_HZ if -1 in self.cpu_caps_khz else max(self.cpu_caps_khz) * 1000.0
        floor_hz = None  # type: Optional[float]
        floors = [khz for khz in self.cpu_floors_khz if khz > 0]
        if floors:
            floor_hz = min(floors) * 1000.0
        cores = sum(self.online_flags) if self.online_flags else None
        return PowerMode(self.mode_id, self.name, cap_hz, cores, self.tpc_pg_mask, floor_hz, self.other_clocks)


def _is_cpu_clock(param, declared):
    # type: (str, Dict[str, Tuple[str, List[str]]]) -> bool
    if param in declared:
        kind, paths = declared[param]
        return kind == 'CLOCK' and any('/cpufreq/' in path for path in paths)
    return param.startswith('CPU_') and param != 'CPU_ONLINE'


def parse_nvpmodel_conf(text, source='<text>'):
    # type: (str, str) -> Tuple[List[PowerMode], Optional[int]]
    """(modes in file order, default mode id from PM_CONFIG or None); NvpModelError names source:line."""
    declared = {}  # type: Dict[str, Tuple[str, List[str]]]
    builders = []  # type: List[_ModeBuilder]
    default_id = None  # type: Optional[int]
    section = None  # 'PARAM' name, or a _ModeBuilder, or None
    mode_lines = []  # type: List[Tuple[int, _ModeBuilder, List[str]]]
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line or line.startswith('#'):
            continue
        where = '%s:%d' % (source, number)
        header = _HEADER.match(line)
        if header:
            kind, attributes = header.group(1), dict(_ATTRIBUTE.findall(header.group(2)))
            section = None
            if kind == 'PARAM' and 'NAME' in attributes:
                declared[attributes['NAME']] = (attributes.get('TYPE', ''), [])
                section = attributes['NAME']
            elif kind == 'POWER_MODEL':
                section = _mode_builder(attributes, where, builders)
                builders.append(section)
            elif kind == 'PM_CONFIG' and 'DEFAULT' in attributes:
                default_id = _parse_int(attributes['DEFAULT'], where, 'PM_CONFIG DEFAULT')
            continue
        words = line.split()
        if isinstance(section, _ModeBuilder) and len(words) == 3:
            mode_lines.append((number, section, words))
        elif isinstance(section, str) and len(words) == 2:
            declared[section][1].append(words[1])
    # Mode lines are interpreted after the whole file: PARAM blocks may come after the modes using them.
    for number, builder, (param, argument, value) in mode_lines:
        _mode_line(builder, param, argument, value, '%s:%d' % (source, number), declared)
    if not builders:
        raise NvpModelError('%s: no < POWER_MODEL ID=.. NAME=.. > block' % source)
    return [builder.build() for builder in builders], default_id


def _mode_line(builder, param, argument, value, where, declared):
    # type: (_ModeBuilder, str, str, str, str, Dict[str, Tuple[str, List[str]]]) -> None
    if param == 'CPU_ONLINE':
        builder.online_flags.append(_parse_int(value, where, 'CPU_ONLINE %s' % argument) != 0)
    elif param == 'TPC_POWER_GATING' and argument == 'TPC_PG_MASK':
        builder.tpc_pg_mask = _parse_int(value, where, 'TPC_POWER_GATING TPC_PG_MASK')
    elif argument in ('MAX_FREQ', 'MIN_FREQ') and _is_cpu_clock(param, declared):
        khz = _parse_int(value, where, '%s %s' % (param, argument))
        if khz < -1:
            raise NvpModelError('%s: %s %s %s: must be a frequency in kHz or -1' % (where, param, argument, value))
        if argument == 'MIN_FREQ':
            builder.cpu_floors_khz.append(khz)
        elif khz == 0:
            # Not a cap nvpmodel can apply: that one line is left out, not the whole conf.
            LOG.warning('%s: %s MAX_FREQ 0 is not a CPU cap; line ignored', where, param)
        else:
            builder.cpu_caps_khz.append(-1 if khz >= _INT_MAX_KHZ else khz)
    elif argument in ('MAX_FREQ', 'MIN_FREQ'):
        try:
            builder.other_clocks['%s %s' % (param, argument)] = int(value)
        except ValueError:
            LOG.warning('%s: %s %s %r is not a number; line ignored', where, param, argument, value)


def _mode_builder(attributes, where, builders):
    # type: (Dict[str, str], str, List[_ModeBuilder]) -> _ModeBuilder
    if 'ID' not in attributes or 'NAME' not in attributes:
        raise NvpModelError('%s: POWER_MODEL needs ID= and NAME=' % where)
    mode_id = _parse_int(attributes['ID'], where, 'POWER_MODEL ID')
    if any(builder.mode_id == mode_id for builder in builders):
        raise NvpModelError('%s: POWER_MODEL ID=%d appears twice' % (where, mode_id))
    return _ModeBuilder(mode_id, attributes['NAME'])


def _parse_int(text, where, field):
    # type: (str, str, str) -> int
    try:
        return int(text)
    except ValueError:
        raise NvpModelError('%s: %s: expected an integer, read %r' % (where, field, text))


def load_nvpmodel_conf(path=DEFAULT_CONF):
    # type: (str) -> Tuple[List[PowerMode], Optional[int]]
    try:
        with open(path) as handle:
            text = handle.read()
    except (OSError, UnicodeDecodeError) as error:
        raise NvpModelError('%s: cannot read nvpmodel configuration: %s' % (path, error))
    return parse_nvpmodel_conf(text, source=path)


# ====================================================================== the actuator
class NvpModel(object):
    """Switches nvpmodel modes to cap the CPU frequency; same face as CpuFreq (set_frequency, snapshot...).

    command: the nvpmodel program, a path or an argument list (e.g. ['sudo', '-n', 'nvpmodel']); run
    without a shell, stdin closed (so a reboot prompt cannot block), within timeout_s.
    mode_for_f_hz: optional explicit {f_hz: mode id}; by default derived from the conf's CPU caps.
    cpufreq_root: where to read the frequency table that caps are resolved against (None: do not).
    """

    def __init__(self, conf_path=DEFAULT_CONF, command='nvpmodel', mode_for_f_hz=None,
                 cpufreq_root=DEFAULT_CPU_ROOT, timeout_s=10.0, verify=True):
        # type: (str, Union[str, Sequence[str]], Optional[Mapping[float, int]], Optional[str], float, bool) -> None
        self.conf_path = conf_path
        self.command = [command] if isinstance(command, str) else list(command)
        self.timeout_s = float(timeout_s)
        self.verify = verify
        modes, self.default_mode_id = load_nvpmodel_conf(conf_path)
        self.modes = {mode.mode_id: mode for mode in modes}  # type: Dict[int, PowerMode]
        self._cpufreq = self._open_cpufreq(cpufreq_root)
        self._table_hz = self._read_table(self._cpufreq)
        self._initial = None  # type: Optional[NvpModeState]
        self.reboot_modes = self._modes_needing_reboot()  # type: List[int]
        if mode_for_f_hz:
            self._choices = self._explicit_choices(mode_for_f_hz)
        else:
            self._choices = self._derived_choices()
        self._choices = [(f_hz, mode_id) for f_hz, mode_id in self._choices if mode_id not in self.reboot_modes]
        if not self._choices:
            raise NvpModelError('%s: no mode with a usable CPU cap to set frequencies with (give mode_for_f_hz, '
                                'or a readable cpufreq root to resolve uncapped modes; modes needing a reboot: %s)'
                                % (conf_path, self.reboot_modes or 'none'))

    def __repr__(self):
        return 'NvpModel(%r, command=%r, choices=%s)' % (
            self.conf_path, self.command, ['%.4g GHz: %d' % (f / 1e9, m) for f, m in self._choices])

    def _modes_needing_reboot(self):
        # type: () -> List[int]
        """Modes whose TPC_PG_MASK differs from the current mode's: nvpmodel asks for a reboot to enter
        them, so they are left out (named in the log). Only asked of nvpmodel when the masks differ."""
        masks = set(mode.tpc_pg_mask for mode in self.modes.values() if mode.tpc_pg_mask is not None)
        if len(masks) < 2:
            return []
        try:
            current = self.query()
        except NvpModelError as error:
            LOG.warning('nvpmodel: the current mode is unknown (%s); modes needing a reboot are found when '
                        'nvpmodel asks for one', error)
            return []
        mode = self.modes.get(current.mode_id)
        if mode is None or mode.tpc_pg_mask is None:
            return []
        excluded = sorted(other.mode_id for other in self.modes.values()
                          if other.tpc_pg_mask is not None and other.tpc_pg_mask != mode.tpc_pg_mask)
        if excluded:
            LOG.warning('nvpmodel: modes %s are not used: their TPC_PG_MASK differs from mode %d %s\'s (%d), so '
                        'nvpmodel would ask for a reboot to enter them', ', '.join(
                            '%d %s' % (mode_id, self.modes[mode_id].name) for mode_id in excluded),
                        mode.mode_id, mode.name, mode.tpc_pg_mask)
        return excluded

    @staticmethod
    def _open_cpufreq(cpufreq_root):
        # type: (Optional[str]) -> Optional[CpuFreq]
        if cpufreq_root is None:
            return None
        try:
            return CpuFreq(cpufreq_root)
        except CpuFreqError as error:
            LOG.warning('nvpmodel: CPU caps used as written in the conf, frequency not measured (%s)', error)
            return None

    @staticmethod
    def _read_table(cpufreq):
        # type: (Optional[CpuFreq]) -> Optional[List[float]]
        if cpufreq is None:
            return None
        try:
            return cpufreq.available_frequencies_hz()
        except CpuFreqError as error:
            LOG.warning('nvpmodel: CPU caps used as written in the conf (%s)', error)
            return None

    def _resolve_cap_hz(self, cap_hz):
        # type: (float) -> Optional[float]
        """The frequency the kernel runs under a cap: the highest table entry <= cap (None if unknown)."""
        if self._table_hz is None:
            return None if math.isinf(cap_hz) else cap_hz
        below = [f_hz for f_hz in self._table_hz if f_hz <= cap_hz + _MATCH_SLACK_HZ]
        return below[-1] if below else self._table_hz[0]

    def _explicit_choices(self, mapping):
        # type: (Mapping[float, int]) -> List[Tuple[float, int]]
        choices = []
        for key, value in mapping.items():
            try:
                f_hz, mode_id = float(key), int(value)
            except (TypeError, ValueError):
                raise NvpModelError('mode_for_f_hz entry %r: %r: expected f_hz: mode id' % (key, value))
            if not (math.isfinite(f_hz) and f_hz > 0):
                raise NvpModelError('mode_for_f_hz entry %r: f_hz must be finite and positive' % (key,))
            if mode_id not in self.modes:
                raise NvpModelError('mode_for_f_hz entry %r: mode %d is not in %s (modes: %s)' % (
                    key, mode_id, self.conf_path, sorted(self.modes)))
            choices.append((f_hz, mode_id))
        return sorted(choices)

    def _derived_choices(self):
        # type: () -> List[Tuple[float, int]]
        best = {}  # type: Dict[float, PowerMode]
        for mode in self.modes.values():
            if mode.cpu_max_freq_hz is None:
                continue
            cap_hz = self._resolve_cap_hz(mode.cpu_max_freq_hz)
            if cap_hz is None:
                LOG.warning('nvpmodel: mode %d %s is uncapped and the cpufreq table is unknown: not used',
                            mode.mode_id, mode.name)
                continue
            if cap_hz not in best or self._preferred(mode, best[cap_hz]):
                best[cap_hz] = mode
        return sorted((cap_hz, mode.mode_id) for cap_hz, mode in best.items())

    @staticmethod
    def _preferred(mode, other):
        # type: (PowerMode, PowerMode) -> bool
        """At one cap, more online cores keep more of the stack's parallelism; then the lower id."""
        return (-(mode.online_cores or 0), mode.mode_id) < (-(other.online_cores or 0), other.mode_id)

    # ------------------------------------------------------------------ frequency face
    def mode_for(self, f_hz):
        # type: (float) -> Tuple[int, float]
        """(mode id, applied cap [Hz]) for f_hz: the smallest cap >= f_hz, else the highest cap."""
        try:
            valid = math.isfinite(f_hz) and f_hz > 0
        except TypeError:
            valid = False
        if not valid:
            raise NvpModelError('frequency %r Hz: must be a finite positive number' % (f_hz,))
        for cap_hz, mode_id in self._choices:
            if cap_hz + _MATCH_SLACK_HZ >= f_hz:
                return mode_id, cap_hz
        cap_hz, mode_id = self._choices[-1]
        return mode_id, cap_hz

    def available_frequencies_hz(self):
        # type: () -> List[float]
        """The caps [Hz] set_frequency can apply, ascending."""
        return [cap_hz for cap_hz, _ in self._choices]

    def snap(self, f_hz):
        # type: (float) -> float
        """The cap [Hz] set_frequency(f_hz) would apply."""
        return self.mode_for(f_hz)[1]

    def set_frequency(self, f_hz):
        # type: (float) -> float
        """Switch to the mode for f_hz; returns its cap [Hz]. Remembers the mode found first, for restore()."""
        mode_id, cap_hz = self.mode_for(f_hz)
        self.set_mode(mode_id)
        return cap_hz

    def cap_frequency_hz(self, state=None):
        # type: (Optional[NvpModeState]) -> float
        """The CPU cap [Hz] of the current mode (as resolved for set_frequency): a limit, not what runs;
        NvpModelError if it has none."""
        state = state or self.query()
        for cap_hz, mode_id in self._choices:
            if mode_id == state.mode_id:
                return cap_hz
        mode = self.modes.get(state.mode_id)
        resolved_hz = self._resolve_cap_hz(mode.cpu_max_freq_hz) if mode and mode.cpu_max_freq_hz else None
        if resolved_hz is None:
            raise NvpModelError('nvpmodel mode %d %s: its CPU cap is unknown' % (state.mode_id, state.name))
        return resolved_hz

    def current_frequency_hz(self):
        # type: () -> float
        """The measured CPU frequency [Hz] (scaling_cur_freq of the first active policy); the governor
        moves it between the mode's floor and its cap. NvpModelError without a readable cpufreq tree."""
        if self._cpufreq is None:
            raise NvpModelError('nvpmodel: no cpufreq tree to measure the frequency in (cap: see cap_frequency_hz)')
        try:
            return self._cpufreq.current_frequency_hz()
        except CpuFreqError as error:
            raise NvpModelError('nvpmodel: cannot measure the frequency: %s' % error)

    def status(self):
        # type: () -> NvpModelStatus
        """The current mode (nvpmodel -q), the CPUs online and the measured frequency, beside the cap."""
        state = self.query()
        online = None  # type: Optional[List[int]]
        cur_hz = None  # type: Optional[float]
        cap_hz = None  # type: Optional[float]
        if self._cpufreq is not None:
            try:
                online = self._cpufreq.online_cpus()
                cur_hz = self._cpufreq.current_frequency_hz()
            except CpuFreqError as error:
                LOG.warning('nvpmodel status: %s', error)
        try:
            cap_hz = self.cap_frequency_hz(state)
        except NvpModelError:
            pass
        return NvpModelStatus(state.mode_id, state.name, online, cur_hz, cap_hz, self.modes.get(state.mode_id))

    def uncapped_mode(self):
        # type: () -> PowerMode
        """The mode NvpModelCpuFreq enters: uncapped CPU (-1), the most cores online, no reboot needed
        (MAXN on every Jetson conf seen); NvpModelError when the conf has none."""
        candidates = [mode for mode in self.modes.values() if mode.cpu_max_freq_hz is not None and
                      math.isinf(mode.cpu_max_freq_hz) and mode.mode_id not in self.reboot_modes]
        if not candidates:
            raise NvpModelError('%s: no mode with an uncapped CPU (MAXN) that needs no reboot' % self.conf_path)
        return min(candidates, key=lambda mode: (-(mode.online_cores or 0), mode.mode_id))

    # ------------------------------------------------------------------ the command
    def _run(self, arguments):
        # type: (List[str]) -> str
        argv = self.command + arguments
        shown = ' '.join(argv)
        try:
            completed = subprocess.run(argv, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                                       stderr=subprocess.STDOUT, universal_newlines=True, timeout=self.timeout_s)
        except subprocess.TimeoutExpired:
            raise NvpModelError('%s: no answer within %.1f s' % (shown, self.timeout_s))
        except OSError as error:
            raise NvpModelError('%s: cannot run: %s' % (shown, error.strerror or error))
        output = completed.stdout or ''
        if _REBOOT_PROMPT.search(output):
            raise NvpModelError('%s: failed: nvpmodel asks for a reboot to enter this mode (declined, stdin is '
                                'closed): %s' % (shown, ' / '.join(line.strip() for line in output.splitlines()
                                                                   if line.strip())))
        if completed.returncode != 0 or 'NVPM ERROR' in output:
            raise NvpModelError('%s: failed (exit status %d): %s' % (
                shown, completed.returncode, output.strip() or '<no output>'))
        return output

    def query(self):
        # type: () -> NvpModeState
        """Run nvpmodel -q: the current mode."""
        output = self._run(['-q'])
        lines = [line.strip() for line in output.splitlines() if line.strip()]
        for index, line in enumerate(lines):
            match = _QUERY_NAME.search(line)
            if not match:
                continue
            name = match.group(1)
            if index + 1 < len(lines) and re.match(r'^\d+$', lines[index + 1]):
                return NvpModeState(int(lines[index + 1]), name)
            by_name = [mode.mode_id for mode in self.modes.values() if mode.name == name]
            if len(by_name) == 1:
                return NvpModeState(by_name[0], name)
        raise NvpModelError('%s -q: no "NV Power Mode: NAME" and id in its output: %r' % (
            ' '.join(self.command), output.strip()))

    def set_mode(self, mode_id):
        # type: (int) -> None
        """Run nvpmodel -m mode_id (and, with verify, check with -q that it took)."""
        if mode_id not in self.modes:
            raise NvpModelError('nvpmodel mode %r is not in %s (modes: %s)' % (
                mode_id, self.conf_path, sorted(self.modes)))
        if mode_id in self.reboot_modes:
            raise NvpModelError('nvpmodel mode %d %s: needs a reboot from the current mode (its TPC_PG_MASK '
                                'differs); not switched' % (mode_id, self.modes[mode_id].name))
        if self._initial is None:
            self._initial = self.query()
        # -f: nvpmodel applies the conf it is given; without it, its own default file.
        self._run(['-m', str(int(mode_id)), '-f', self.conf_path])
        if self.verify:
            state = self.query()
            if state.mode_id != mode_id:
                raise NvpModelError('%s -m %d: the mode is still %d %s afterwards' % (
                    ' '.join(self.command), mode_id, state.mode_id, state.name))
        LOG.debug('nvpmodel mode %d %s', mode_id, self.modes[mode_id].name)

    def snapshot(self):
        # type: () -> NvpModeState
        return self.query()

    def restore(self, snapshot=None):
        # type: (Optional[NvpModeState]) -> None
        """Switch back to snapshot's mode (default: the mode found before this object's first switch)."""
        snapshot = snapshot if snapshot is not None else self._initial
        if snapshot is not None:
            self.set_mode(snapshot.mode_id)


# ====================================================================== nvpmodel MAXN + cpufreq pinning
class CombinedSnapshot(object):
    """What NvpModelCpuFreq found: the nvpmodel mode and the cpufreq settings under it."""

    __slots__ = ('mode', 'cpufreq')

    def __init__(self, mode, cpufreq):
        # type: (NvpModeState, CpuFreqSnapshot) -> None
        self.mode = mode
        self.cpufreq = cpufreq

    def __eq__(self, other):
        return isinstance(other, CombinedSnapshot) and (self.mode, self.cpufreq) == (other.mode, other.cpufreq)

    def __ne__(self, other):
        return not self == other

    def __repr__(self):
        return 'CombinedSnapshot(%r, %r)' % (self.mode, self.cpufreq)

    def to_dict(self):
        # type: () -> Dict[str, Any]
        return {'format': COMBINED_SNAPSHOT_FORMAT, 'version': SNAPSHOT_VERSION, 'mode': self.mode.to_dict(),
                'cpufreq': self.cpufreq.to_dict()}

    @classmethod
    def from_dict(cls, data, where='snapshot'):
        # type: (Any, str) -> CombinedSnapshot
        check_snapshot_format(data, COMBINED_SNAPSHOT_FORMAT, SNAPSHOT_VERSION, where)
        return cls(NvpModeState.from_dict(data.get('mode'), where + '.mode'),
                   CpuFreqSnapshot.from_dict(data.get('cpufreq'), where + '.cpufreq'))


class NvpModelCpuFreq(object):
    """nvpmodel enters MAXN (all cores, no cap) once; cpufreq pins every frequency after that.

    The profile swept with cpufreq pinning (8 cores, fixed frequency) then holds. Same face as CpuFreq.
    restore() puts back the cpufreq settings MAXN had before the first pin (every policy is online
    then, also those offline at start), then the nvpmodel mode found first, which rewrites its own
    limits and cores: the robot is left as found.
    """

    def __init__(self, nvpmodel, cpufreq):
        # type: (NvpModel, CpuFreq) -> None
        self.nvpmodel = nvpmodel
        self.cpufreq = cpufreq
        self.maxn = nvpmodel.uncapped_mode()
        self._initial = None  # type: Optional[CombinedSnapshot]
        self._under_maxn = None  # type: Optional[CpuFreqSnapshot]

    def __repr__(self):
        return 'NvpModelCpuFreq(mode %d %s, %r)' % (self.maxn.mode_id, self.maxn.name, self.cpufreq)

    def _enter_maxn(self):
        # type: () -> None
        if self.nvpmodel.query().mode_id != self.maxn.mode_id:
            self.nvpmodel.set_mode(self.maxn.mode_id)

    def available_frequencies_hz(self):
        # type: () -> List[float]
        return self.cpufreq.available_frequencies_hz()

    def snap(self, f_hz):
        # type: (float) -> float
        return self.cpufreq.snap(f_hz)

    def set_frequency(self, f_hz):
        # type: (float) -> float
        if self._initial is None:
            self._initial = self.snapshot()
        self._enter_maxn()
        try:
            if self._under_maxn is None:
                self._under_maxn = self.cpufreq.snapshot()
            return self.cpufreq.set_frequency(f_hz)
        except CpuFreqError as error:
            raise NvpModelError('in mode %d %s: %s' % (self.maxn.mode_id, self.maxn.name, error))

    def current_frequency_hz(self):
        # type: () -> float
        return self.cpufreq.current_frequency_hz()

    def status(self):
        # type: () -> NvpModelStatus
        return self.nvpmodel.status()

    def snapshot(self):
        # type: () -> CombinedSnapshot
        return CombinedSnapshot(self.nvpmodel.snapshot(), self.cpufreq.snapshot())

    def restore(self, snapshot=None):
        # type: (Optional[CombinedSnapshot]) -> None
        snapshot = snapshot if snapshot is not None else self._initial
        if snapshot is None:
            return
        first_error = None  # type: Optional[Exception]
        try:
            self.cpufreq.restore(self._under_maxn or snapshot.cpufreq)
        except CpuFreqError as error:
            first_error = NvpModelError('cpufreq restore: %s' % error)
        self.nvpmodel.restore(snapshot.mode)
        self._under_maxn = None
        if first_error is not None:
            raise first_error
