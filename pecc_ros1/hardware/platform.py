"""The power mode and the online CPUs a robot runs in: read at start, recorded with a sweep, compared.

A stock AGX Xavier boots in MODE_15W (4 cores online, CPU cap 1.2 GHz); a profile swept in MAXN with 8
cores then predicts neither latency nor power, and cpufreq pins only the online policies. So the
platform is read where pecc runs (``nvpmodel -q`` where the command exists, and every
<cpu_root>/cpuN/online), recorded beside a sweep log and in the profile's provenance as one line::

    platform: nvpmodel mode 0 MAXN; cpus online 0-7 of 8

and compared at start: a different mode, or cores offline that the sweep had, is a warning.
"""
import glob
import json
import logging
import os
import re
import shutil
import subprocess
from typing import Any, Dict, Iterable, List, Optional, Sequence, Tuple, Union

LOG = logging.getLogger(__name__)

PROVENANCE_PREFIX = 'platform:'
SIDECAR_SUFFIX = '.platform.json'
_QUERY = re.compile(r'NV Power Mode:\s*(\S+)')
_LINE = re.compile(r'^platform:\s*(?:nvpmodel mode (-?\d+) (\S+)|no nvpmodel)\s*;\s*cpus online (\S*) of (\d+)\s*$')


class PlatformState(object):
    """nvpmodel's mode (None where there is no nvpmodel), the CPUs online and how many CPUs there are."""

    __slots__ = ('mode_id', 'mode_name', 'online_cpus', 'cpu_count')

    def __init__(self, mode_id, mode_name, online_cpus, cpu_count):
        # type: (Optional[int], Optional[str], Sequence[int], int) -> None
        self.mode_id = mode_id
        self.mode_name = mode_name
        self.online_cpus = sorted(online_cpus)
        self.cpu_count = int(cpu_count)

    def __eq__(self, other):
        return isinstance(other, PlatformState) and self.as_dict() == other.as_dict()

    def __ne__(self, other):
        return not self == other

    def __repr__(self):
        return 'PlatformState(%s)' % self.provenance_line()

    @property
    def offline_cpus(self):
        # type: () -> List[int]
        return [cpu for cpu in range(self.cpu_count) if cpu not in self.online_cpus]

    def mode_text(self):
        # type: () -> str
        return 'no nvpmodel' if self.mode_id is None else 'nvpmodel mode %d %s' % (self.mode_id, self.mode_name)

    def provenance_line(self):
        # type: () -> str
        """'platform: nvpmodel mode 0 MAXN; cpus online 0-7 of 8' (the '#' line of a profile)."""
        return '%s %s; cpus online %s of %d' % (PROVENANCE_PREFIX, self.mode_text(), cpu_ranges(self.online_cpus),
                                                self.cpu_count)

    def as_dict(self):
        # type: () -> Dict[str, object]
        return {'nvpmodel_mode_id': self.mode_id, 'nvpmodel_mode': self.mode_name,
                'online_cpus': list(self.online_cpus), 'cpu_count': self.cpu_count}

    @classmethod
    def from_dict(cls, data):
        # type: (Dict[str, Any]) -> PlatformState
        mode_id = data.get('nvpmodel_mode_id')
        name = data.get('nvpmodel_mode')
        return cls(None if mode_id is None else int(mode_id), None if name is None else str(name),
                   [int(cpu) for cpu in data.get('online_cpus', [])], int(data.get('cpu_count', 0)))


def cpu_ranges(cpus):
    # type: (Iterable[int]) -> str
    """[0, 1, 2, 3, 6] -> '0-3,6' (the kernel's cpu list format)."""
    cpus = sorted(set(cpus))
    parts = []  # type: List[str]
    first = 0
    while first < len(cpus):
        last = first
        while last + 1 < len(cpus) and cpus[last + 1] == cpus[last] + 1:
            last += 1
        parts.append(str(cpus[first]) if first == last else '%d-%d' % (cpus[first], cpus[last]))
        first = last + 1
    return ','.join(parts)


def parse_cpu_ranges(text):
    # type: (str) -> List[int]
    cpus = []  # type: List[int]
    for part in filter(None, text.split(',')):
        low, _, high = part.partition('-')
        cpus.extend(range(int(low), int(high or low) + 1))
    return cpus


def read_online_cpus(cpu_root):
    # type: (str) -> List[int]
    """Every cpuN under cpu_root whose online file says 1 (a CPU without one, cpu0, is online)."""
    cpus = []
    for path in glob.glob(os.path.join(cpu_root, 'cpu[0-9]*')):
        name = os.path.basename(path)
        if not (os.path.isdir(path) and name[3:].isdigit()):
            continue
        online_path = os.path.join(path, 'online')
        try:
            with open(online_path) as handle:
                online = handle.read().strip() != '0'
        except (IOError, OSError):
            online = not os.path.exists(online_path)
        if online:
            cpus.append(int(name[3:]))
    return sorted(cpus)


def query_nvpmodel(command='nvpmodel', timeout_s=10.0):
    # type: (Union[str, Sequence[str]], float) -> Optional[Tuple[int, str]]
    """(mode id, mode name) from `nvpmodel -q`, or None where there is no nvpmodel (or it cannot answer:
    logged). command: a name, a path or an argument list."""
    argv = [command] if isinstance(command, str) else list(command)
    if shutil.which(argv[0]) is None:
        return None
    try:
        completed = subprocess.run(argv + ['-q'], stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                                   stderr=subprocess.STDOUT, universal_newlines=True, timeout=timeout_s)
    except (OSError, subprocess.TimeoutExpired) as error:
        LOG.warning('platform: %s -q: %s', ' '.join(argv), error)
        return None
    lines = [line.strip() for line in (completed.stdout or '').splitlines() if line.strip()]
    for index, line in enumerate(lines):
        match = _QUERY.search(line)
        if match and index + 1 < len(lines) and lines[index + 1].isdigit():
            return int(lines[index + 1]), match.group(1)
    LOG.warning('platform: %s -q: no mode in %r', ' '.join(argv), completed.stdout)
    return None


def read_platform_state(cpu_root='/sys/devices/system/cpu', nvpmodel_command='nvpmodel'):
    # type: (str, Optional[Union[str, Sequence[str]]]) -> PlatformState
    """The mode (nvpmodel_command -q where it exists; None: do not ask) and the CPUs under cpu_root."""
    cpus = [int(os.path.basename(p)[3:]) for p in glob.glob(os.path.join(cpu_root, 'cpu[0-9]*'))
            if os.path.basename(p)[3:].isdigit()]
    mode = query_nvpmodel(nvpmodel_command) if nvpmodel_command else None
    return PlatformState(None if mode is None else mode[0], None if mode is None else mode[1],
                         read_online_cpus(cpu_root), max(cpus) + 1 if cpus else 0)


def platform_from_comments(comments):
    # type: (Iterable[str]) -> Optional[PlatformState]
    """The platform a profile was swept on, from its '#' lines (None if it does not say)."""
    for comment in comments:
        match = _LINE.match(comment.strip())
        if match:
            mode_id = None if match.group(1) is None else int(match.group(1))
            return PlatformState(mode_id, match.group(2), parse_cpu_ranges(match.group(3)), int(match.group(4)))
    return None


def stock_warnings(now):
    # type: (PlatformState) -> List[str]
    """What to say at start whatever the profile: cores offline (cpufreq pins only the online ones)."""
    if not now.offline_cpus:
        return []
    return ['cpus %s of %d are offline (%s): cpufreq pins only the online ones, and a profile swept with all '
            'cores does not predict this robot' % (cpu_ranges(now.offline_cpus), now.cpu_count, now.mode_text())]


def compare(swept, now):
    # type: (Optional[PlatformState], PlatformState) -> List[str]
    """Warnings when the robot is not in the platform the profile was swept in (none when it is).
    Without a swept platform, only stock_warnings."""
    if swept is None:
        return stock_warnings(now) + ['the profile does not say which power mode and cores it was swept with']
    warnings = []
    if swept.mode_id is not None and (now.mode_id, now.mode_name) != (swept.mode_id, swept.mode_name):
        warnings.append('the profile was swept in %s; the robot runs %s' % (swept.mode_text(), now.mode_text()))
    if now.online_cpus != swept.online_cpus:
        warnings.append('the profile was swept with cpus %s online; now %s are' % (
            cpu_ranges(swept.online_cpus), cpu_ranges(now.online_cpus) or 'none'))
    return warnings


def sidecar_path(sweep_log_path):
    # type: (str) -> str
    """Where a sweep log's platform is recorded: SWEEP.csv -> SWEEP.csv.platform.json."""
    return sweep_log_path + SIDECAR_SUFFIX


def read_sidecar(path):
    # type: (str) -> Optional[PlatformState]
    if not os.path.exists(path):
        return None
    try:
        with open(path) as handle:
            return PlatformState.from_dict(json.load(handle))
    except (OSError, ValueError, TypeError, AttributeError) as error:
        LOG.warning('platform: %s cannot be read: %s', path, error)
        return None


def write_sidecar(path, state):
    # type: (str, PlatformState) -> None
    temporary = path + '.tmp'
    with open(temporary, 'w') as handle:
        json.dump(state.as_dict(), handle, indent=1, sort_keys=True)
        handle.write('\n')
    os.rename(temporary, path)


def startup_warnings(profile_comments, cpu_root, nvpmodel_command, frequency_backend):
    # type: (Iterable[str], str, Optional[Union[str, Sequence[str]]], str) -> List[str]
    """What pecc_node says at start about the platform: against the profile's 'platform:' line when it
    has one (mode and cores), else cores offline only. Not for the nvpmodel backends, which set the mode
    themselves."""
    if frequency_backend in ('nvpmodel', 'nvpmodel_cpufreq'):
        return []
    now = read_platform_state(cpu_root, nvpmodel_command)
    swept = platform_from_comments(profile_comments)
    return stock_warnings(now) if swept is None else compare(swept, now)
