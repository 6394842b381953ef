"""Fake hardware laid out like the real thing: sysfs trees, an nvpmodel executable, an INA260 on SMBus.

One implementation shared by the unit tests, the simulator and the rostests. Every builder takes a fake
sysfs root (the analogue of ``/sys``) and returns the directory the matching reader class takes.

A real kernel updates scaling_cur_freq itself; here ``sync_cur_freq(cpu_root)`` does it from what was
written, and ``effective_frequency_hz(cpu_root)`` tells a simulator the frequency a pinned tree means.
Values are given in SI (Hz, W, V, A) and written in the kernel's units (kHz, mW, mV, mA, uW).
"""
import errno
import glob
import json
import os
import stat
import sys
from typing import Callable, Dict, List, Optional, Sequence, Tuple, Union

from pecc_ros1.hardware.cpufreq import cpu_root_of
from pecc_ros1.pair_grid import XAVIER_CARMEL_FREQUENCIES_KHZ

XAVIER_POLICY_CPUS = {0: (0, 1), 2: (2, 3), 4: (4, 5), 6: (6, 7)}  # type: Dict[int, Sequence[int]]
XAVIER_GOVERNORS = ('interactive', 'conservative', 'ondemand', 'userspace', 'powersave', 'performance',
                    'schedutil')

# The AGX Xavier's two INA3221 (0x40: GPU, CPU, SOC; 0x41: CV, VDDRQ, SYS5V); powers are plausible, not measured.
# Rails and their power [W], in channel order: a dict or (name, W) pairs.
RailsW = Union[Dict[str, float], Sequence[Tuple[str, float]]]
XAVIER_RAILS_W = (('GPU', 0.6), ('CPU', 2.4), ('SOC', 1.9), ('CV', 0.3), ('VDDRQ', 0.7), ('SYS5V', 2.1))
XAVIER_INA3221_DEVICES = ('1-0040', '1-0041')


def _write(path, value):
    # type: (str, object) -> None
    directory = os.path.dirname(path)
    if directory and not os.path.isdir(directory):
        os.makedirs(directory)
    with open(path, 'w') as handle:
        handle.write('%s\n' % (value,))


def _read(path):
    # type: (str) -> str
    with open(path) as handle:
        return handle.read().strip()


def _khz(f_hz):
    # type: (float) -> int
    return int(round(f_hz / 1000.0))


# ====================================================================== cpufreq
def make_xavier_cpufreq_tree(sysfs_root, frequencies_khz=XAVIER_CARMEL_FREQUENCIES_KHZ, governor='schedutil',
                             policy_cpus=None, with_policy_dirs=True, with_frequency_table=True):
    # type: (str, Sequence[int], str, Optional[Dict[int, Sequence[int]]], bool, bool) -> str
    """A Xavier-like cpufreq tree under sysfs_root; returns its cpu root (sysfs_root/devices/system/cpu).

    policy_cpus maps a policy number to its CPUs (default: policy0/2/4/6 with two Carmel cores each).
    with_policy_dirs=False lays it out like an old kernel: real cpuN/cpufreq/ directories only.
    with_frequency_table=False leaves out scaling_available_frequencies (bounds-only driver).
    """
    cpu_root = cpu_root_of(sysfs_root)
    policy_cpus = policy_cpus or XAVIER_POLICY_CPUS
    table = sorted(frequencies_khz)
    for policy, cpus in sorted(policy_cpus.items()):
        cpu_list = ' '.join(str(cpu) for cpu in cpus)
        if with_policy_dirs:
            policy_dir = os.path.join(cpu_root, 'cpufreq', 'policy%d' % policy)
        else:
            policy_dir = os.path.join(cpu_root, 'cpu%d' % cpus[0], 'cpufreq')
        files = {
            'affected_cpus': cpu_list,
            'related_cpus': cpu_list,
            'cpuinfo_min_freq': table[0],
            'cpuinfo_max_freq': table[-1],
            'cpuinfo_cur_freq': table[-1],
            'cpuinfo_transition_latency': 500000,
            'scaling_available_governors': ' '.join(XAVIER_GOVERNORS),
            'scaling_driver': 'tegra194',
            'scaling_governor': governor,
            'scaling_min_freq': table[0],
            'scaling_max_freq': table[-1],
            'scaling_cur_freq': table[-1],
            'scaling_setspeed': table[-1] if governor == 'userspace' else '<unsupported>',
        }
        if with_frequency_table:
            files['scaling_available_frequencies'] = ' '.join(str(khz) for khz in table) + ' '
        for name, value in files.items():
            _write(os.path.join(policy_dir, name), value)
        for cpu in cpus:
            _write(os.path.join(cpu_root, 'cpu%d' % cpu, 'online'), 1)
            link = os.path.join(cpu_root, 'cpu%d' % cpu, 'cpufreq')
            if with_policy_dirs and not os.path.lexists(link):
                os.symlink(os.path.join('..', 'cpufreq', 'policy%d' % policy), link)
    sync_cur_freq(cpu_root)
    return cpu_root


def _fake_policy_dirs(cpu_root):
    # type: (str) -> List[str]
    policies = sorted(glob.glob(os.path.join(cpu_root, 'cpufreq', 'policy[0-9]*')))
    if policies:
        return policies
    return sorted(p for p in glob.glob(os.path.join(cpu_root, 'cpu[0-9]*', 'cpufreq')) if not os.path.islink(p))


def _resolve_khz(table_khz, target_khz, min_khz, max_khz):
    # type: (List[int], int, int, int) -> int
    """The table entry the kernel would run for target within [min, max]: lowest >= target, else highest."""
    within = [khz for khz in table_khz if min_khz <= khz <= max_khz]
    if not within:
        return min(table_khz, key=lambda khz: abs(khz - target_khz))
    at_or_above = [khz for khz in within if khz >= target_khz]
    return at_or_above[0] if at_or_above else within[-1]


def _policy_effective_khz(policy_dir):
    # type: (str) -> int
    def number(name):
        return int(_read(os.path.join(policy_dir, name)))
    min_khz, max_khz = number('scaling_min_freq'), number('scaling_max_freq')
    table_path = os.path.join(policy_dir, 'scaling_available_frequencies')
    if os.path.exists(table_path):
        table = sorted(int(word) for word in _read(table_path).split())
    else:
        table = list(range(number('cpuinfo_min_freq'), number('cpuinfo_max_freq') + 1))
    governor = _read(os.path.join(policy_dir, 'scaling_governor'))
    setspeed = _read(os.path.join(policy_dir, 'scaling_setspeed'))
    if governor == 'userspace' and setspeed.isdigit():
        target_khz = min(max(int(setspeed), min_khz), max_khz)
        return _resolve_khz(table, target_khz, min_khz, max_khz)
    # Any other governor: assume the navigation load drives it to the cap (pinned when min == max).
    return _resolve_khz(table, max_khz, min_khz, max_khz)


def effective_policy_frequencies_hz(cpu_root):
    # type: (str) -> Dict[str, float]
    """Per active policy directory, the frequency [Hz] its settings pin (see effective_frequency_hz)."""
    result = {}
    for policy_dir in _fake_policy_dirs(cpu_root):
        affected = os.path.join(policy_dir, 'affected_cpus')
        if (os.path.exists(affected) and not _read(affected)) or _policy_offline(cpu_root, policy_dir):
            continue
        result[policy_dir] = _policy_effective_khz(policy_dir) * 1000.0
    return result


def effective_frequency_hz(cpu_root):
    # type: (str) -> float
    """The frequency [Hz] a fake tree runs at: the slowest active policy's.

    Per policy: scaling_setspeed under userspace (clamped into the limits), otherwise scaling_max_freq
    (which is the pinned value when min == max), resolved to the table like the kernel does.
    """
    frequencies = effective_policy_frequencies_hz(cpu_root)
    if not frequencies:
        raise ValueError('%s: no active cpufreq policy' % cpu_root)
    return min(frequencies.values())


def sync_cur_freq(cpu_root):
    # type: (str) -> None
    """Do what the kernel does on its own: scaling_cur_freq (and cpuinfo_cur_freq) <- the effective frequency."""
    for policy_dir, f_hz in effective_policy_frequencies_hz(cpu_root).items():
        _write(os.path.join(policy_dir, 'scaling_cur_freq'), _khz(f_hz))
        _write(os.path.join(policy_dir, 'cpuinfo_cur_freq'), _khz(f_hz))


def set_cpus_online(cpu_root, online_cpus, empty_affected_cpus=True):
    # type: (str, Sequence[int], bool) -> None
    """Bring CPUs on/offline like hotplug does: cpuN/online and (kernel 4.9) every policy's affected_cpus.

    empty_affected_cpus=False leaves affected_cpus as it was, as on newer kernels, whose inactive
    policies answer EBUSY instead (emulate that with ebusy_for_inactive_policies).
    """
    online = set(online_cpus)
    for path in glob.glob(os.path.join(cpu_root, 'cpu[0-9]*', 'online')):
        cpu = int(os.path.basename(os.path.dirname(path))[3:])
        _write(path, 1 if cpu in online else 0)
    if not empty_affected_cpus:
        return
    for policy_dir in _fake_policy_dirs(cpu_root):
        related = [int(word) for word in _read(os.path.join(policy_dir, 'related_cpus')).split()]
        _write(os.path.join(policy_dir, 'affected_cpus'), ' '.join(str(c) for c in related if c in online))


def _policy_offline(cpu_root, policy_dir):
    # type: (str, str) -> bool
    """Every CPU in related_cpus has cpuN/online 0."""
    related = [int(word) for word in _read(os.path.join(policy_dir, 'related_cpus')).split()]
    online_paths = [os.path.join(cpu_root, 'cpu%d' % cpu, 'online') for cpu in related]
    return not any(not os.path.exists(p) or _read(p) != '0' for p in online_paths)


def _inactive_policy_of(cpu_root, path):
    # type: (str, str) -> Optional[str]
    real = os.path.realpath(path)
    for policy_dir in _fake_policy_dirs(cpu_root):
        if real.startswith(os.path.realpath(policy_dir) + os.sep) and _policy_offline(cpu_root, policy_dir):
            return policy_dir
    return None


def ebusy_for_inactive_policies(cpu_root, read_text, write_text):
    # type: (str, Callable[[str], str], Callable[[str, str], None]) -> Tuple[Callable[[str], str], Callable[[str, str], None]]
    """(read, write) wrapping pecc_ros1.hardware._sysfs's: every file of a policy whose related_cpus are
    all offline answers OSError(EBUSY), as drivers/cpufreq/cpufreq.c show()/store() do for an inactive
    policy on newer kernels (4.9 empties affected_cpus instead). Monkeypatch them into _sysfs."""
    def busy(path):
        # type: (str) -> None
        if _inactive_policy_of(cpu_root, path) is not None:
            raise OSError(errno.EBUSY, os.strerror(errno.EBUSY), path)

    def read(path):
        # type: (str) -> str
        busy(path)
        return read_text(path)

    def write(path, text):
        # type: (str, str) -> None
        busy(path)
        write_text(path, text)
    return read, write


# ====================================================================== nvpmodel
# An AGX Xavier-like /etc/nvpmodel.conf. Mode ids, core counts and caps follow REFERENCE.md section 4;
# names beyond MAXN are illustrative (UNCONFIRMED), GPU/EMC lines are trimmed to one each.
_XAVIER_MODES = (  # (id, name, online cores, CPU max kHz or -1)
    (0, 'MAXN', 8, -1),
    (1, 'MODE_10W', 2, 1200000),
    (2, 'MODE_15W', 4, 1200000),
    (3, 'MODE_30W_ALL', 8, 1200000),
    (4, 'MODE_30W_6CORE', 6, 1450000),
    (5, 'MODE_30W_4CORE', 4, 1780000),
    (6, 'MODE_30W_2CORE', 2, 2100000),
)


def xavier_nvpmodel_conf(default_mode=2):
    # type: (int) -> str
    """The text of an AGX Xavier-like nvpmodel.conf (see _XAVIER_MODES)."""
    lines = ['# Fake AGX Xavier nvpmodel.conf (pecc_ros1.testing.fake_sysfs)', '',
             '< PARAM TYPE=FILE NAME=CPU_ONLINE >']
    lines += ['CORE_%d /sys/devices/system/cpu/cpu%d/online' % (core, core) for core in range(8)]
    for cluster, first_cpu in enumerate((0, 2, 4, 6)):
        base = '/sys/devices/system/cpu/cpu%d/cpufreq/' % first_cpu
        lines += ['', '< PARAM TYPE=CLOCK NAME=CPU_DENVER_%d >' % cluster,
                  'FREQ_TABLE %sscaling_available_frequencies' % base,
                  'MAX_FREQ %sscaling_max_freq' % base, 'MIN_FREQ %sscaling_min_freq' % base]
    lines += ['', '< PARAM TYPE=CLOCK NAME=GPU >',
              'MAX_FREQ /sys/devices/17000000.gv11b/devfreq/17000000.gv11b/max_freq',
              'MIN_FREQ /sys/devices/17000000.gv11b/devfreq/17000000.gv11b/min_freq',
              '', '< PARAM TYPE=CLOCK NAME=EMC >', 'MAX_FREQ /sys/kernel/nvpmodel_emc_cap/emc_iso_cap']
    for mode_id, name, cores, max_khz in _XAVIER_MODES:
        lines += ['', '< POWER_MODEL ID=%d NAME=%s >' % (mode_id, name)]
        lines += ['CPU_ONLINE CORE_%d %d' % (core, 1 if core < cores else 0) for core in range(8)]
        for cluster in range((cores + 1) // 2):
            lines += ['CPU_DENVER_%d MIN_FREQ 1200000' % cluster, 'CPU_DENVER_%d MAX_FREQ %d' % (cluster, max_khz)]
        lines += ['GPU MIN_FREQ 0', 'GPU MAX_FREQ -1', 'EMC MAX_FREQ 0']
    lines += ['', '< PM_CONFIG DEFAULT=%d >' % default_mode, '']
    return '\n'.join(lines)


def write_xavier_nvpmodel_conf(path, default_mode=2):
    # type: (str, int) -> str
    _write(path, xavier_nvpmodel_conf(default_mode))
    return path


# The fake nvpmodel is a program of its own (fake_nvpmodel.py, importing nothing of pecc_ros1), so it
# cannot share a bug with the parser it is used to test; make_fake_nvpmodel copies it into a bin directory.
FAKE_NVPMODEL_PROGRAM = os.path.join(os.path.dirname(os.path.abspath(__file__)), 'fake_nvpmodel.py')
FAKE_NVPMODEL_BEHAVIOURS = ('ok', 'nvpm_error', 'fail', 'hang', 'garbage')


def make_fake_nvpmodel(bin_dir, conf_path, cpu_root=None, initial_mode=0):
    # type: (str, str, Optional[str], int) -> str
    """Copy the fake ``nvpmodel`` (fake_nvpmodel.py) into bin_dir as an executable; returns its path.

    -q prints the mode like the real tool; -m N records N and, when cpu_root is given, applies the mode's
    CPU_ONLINE and CPU MIN/MAX_FREQ lines to that fake cpufreq tree (-1 -> cpuinfo bound). Its behaviour
    is set by set_fake_nvpmodel_behaviour(); its calls are returned by fake_nvpmodel_calls().
    """
    if not os.path.isdir(bin_dir):
        os.makedirs(bin_dir)
    script = os.path.join(bin_dir, 'nvpmodel')
    with open(FAKE_NVPMODEL_PROGRAM) as handle:
        program = handle.read().split('\n', 1)[1]  # the body, under this interpreter's #! line
    with open(script, 'w') as handle:
        handle.write('#!%s\n%s' % (sys.executable, program))
    os.chmod(script, os.stat(script).st_mode | stat.S_IXUSR | stat.S_IXGRP | stat.S_IXOTH)
    with open(script + '.json', 'w') as handle:
        json.dump({'conf': os.path.abspath(conf_path), 'cpu_root': os.path.abspath(cpu_root) if cpu_root else None},
                  handle)
    _write(script + '.mode', initial_mode)
    set_fake_nvpmodel_behaviour(script, 'ok')
    return script


def set_fake_nvpmodel_behaviour(script, behaviour):
    # type: (str, str) -> None
    """'ok'; 'nvpm_error' (-m prints NVPM ERROR, exits 0); 'fail' (exit 1); 'hang' (sleeps 60 s);
    'garbage' (-q prints something unparsable)."""
    if behaviour not in FAKE_NVPMODEL_BEHAVIOURS:
        raise ValueError('behaviour %r: one of %s' % (behaviour, ', '.join(FAKE_NVPMODEL_BEHAVIOURS)))
    _write(script + '.behaviour', behaviour)


def fake_nvpmodel_mode(script):
    # type: (str) -> int
    return int(_read(script + '.mode'))


def fake_nvpmodel_calls(script):
    # type: (str) -> List[List[str]]
    """The argument lists the fake was called with, oldest first."""
    if not os.path.exists(script + '.log'):
        return []
    with open(script + '.log') as handle:
        return [line.split() for line in handle.read().splitlines()]


# ====================================================================== INA3221, JetPack 4 iio (ina3221x)
def _next_index(pattern):
    # type: (str) -> int
    return len(glob.glob(pattern))


def _group_rails(rails_w, devices):
    # type: (Sequence[Tuple[str, float]], Sequence[str]) -> List[Tuple[str, List[Tuple[str, float]]]]
    rails = list(rails_w)
    if len(rails) > 3 * len(devices):
        raise ValueError('%d rails do not fit on %d three-channel devices' % (len(rails), len(devices)))
    return [(device, rails[3 * i:3 * i + 3]) for i, device in enumerate(devices) if rails[3 * i:3 * i + 3]]


def _as_items(rails_w):
    # type: (RailsW) -> List[Tuple[str, float]]
    return list(rails_w.items()) if isinstance(rails_w, dict) else list(rails_w)


def make_ina3221_iio_tree(sysfs_root, rails_w=XAVIER_RAILS_W, voltage_v=5.0, devices=XAVIER_INA3221_DEVICES,
                          with_power_files=True):
    # type: (str, RailsW, float, Sequence[str], bool) -> str
    """JetPack 4 ina3221x iio tree: <driver>/<dev>/iio:deviceK/{rail_name_N, in_*N_input}; returns <driver>.

    rails_w (name -> W, in order; a dict or (name, W) pairs) fill three channels per device.
    with_power_files=False leaves out in_powerN_input (readers must fall back to V x I).
    """
    driver = os.path.join(sysfs_root, 'bus', 'i2c', 'drivers', 'ina3221x')
    for device, rails in _group_rails(_as_items(rails_w), devices):
        iio_dir = os.path.join(driver, device, 'iio:device%d' % _next_index(os.path.join(driver, '*', 'iio:device*')))
        _write(os.path.join(iio_dir, 'name'), 'ina3221x')
        for channel, (name, power_w) in enumerate(rails):
            _write(os.path.join(iio_dir, 'rail_name_%d' % channel), name)
            _write_iio_channel(iio_dir, channel, power_w, voltage_v, with_power_files)
    return driver


def _write_iio_channel(iio_dir, channel, power_w, voltage_v, with_power_file):
    # type: (str, int, float, float, bool) -> None
    _write(os.path.join(iio_dir, 'in_voltage%d_input' % channel), int(round(voltage_v * 1e3)))
    _write(os.path.join(iio_dir, 'in_current%d_input' % channel), int(round(power_w / voltage_v * 1e3)))
    if with_power_file:
        _write(os.path.join(iio_dir, 'in_power%d_input' % channel), int(round(power_w * 1e3)))


def _iio_channels(driver):
    # type: (str) -> Dict[str, Tuple[str, int]]
    channels = {}
    for path in glob.glob(os.path.join(driver, '*', 'iio:device*', 'rail_name_*')):
        channels[_read(path)] = (os.path.dirname(path), int(path.rsplit('_', 1)[1]))
    return channels


def set_ina3221_iio_rails(sysfs_root, rails_w, voltage_v=5.0):
    # type: (str, Dict[str, float], float) -> None
    """New readings for named rails of a make_ina3221_iio_tree() tree (KeyError for an unknown rail)."""
    driver = os.path.join(sysfs_root, 'bus', 'i2c', 'drivers', 'ina3221x')
    channels = _iio_channels(driver)
    for name, power_w in rails_w.items():
        iio_dir, channel = channels[name]
        has_power = os.path.exists(os.path.join(iio_dir, 'in_power%d_input' % channel))
        _write_iio_channel(iio_dir, channel, power_w, voltage_v, has_power)


# ====================================================================== INA3221, JetPack 5 hwmon (ina3221)
def _hwmon_dir(sysfs_root, driver_name, device):
    # type: (str, str, str) -> str
    driver = os.path.join(sysfs_root, 'bus', 'i2c', 'drivers', driver_name)
    existing = glob.glob(os.path.join(driver, device, 'hwmon', 'hwmon*'))
    if existing:
        return existing[0]
    index = _next_index(os.path.join(sysfs_root, 'bus', 'i2c', 'drivers', '*', '*', 'hwmon', 'hwmon*'))
    return os.path.join(driver, device, 'hwmon', 'hwmon%d' % index)


# JetPack 5/6 boards' INA3221 channels (hwmon labels, in channel order per device). Source: NVIDIA Jetson
# Linux Developer Guide, Platform Power and Performance (r35/r36), "Power monitoring" of each module:
# Xavier NX and Orin NX/Nano have one INA3221 at 0x40 (VDD_IN = the module's input, VDD_CPU_GPU_CV,
# VDD_SOC); the AGX Orin has two, 0x40 (VDD_GPU_SOC, VDD_CPU_CV, VIN_SYS_5V0) and 0x41 (NC,
# VDDQ_VDD2_1V8AO, NC), and no VDD_IN. The powers are plausible, not measured.
XAVIER_NX_RAILS_W = (('VDD_IN', 6.4), ('VDD_CPU_GPU_CV', 2.2), ('VDD_SOC', 1.3))
ORIN_NX_RAILS_W = (('VDD_IN', 8.8), ('VDD_CPU_GPU_CV', 3.1), ('VDD_SOC', 2.0))
ORIN_NX_INA3221_DEVICES = ('1-0040',)
AGX_ORIN_RAILS_W = (('VDD_GPU_SOC', 4.8), ('VDD_CPU_CV', 2.6), ('VIN_SYS_5V0', 3.9),
                    ('NC', 0.0), ('VDDQ_VDD2_1V8AO', 0.9), ('NC', 0.0))
AGX_ORIN_INA3221_DEVICES = ('1-0040', '1-0041')
HWMON_SHUNT_OHM = 0.005
# in7_label as the mainline driver names the shunt-voltage sum (Documentation/hwmon/ina3221.rst: in7_input
# "Sum of shunt voltage(uV) channels", in7_label its label; curr4_input the sum of the currents).
HWMON_SUM_LABEL = 'sum of shunt voltages'


def make_ina3221_hwmon_tree(sysfs_root, rails_w=XAVIER_RAILS_W, voltage_v=5.0, devices=XAVIER_INA3221_DEVICES):
    # type: (str, RailsW, float, Sequence[str]) -> str
    """JetPack 5/6 mainline ina3221 tree: <driver>/<dev>/hwmon/hwmonK/{inN_label, inN_input, currN_input}.

    Laid out as Documentation/hwmon/ina3221.rst lists it: channels 1..3 (inN_label, inN_enable, inN_input
    [mV], currN_input [mA]), in4..6_input the shunt voltages [uV] (no label), in7_label/in7_input the sum
    of the shunt voltages [uV] and curr4_input the sum of the currents [mA] (no curr7_input).
    Returns <driver> (sysfs_root/bus/i2c/drivers/ina3221).
    """
    for device, rails in _group_rails(_as_items(rails_w), devices):
        hwmon = _hwmon_dir(sysfs_root, 'ina3221', device)
        _write(os.path.join(hwmon, 'name'), 'ina3221')
        for channel, (name, power_w) in enumerate(rails, start=1):
            _write(os.path.join(hwmon, 'in%d_label' % channel), name)
            _write(os.path.join(hwmon, 'in%d_enable' % channel), 1)
            _write_hwmon_channel(hwmon, channel, power_w, voltage_v)
        _write(os.path.join(hwmon, 'in7_label'), HWMON_SUM_LABEL)
        _write_hwmon_sums(hwmon)
    return os.path.join(sysfs_root, 'bus', 'i2c', 'drivers', 'ina3221')


def _write_hwmon_channel(hwmon, channel, power_w, voltage_v):
    # type: (str, int, float, float) -> None
    current_a = power_w / voltage_v
    _write(os.path.join(hwmon, 'in%d_input' % channel), int(round(voltage_v * 1e3)))
    _write(os.path.join(hwmon, 'curr%d_input' % channel), int(round(current_a * 1e3)))
    _write(os.path.join(hwmon, 'in%d_input' % (channel + 3)), int(round(current_a * HWMON_SHUNT_OHM * 1e6)))  # uV


def _write_hwmon_sums(hwmon):
    # type: (str) -> None
    def number(name):
        path = os.path.join(hwmon, name)
        return int(_read(path)) if os.path.exists(path) else 0
    _write(os.path.join(hwmon, 'in7_input'), sum(number('in%d_input' % channel) for channel in (4, 5, 6)))
    _write(os.path.join(hwmon, 'curr4_input'), sum(number('curr%d_input' % channel) for channel in (1, 2, 3)))


def set_ina3221_hwmon_rails(sysfs_root, rails_w, voltage_v=5.0):
    # type: (str, Dict[str, float], float) -> None
    """New readings for named rails of a make_ina3221_hwmon_tree() tree (KeyError for an unknown rail)."""
    labels = {}
    pattern = os.path.join(sysfs_root, 'bus', 'i2c', 'drivers', 'ina3221', '*', 'hwmon', 'hwmon*', 'in*_label')
    for path in glob.glob(pattern):
        labels[_read(path)] = (os.path.dirname(path), int(os.path.basename(path)[2:-len('_label')]))
    for name, power_w in rails_w.items():
        hwmon, channel = labels[name]
        _write_hwmon_channel(hwmon, channel, power_w, voltage_v)
        _write_hwmon_sums(hwmon)


# ====================================================================== INA260, hwmon (ina2xx) and SMBus
def make_ina260_hwmon_tree(sysfs_root, power_w=6.0, voltage_v=12.0, device='1-0045', with_power_file=True,
                           chip='ina260'):
    # type: (str, float, float, str, bool, str) -> str
    """ina2xx hwmon tree for an INA260: name, in1_input (mV), curr1_input (mA, signed), power1_input (uW,
    |I| x V as the chip's power register). Layout: Documentation/hwmon/ina2xx.rst. chip: the hwmon name
    (the driver also serves ina219, ina226, ina230 ...). A negative power_w is regeneration.

    Returns <driver> (sysfs_root/bus/i2c/drivers/ina2xx).
    """
    hwmon = _hwmon_dir(sysfs_root, 'ina2xx', device)
    _write(os.path.join(hwmon, 'name'), chip)
    set_ina260_hwmon(sysfs_root, power_w, voltage_v, device, with_power_file)
    return os.path.join(sysfs_root, 'bus', 'i2c', 'drivers', 'ina2xx')


def set_ina260_hwmon(sysfs_root, power_w, voltage_v=12.0, device='1-0045', with_power_file=None):
    # type: (str, float, float, str, Optional[bool]) -> None
    """New reading for a make_ina260_hwmon_tree() device (the power file is kept iff it exists)."""
    hwmon = _hwmon_dir(sysfs_root, 'ina2xx', device)
    power_path = os.path.join(hwmon, 'power1_input')
    if with_power_file is None:
        with_power_file = os.path.exists(power_path)
    _write(os.path.join(hwmon, 'in1_input'), int(round(voltage_v * 1e3)))
    _write(os.path.join(hwmon, 'curr1_input'), int(round(power_w / voltage_v * 1e3)))
    if with_power_file:
        _write(power_path, int(round(abs(power_w) * 1e6)))


INA260_MANUFACTURER_ID = 0x5449
INA260_DIE_ID = 0x2270


class FakeIna260Bus(object):
    """An SMBus stand-in holding one INA260: read_word_data() answers like smbus2 (little-endian words).

    Use as Ina260I2c(smbus_factory=lambda bus: fake). fail_reads(n) makes the next n reads raise
    OSError(EREMOTEIO), fail_reads(-1) all of them; reading another address raises ENXIO.
    """

    def __init__(self, address=0x40, voltage_v=12.0, current_a=0.5, power_w=None,
                 manufacturer_id=INA260_MANUFACTURER_ID, die_id=INA260_DIE_ID):
        # type: (int, float, float, Optional[float], int, int) -> None
        self.address = address
        self.registers = {0x00: 0x6127, 0xFE: manufacturer_id, 0xFF: die_id}  # type: Dict[int, int]
        self.reads = 0
        self.writes = []  # type: List[Tuple[int, int]]
        self.closed = False
        self._failures_left = 0
        self.set_measurement(voltage_v, current_a, power_w)

    def set_measurement(self, voltage_v, current_a, power_w=None):
        # type: (float, float, Optional[float]) -> None
        """Load the registers for a bus voltage [V] and current [A]; power defaults to |I| x V like the chip."""
        power_w = abs(current_a) * voltage_v if power_w is None else power_w
        self.registers[0x01] = int(round(current_a / 0.00125)) & 0xFFFF
        self.registers[0x02] = int(round(voltage_v / 0.00125)) & 0xFFFF
        self.registers[0x03] = int(round(power_w / 0.010)) & 0xFFFF

    def fail_reads(self, count=1):
        # type: (int) -> None
        self._failures_left = count

    def read_word_data(self, address, register):
        # type: (int, int) -> int
        if self.closed:
            raise OSError(errno.EBADF, 'bus closed')
        if address != self.address:
            raise OSError(errno.ENXIO, 'No such device or address')
        if self._failures_left:
            self._failures_left -= 1 if self._failures_left > 0 else 0
            raise OSError(errno.EREMOTEIO, 'Remote I/O error')
        if register not in self.registers:
            raise OSError(errno.EIO, 'Input/output error')
        self.reads += 1
        value = self.registers[register]
        return ((value & 0xFF) << 8) | (value >> 8)   # the chip sends MSB first; SMBus words are LSB first

    def write_word_data(self, address, register, word):
        # type: (int, int, int) -> None
        """Like smbus2: word LSB first. Only the configuration register 0x00 is writable."""
        if self.closed:
            raise OSError(errno.EBADF, 'bus closed')
        if address != self.address:
            raise OSError(errno.ENXIO, 'No such device or address')
        if register != 0x00:
            raise OSError(errno.EIO, 'Input/output error')
        self.registers[0x00] = ((word & 0xFF) << 8) | ((word >> 8) & 0xFF)
        self.writes.append((register, self.registers[0x00]))

    def close(self):
        # type: () -> None
        self.closed = True
