"""Power rail readers: INA3221 (Jetson on-module rails) and INA260 (the robot's own sensor), in watts.

Every reader has ``rail_names()``, ``read_rails() -> {rail name: W}`` (raises on the first bad rail),
``read_each() -> ({rail name: W}, [InaReadError])`` (keeps the good rails) and ``close()``:

* Ina3221Iio   JetPack 4, NVIDIA iio driver ina3221x: <root>/<dev>/iio:deviceK/ rail_name_N with
               in_powerN_input [mW] (else in_voltageN_input [mV] x in_currentN_input [mA]).
* Ina3221Hwmon JetPack 5/6, mainline ina3221: <root>/<dev>/hwmon/hwmonK/ inN_label, inN_input [mV],
               currN_input [mA]; no power file, so P = V x I. in7 (sum of shunt voltages), labels
               without a currN_input and NC (unconnected) labels are not rails.
* Ina260Hwmon  mainline ina2xx hwmon, devices whose hwmon name is ina260 (INA219/226/230 share the
               driver): power1_input [uW] signed by curr1_input [mA] (else in1_input [mV] x curr1_input).
* Ina260I2c    user-space SMBus: current 0x01 (signed, 1.25 mA/LSB), bus voltage 0x02 (1.25 mV/LSB),
               power 0x03 (10 mW/LSB); identity 0xFE = 0x5449 and 0xFF >> 4 = 0x227 checked at open;
               the configuration register 0x00 set to average over about one polling period.

The INA260's power register (and power1_input) is |I| x V: regenerative braking, current flowing back
into the battery, would read as consumption. Both INA260 readers compute the signed I x V instead: the
rail (MOTORS) is what is drawn, max(0, I x V); what flows back is counted per rail (regeneration(),
a Regeneration) and, with regeneration_rail=True, published as its own rail <rail>_REGEN [W >= 0],
which rail_sets never sums into the power.

The INA260 sits on the robot's motor supply: its rail is called MOTORS (INA260_RAIL_NAME), as the
simulated AGR and config/rails_*.yaml call it; every INA260 reader takes rail_name to call it otherwise.

MultiRailReader combines readers and selects rails by name (case-insensitive); discover_rail_readers()
finds what a sysfs tree has, and open_rail_reader() does both. A bad read (missing file, garbage,
I2C OSError) raises InaReadError naming the file or register; setup problems raise InaDeviceError.
"""
import glob
import logging
import os
import re
from typing import Any, Callable, Dict, Iterable, List, Optional, Sequence, Tuple, Union

from . import _sysfs

LOG = logging.getLogger(__name__)

INA3221_IIO_ROOT = '/sys/bus/i2c/drivers/ina3221x'
INA3221_HWMON_ROOT = '/sys/bus/i2c/drivers/ina3221'
INA2XX_HWMON_ROOT = '/sys/bus/i2c/drivers/ina2xx'
INA3221_SUM_CHANNEL = 7   # hwmon in7_label/in7_input: the sum of the three shunt voltages
# What the INA260 measures, not the chip's part number: the name pecc_node's rails YAML, the simulated
# AGR (pecc_ros1.sim.compute.MOTOR_RAIL) and the profile's power all use for the motor supply.
INA260_RAIL_NAME = 'MOTORS'

INA260_REG_CONFIG = 0x00
INA260_REG_CURRENT = 0x01
INA260_REG_BUS_VOLTAGE = 0x02
INA260_REG_POWER = 0x03
INA260_REG_MANUFACTURER_ID = 0xFE
INA260_REG_DIE_ID = 0xFF
INA260_MANUFACTURER_ID = 0x5449   # 'TI'
INA260_DIE_ID_UPPER12 = 0x227
# Datasheet LSBs 1.25 mA, 1.25 mV, 10 mW, kept as divisors so that readings come out exact.
INA260_LSB_PER_A = 800.0
INA260_LSB_PER_V = 800.0
INA260_LSB_PER_W = 100.0
REGENERATION_SUFFIX = '_REGEN'
# Configuration register 0x00 (INA260 datasheet, 7.6.1): bits 14-12 fixed 110, AVG bits 11-9, VBUSCT
# 8-6, ISHCT 5-3, MODE 2-0 (111 = shunt and bus, continuous). Power-on value 0x6127: 1 average, 1.1 ms.
INA260_AVERAGES = (1, 4, 16, 64, 128, 256, 512, 1024)
INA260_CONVERSION_TIMES_S = (140e-6, 204e-6, 332e-6, 588e-6, 1.1e-3, 2.116e-3, 4.156e-3, 8.244e-3)
INA260_CONFIG_FIXED = 0x6000
INA260_MODE_CONTINUOUS = 0x7
DEFAULT_POLL_PERIOD_S = 0.02   # ina_publisher's default 50 Hz
_REGISTER_NAMES = {0x00: 'configuration', 0x01: 'current', 0x02: 'bus voltage', 0x03: 'power',
                   0xFE: 'manufacturer id', 0xFF: 'die id'}
# bus number -> an SMBus: smbus2.SMBus (untyped) or a test's fake, so Any.
SmbusFactory = Callable[[int], Any]


class InaError(Exception):
    """Base of the power sensor errors."""


class InaReadError(InaError):
    """One reading failed (missing file, non-numeric content, I2C error); the message names the file/register."""


IneReadError = InaReadError  # the spelling used in the project's task notes


class InaDeviceError(InaError):
    """Setup failed: no sensor found, wrong chip identity, unknown rail name, bus cannot be opened."""


# ====================================================================== rails read from sysfs files
def _read_number(path):
    # type: (str) -> float
    try:
        text = _sysfs.read_text(path)
    except (OSError, UnicodeDecodeError) as error:
        reason = _sysfs.describe_os_error(error) if isinstance(error, OSError) else str(error)
        raise InaReadError('%s: cannot read: %s' % (path, reason))
    try:
        return float(int(text))
    except ValueError:
        raise InaReadError('%s: expected an integer reading, read %r' % (path, text))


class Regeneration(object):
    """What one rail's signed readings said about power flowing back (regenerative braking)."""

    __slots__ = ('samples', 'regenerating_samples', 'last_w', 'peak_w')

    def __init__(self):
        # type: () -> None
        self.samples = 0
        self.regenerating_samples = 0
        self.last_w = 0.0   # the latest reading's power flowing back [W >= 0]
        self.peak_w = 0.0

    def note(self, signed_w):
        # type: (float) -> float
        """Count a signed reading [W]; returns the power drawn, max(0, signed_w)."""
        self.samples += 1
        self.last_w = max(0.0, -signed_w)
        if self.last_w > 0.0:
            self.regenerating_samples += 1
            self.peak_w = max(self.peak_w, self.last_w)
        return max(0.0, signed_w)

    def __repr__(self):
        return 'Regeneration(%d of %d samples, last %.3f W, peak %.3f W)' % (
            self.regenerating_samples, self.samples, self.last_w, self.peak_w)


class SysfsRail(object):
    """One rail: a power file, or a voltage file x a current file, divided by its units per watt -> W.

    Dividing (1900 / 1000) rather than scaling (1900 * 1e-3) keeps readings exact to the last digit.
    signed: the current may be negative (INA260: regeneration); read_w() gives the power drawn and
    self.regeneration counts what flowed back.
    """

    __slots__ = ('name', 'power_path', 'power_units_per_w', 'voltage_path', 'current_path', 'vi_units_per_w',
                 'regeneration')

    def __init__(self, name, power_path=None, power_units_per_w=1.0, voltage_path=None, current_path=None,
                 vi_units_per_w=1.0, signed=False):
        # type: (str, Optional[str], float, Optional[str], Optional[str], float, bool) -> None
        if power_path is None and (voltage_path is None or current_path is None):
            raise ValueError('rail %s needs a power file or a voltage and a current file' % name)
        self.name = name
        self.power_path = power_path
        self.power_units_per_w = power_units_per_w
        self.voltage_path = voltage_path
        self.current_path = current_path
        self.vi_units_per_w = vi_units_per_w
        self.regeneration = Regeneration() if signed else None  # type: Optional[Regeneration]

    def read_w(self):
        # type: () -> float
        if self.regeneration is not None:
            return self.regeneration.note(self.read_signed_w())
        if self.power_path is not None:
            return _read_number(self.power_path) / self.power_units_per_w
        return self._read_vi_w()

    def read_signed_w(self):
        # type: () -> float
        """I x V with the current's sign: the power file (|I| x V, the chip's own average) signed by the
        current, else voltage x current."""
        if self.power_path is not None and self.current_path is not None:
            power_w = _read_number(self.power_path) / self.power_units_per_w
            return -power_w if _read_number(self.current_path) < 0 else power_w
        return self._read_vi_w()

    def _read_vi_w(self):
        # type: () -> float
        """Voltage x current [W]; a rail without both files (only a power file) cannot give it."""
        if self.voltage_path is None or self.current_path is None:
            raise InaReadError('rail %s: no voltage and current files to sign its power by' % self.name)
        return _read_number(self.voltage_path) * _read_number(self.current_path) / self.vi_units_per_w

    def __repr__(self):
        return 'SysfsRail(%r, %r)' % (self.name, self.power_path or (self.voltage_path, self.current_path))


def _unique_name(name, device, taken):
    # type: (str, str, Iterable[str]) -> str
    """Two chips may label a channel alike: the later one gets its I2C device appended (CPU_1_0041)."""
    lowered = set(n.lower() for n in taken)
    if name.lower() not in lowered:
        return name
    return '%s_%s' % (name, device.replace('-', '_'))


def _channel_number(path, prefix, suffix):
    # type: (str, str, str) -> Optional[int]
    base = os.path.basename(path)
    middle = base[len(prefix):len(base) - len(suffix)]
    return int(middle) if base.startswith(prefix) and base.endswith(suffix) and middle.isdigit() else None


def _device_of(path, levels_up):
    # type: (str, int) -> str
    for _ in range(levels_up):
        path = os.path.dirname(path)
    return os.path.basename(path)


def _select(rails, include, source):
    # type: (List[SysfsRail], Optional[Sequence[str]], str) -> List[SysfsRail]
    if not include:
        return rails
    by_lower = {rail.name.lower(): rail for rail in rails}
    missing = [name for name in include if name.lower() not in by_lower]
    if missing:
        raise InaDeviceError('%s: no rail named %s (rails: %s)' % (
            source, ', '.join(missing), ', '.join(rail.name for rail in rails) or 'none'))
    wanted = set(name.lower() for name in include)
    return [rail for rail in rails if rail.name.lower() in wanted]


class SysfsRailReader(object):
    """Reads a list of SysfsRail; the driver-specific subclasses only discover them."""

    def __init__(self, rails, source, include=None):
        # type: (List[SysfsRail], str, Optional[Sequence[str]]) -> None
        if not rails:
            raise InaDeviceError('%s: no power rail found' % source)
        self.source = source
        self.rails = _select(rails, include, source)

    def __repr__(self):
        return '%s(%r, rails=%s)' % (type(self).__name__, self.source, self.rail_names())

    def rail_names(self):
        # type: () -> List[str]
        return [rail.name for rail in self.rails]

    def read_rails(self):
        # type: () -> Dict[str, float]
        """{rail name: power [W]}; InaReadError on the first rail that cannot be read."""
        return {rail.name: rail.read_w() for rail in self.rails}

    def read_each(self):
        # type: () -> Tuple[Dict[str, float], List[InaReadError]]
        """(the rails that could be read [W], the errors of the others): one bad channel spares the rest."""
        values = {}  # type: Dict[str, float]
        errors = []  # type: List[InaReadError]
        for rail in self.rails:
            try:
                values[rail.name] = rail.read_w()
            except InaReadError as error:
                errors.append(error)
        return values, errors

    def keep_only(self, names_lower):
        # type: (Iterable[str]) -> None
        wanted = set(names_lower)
        self.rails = [rail for rail in self.rails if rail.name.lower() in wanted]

    def close(self):
        # type: () -> None
        pass


def _require_dir(root, driver):
    # type: (str, str) -> None
    if not os.path.isdir(root):
        raise InaDeviceError('%s: no %s driver directory (driver not loaded?)' % (root, driver))


class Ina3221Iio(SysfsRailReader):
    """INA3221 through NVIDIA's ina3221x iio driver (JetPack 4); every iio:device* under root."""

    def __init__(self, root=INA3221_IIO_ROOT, rails=None):
        # type: (str, Optional[Sequence[str]]) -> None
        _require_dir(root, 'ina3221x')
        found = []  # type: List[SysfsRail]
        for iio_dir in sorted(glob.glob(os.path.join(root, '*', 'iio:device*'))):
            device = _device_of(iio_dir, 1)
            for name_path in sorted(glob.glob(os.path.join(iio_dir, 'rail_name_*')),
                                    key=lambda p: _channel_number(p, 'rail_name_', '') or 0):
                channel = _channel_number(name_path, 'rail_name_', '')
                if channel is None:
                    continue
                found.append(self._rail(iio_dir, channel, name_path, device, [r.name for r in found]))
        super(Ina3221Iio, self).__init__(found, root, rails)

    @staticmethod
    def _rail(iio_dir, channel, name_path, device, taken):
        # type: (str, int, str, str, List[str]) -> SysfsRail
        try:
            label = _sysfs.read_text(name_path)
        except OSError as error:
            raise InaDeviceError('%s: cannot read: %s' % (name_path, _sysfs.describe_os_error(error)))
        name = _unique_name(label or 'rail%d' % channel, device, taken)
        power_path = os.path.join(iio_dir, 'in_power%d_input' % channel)
        if os.path.exists(power_path):
            return SysfsRail(name, power_path=power_path, power_units_per_w=1e3)  # mW
        return SysfsRail(name, voltage_path=os.path.join(iio_dir, 'in_voltage%d_input' % channel),
                         current_path=os.path.join(iio_dir, 'in_current%d_input' % channel),
                         vi_units_per_w=1e6)  # mV x mA


class Ina3221Hwmon(SysfsRailReader):
    """INA3221 through the mainline hwmon driver (JetPack 5): labelled, enabled channels, P = V x I."""

    def __init__(self, root=INA3221_HWMON_ROOT, rails=None):
        # type: (str, Optional[Sequence[str]]) -> None
        _require_dir(root, 'ina3221')
        found = []  # type: List[SysfsRail]
        for hwmon in sorted(glob.glob(os.path.join(root, '*', 'hwmon', 'hwmon*'))):
            device = _device_of(hwmon, 2)
            labels = glob.glob(os.path.join(hwmon, 'in*_label'))
            for label_path in sorted(labels, key=lambda p: _channel_number(p, 'in', '_label') or 0):
                channel = _channel_number(label_path, 'in', '_label')
                if channel is None or not self._enabled(hwmon, channel):
                    continue
                try:
                    label = _sysfs.read_text(label_path)
                except OSError as error:
                    raise InaDeviceError('%s: cannot read: %s' % (label_path, _sysfs.describe_os_error(error)))
                skip = self._not_a_rail(hwmon, channel, label)
                if skip:
                    LOG.info('power rails: %s (%r) skipped: %s', label_path, label, skip)
                    continue
                found.append(SysfsRail(_unique_name(label, device, [r.name for r in found]),
                                       voltage_path=os.path.join(hwmon, 'in%d_input' % channel),
                                       current_path=os.path.join(hwmon, 'curr%d_input' % channel),
                                       vi_units_per_w=1e6))  # mV x mA
        super(Ina3221Hwmon, self).__init__(found, root, rails)

    @staticmethod
    def _not_a_rail(hwmon, channel, label):
        # type: (str, int, str) -> str
        """Why a labelled channel is no rail ('' if it is one): in7 is the sum of the shunt voltages [uV]
        (Documentation/hwmon/ina3221.rst), a channel without currN_input has no current, and NVIDIA
        labels unconnected channels NC (jetson_stats jtop/core/power.py skips the same three)."""
        if channel == INA3221_SUM_CHANNEL:
            return 'the sum of the shunt voltages, not a rail'
        if not os.path.exists(os.path.join(hwmon, 'curr%d_input' % channel)):
            return 'no curr%d_input' % channel
        if 'NC' in re.split(r'[^A-Z0-9]+', label.upper()):
            return 'not connected'
        return ''

    @staticmethod
    def _enabled(hwmon, channel):
        # type: (str, int) -> bool
        enable_path = os.path.join(hwmon, 'in%d_enable' % channel)
        if not os.path.exists(enable_path):
            return True
        try:
            return _sysfs.read_text(enable_path) != '0'
        except OSError:
            return True


def _hwmon_chip(hwmon):
    # type: (str) -> str
    try:
        return _sysfs.read_text(os.path.join(hwmon, 'name'))
    except OSError:
        return ''


class _RegenerationRails(object):
    """Mixin of the INA260 readers: rail_names/read_each with the optional <rail>_REGEN rails."""

    regeneration_rail = False

    def _base_rail_names(self):
        # type: () -> List[str]
        raise NotImplementedError

    def _base_read_each(self):
        # type: () -> Tuple[Dict[str, float], List[InaReadError]]
        raise NotImplementedError

    def regeneration(self):
        # type: () -> Dict[str, Regeneration]
        raise NotImplementedError

    def rail_names(self):
        # type: () -> List[str]
        names = self._base_rail_names()
        return names + [name + REGENERATION_SUFFIX for name in names] if self.regeneration_rail else names

    def read_each(self):
        # type: () -> Tuple[Dict[str, float], List[InaReadError]]
        values, errors = self._base_read_each()
        if self.regeneration_rail:
            for name, state in self.regeneration().items():
                if name in values:
                    values[name + REGENERATION_SUFFIX] = state.last_w
        return values, errors

    def read_rails(self):
        # type: () -> Dict[str, float]
        values, errors = self.read_each()
        if errors:
            raise errors[0]
        return values


def _without_regeneration(names):
    # type: (Optional[Sequence[str]]) -> Tuple[Optional[List[str]], bool]
    """(names without the <rail>_REGEN ones, whether any was asked for)."""
    if not names:
        return None, False
    base = [name for name in names if not name.upper().endswith(REGENERATION_SUFFIX)]
    return base, len(base) != len(names)


class Ina260Hwmon(_RegenerationRails, SysfsRailReader):
    """INA260 through the mainline ina2xx hwmon driver; one rail per device whose hwmon name is ina260.

    The driver also serves INA219/226/230 (other units, other registers): those are skipped and logged.
    P = power1_input [uW, |I| x V] with the sign of curr1_input [mA] (else in1_input [mV] x curr1_input):
    power1_input alone reads regeneration as consumption. The rail is called
    rail_name (default MOTORS); with several INA260 each gets its I2C device appended. device (e.g.
    '1-0045') restricts the search to one device. regeneration_rail: publish <rail>_REGEN as well.
    """

    def __init__(self, root=INA2XX_HWMON_ROOT, rails=None, rail_name=INA260_RAIL_NAME, device=None,
                 regeneration_rail=False):
        # type: (str, Optional[Sequence[str]], str, Optional[str], bool) -> None
        _require_dir(root, 'ina2xx')
        hwmons = sorted(glob.glob(os.path.join(root, device or '*', 'hwmon', 'hwmon*')))
        chips = [(hwmon, _hwmon_chip(hwmon)) for hwmon in hwmons]
        others = ['%s (%s)' % (_device_of(hwmon, 2), chip or 'no name') for hwmon, chip in chips if chip != 'ina260']
        if others:
            LOG.info('power rails: %s: not an INA260, skipped: %s', root, ', '.join(others))
        hwmons = [hwmon for hwmon, chip in chips if chip == 'ina260']
        if not hwmons and others:
            raise InaDeviceError('%s: no INA260 (the ina2xx driver serves %s)' % (root, ', '.join(others)))
        found = []  # type: List[SysfsRail]
        for hwmon in hwmons:
            dev = _device_of(hwmon, 2)
            name = rail_name if len(hwmons) == 1 else '%s_%s' % (rail_name, dev.replace('-', '_'))
            power_path = os.path.join(hwmon, 'power1_input')
            found.append(SysfsRail(name, power_path=power_path if os.path.exists(power_path) else None,
                                   power_units_per_w=1e6, voltage_path=os.path.join(hwmon, 'in1_input'),
                                   current_path=os.path.join(hwmon, 'curr1_input'), vi_units_per_w=1e6,
                                   signed=True))  # uW signed by curr1_input; else mV x mA
        base, asked = _without_regeneration(rails)
        self.regeneration_rail = bool(regeneration_rail or asked)
        super(Ina260Hwmon, self).__init__(found, root, base)

    def _base_rail_names(self):
        # type: () -> List[str]
        return [rail.name for rail in self.rails]

    def _base_read_each(self):
        # type: () -> Tuple[Dict[str, float], List[InaReadError]]
        return SysfsRailReader.read_each(self)

    def regeneration(self):
        # type: () -> Dict[str, Regeneration]
        """{rail: what its signed readings said flowed back}."""
        return {rail.name: rail.regeneration for rail in self.rails if rail.regeneration is not None}

    def keep_only(self, names_lower):
        # type: (Iterable[str]) -> None
        wanted = set(names_lower)
        self.regeneration_rail = self.regeneration_rail and any(
            (rail.name + REGENERATION_SUFFIX).lower() in wanted for rail in self.rails)
        self.rails = [rail for rail in self.rails if rail.name.lower() in wanted or
                      (rail.name + REGENERATION_SUFFIX).lower() in wanted]


# ====================================================================== INA260 over SMBus
def _default_smbus_factory(bus):
    # type: (int) -> Any
    try:
        import smbus2  # lazily: only robots reading an INA260 from user space need it
    except ImportError:
        raise InaDeviceError('smbus2 is not installed (pip install smbus2 / apt install python3-smbus2)')
    return smbus2.SMBus(bus)


def _to_signed16(value):
    # type: (int) -> int
    return value - 0x10000 if value & 0x8000 else value


def ina260_averaging(period_s):
    # type: (float) -> Tuple[int, float]
    """(averages, conversion time [s]) whose averaging window, averages x 2 conversions, is the longest
    that fits in period_s (ties: more averages), so a read every period_s returns the mean of that period."""
    best = (INA260_AVERAGES[0], INA260_CONVERSION_TIMES_S[0])
    best_key = (0.0, 0)
    for averages in INA260_AVERAGES:
        for conversion_s in INA260_CONVERSION_TIMES_S:
            window_s = averages * 2 * conversion_s
            if window_s <= period_s and (window_s, averages) > best_key:
                best, best_key = (averages, conversion_s), (window_s, averages)
    return best


def ina260_config_word(averages, conversion_s):
    # type: (int, float) -> int
    """The configuration register value: averages, one conversion time for bus and shunt, continuous."""
    avg_bits = INA260_AVERAGES.index(averages)
    ct_bits = INA260_CONVERSION_TIMES_S.index(conversion_s)
    return INA260_CONFIG_FIXED | (avg_bits << 9) | (ct_bits << 6) | (ct_bits << 3) | INA260_MODE_CONTINUOUS


class Ina260I2c(_RegenerationRails):
    """An INA260 read over /dev/i2c-<bus> with smbus2 (or smbus_factory(bus) -> an object with
    read_word_data(address, register), write_word_data(address, register, word) and close()).

    Opens and checks the chip identity at construction, then sets the configuration register so the
    chip averages over about poll_period_s (ina260_averaging; configure=False leaves it as found). The
    rail is the signed current x bus voltage, max(0, .); regeneration() counts what flowed back.
    """

    def __init__(self, bus=1, address=0x40, smbus_factory=None, rail_name=INA260_RAIL_NAME, rails=None,
                 poll_period_s=DEFAULT_POLL_PERIOD_S, configure=True, regeneration_rail=False):
        # type: (int, int, Optional[SmbusFactory], str, Optional[Sequence[str]], float, bool, bool) -> None
        self.bus_number = int(bus)
        self.address = int(address)
        self.rail_name = rail_name
        self.source = 'INA260 i2c-%d 0x%02x' % (self.bus_number, self.address)
        self._regeneration = Regeneration()
        self.config_word = None  # type: Optional[int]
        base, asked = _without_regeneration(rails)
        self.regeneration_rail = bool(regeneration_rail or asked)
        if base is not None and rail_name.lower() not in [name.lower() for name in base]:
            raise InaDeviceError('%s: no rail named %s (rails: %s)' % (
                self.source, ', '.join(rails or ()), rail_name))
        factory = smbus_factory or _default_smbus_factory
        try:
            self._bus = factory(self.bus_number)
        except OSError as error:
            raise InaDeviceError('/dev/i2c-%d: cannot open: %s' % (self.bus_number, _sysfs.describe_os_error(error)))
        try:
            self._check_identity()
        except InaError:
            self.close()
            raise
        if configure:
            self._configure(poll_period_s)

    def _configure(self, poll_period_s):
        # type: (float) -> None
        averages, conversion_s = ina260_averaging(poll_period_s)
        word = ina260_config_word(averages, conversion_s)
        try:
            # SMBus words go LSB first; the chip takes the MSB first.
            self._bus.write_word_data(self.address, INA260_REG_CONFIG, ((word & 0xFF) << 8) | (word >> 8))
            found = self._read_register(INA260_REG_CONFIG)
        except (OSError, IOError, InaReadError) as error:
            LOG.warning('%s: averaging not set (each read is one %.2f ms conversion): %s', self.source, 2.2, error)
            return
        if found != word:
            LOG.warning('%s: configuration register reads 0x%04X after writing 0x%04X', self.source, found, word)
            return
        self.config_word = word
        LOG.info('%s: averaging %d x %.3f ms (%.1f ms window) for a %.1f ms poll', self.source, averages,
                 conversion_s * 1e3, averages * 2 * conversion_s * 1e3, poll_period_s * 1e3)

    def __repr__(self):
        return 'Ina260I2c(bus=%d, address=0x%02x, rail=%r)' % (self.bus_number, self.address, self.rail_name)

    def _read_register(self, register):
        # type: (int) -> int
        try:
            word = self._bus.read_word_data(self.address, register)
        except (OSError, IOError) as error:
            raise InaReadError('%s register 0x%02X (%s): %s' % (
                self.source, register, _REGISTER_NAMES.get(register, '?'), _sysfs.describe_os_error(error)))
        # The chip sends the most significant byte first; an SMBus word read assembles it LSB first.
        return ((word & 0xFF) << 8) | ((word >> 8) & 0xFF)

    def _check_identity(self):
        # type: () -> None
        try:
            manufacturer = self._read_register(INA260_REG_MANUFACTURER_ID)
            die = self._read_register(INA260_REG_DIE_ID)
        except InaReadError as error:
            raise InaDeviceError('%s: no answer (%s)' % (self.source, error))
        if manufacturer != INA260_MANUFACTURER_ID or die >> 4 != INA260_DIE_ID_UPPER12:
            raise InaDeviceError('%s: not an INA260 (manufacturer id 0x%04X, die id 0x%04X; expected 0x%04X, 0x%03Xx)'
                                 % (self.source, manufacturer, die, INA260_MANUFACTURER_ID, INA260_DIE_ID_UPPER12))

    def read_current_a(self):
        # type: () -> float
        return _to_signed16(self._read_register(INA260_REG_CURRENT)) / INA260_LSB_PER_A

    def read_bus_voltage_v(self):
        # type: () -> float
        return self._read_register(INA260_REG_BUS_VOLTAGE) / INA260_LSB_PER_V

    def read_power_w(self):
        # type: () -> float
        """The chip's power register: |I| x V, so regeneration reads as consumption (not used for the rail)."""
        return self._read_register(INA260_REG_POWER) / INA260_LSB_PER_W

    def read_signed_power_w(self):
        # type: () -> float
        """Signed current x bus voltage [W], negative while power flows back into the supply: the power
        register (|I| x V from the chip's averaged samples, 10 mW LSB) with the current register's sign."""
        power_w = self.read_power_w()
        return -power_w if self.read_current_a() < 0 else power_w

    def regeneration(self):
        # type: () -> Dict[str, Regeneration]
        return {self.rail_name: self._regeneration}

    def _base_rail_names(self):
        # type: () -> List[str]
        return [self.rail_name]

    def _base_read_each(self):
        # type: () -> Tuple[Dict[str, float], List[InaReadError]]
        try:
            return {self.rail_name: self._regeneration.note(self.read_signed_power_w())}, []
        except InaReadError as error:
            return {}, [error]

    def keep_only(self, names_lower):
        # type: (Iterable[str]) -> None
        wanted = set(names_lower)
        if self.rail_name.lower() not in wanted:
            raise InaDeviceError('%s: its rail %s cannot be deselected; do not open it' % (self.source, self.rail_name))
        self.regeneration_rail = self.regeneration_rail and (self.rail_name + REGENERATION_SUFFIX).lower() in wanted

    def close(self):
        # type: () -> None
        close = getattr(self._bus, 'close', None) if hasattr(self, '_bus') else None
        if close is not None:
            close()


# ====================================================================== several readers as one
# What MultiRailReader combines: every reader above.
RailReader = Union[SysfsRailReader, Ina260I2c]


class MultiRailReader(object):
    """Several readers behind one read_rails(); rails selected by name (case-insensitive, empty = all)."""

    def __init__(self, readers, rails=None):
        # type: (Sequence[RailReader], Optional[Sequence[str]]) -> None
        readers = list(readers)
        owner = {}  # type: Dict[str, RailReader]
        for reader in readers:
            for name in reader.rail_names():
                if name.lower() in owner:
                    raise InaDeviceError('rail %s is given by both %r and %r' % (name, owner[name.lower()], reader))
                owner[name.lower()] = reader
        if rails:
            missing = [name for name in rails if name.lower() not in owner]
            if missing:
                raise InaDeviceError('no rail named %s (rails: %s)' % (
                    ', '.join(missing), ', '.join(self._all_names(readers)) or 'none'))
            wanted = set(name.lower() for name in rails)
            kept = []  # type: List[RailReader]
            for reader in readers:
                names = [name.lower() for name in reader.rail_names()]
                if not wanted.intersection(names):
                    reader.close()
                    continue
                reader.keep_only(wanted)
                kept.append(reader)
            readers = kept
        if not readers:
            raise InaDeviceError('no power rail reader')
        self.readers = readers

    @staticmethod
    def _all_names(readers):
        # type: (Sequence[RailReader]) -> List[str]
        return [name for reader in readers for name in reader.rail_names()]

    def __repr__(self):
        return 'MultiRailReader(%r)' % (self.readers,)

    def rail_names(self):
        # type: () -> List[str]
        return self._all_names(self.readers)

    def read_rails(self):
        # type: () -> Dict[str, float]
        """Every rail [W]; InaReadError if any reader fails (see read_each to keep the others)."""
        values, errors = self.read_each()
        if errors:
            raise errors[0]
        return values

    def read_each(self):
        # type: () -> Tuple[Dict[str, float], List[InaReadError]]
        """(rails that were read [W], the errors of the rails that were not)."""
        values = {}  # type: Dict[str, float]
        errors = []  # type: List[InaReadError]
        for reader in self.readers:
            reader_values, reader_errors = reader.read_each()
            values.update(reader_values)
            errors.extend(reader_errors)
        return values, errors

    def close(self):
        # type: () -> None
        for reader in self.readers:
            reader.close()


def discover_rail_readers(sysfs_root='/sys', i2c_bus=1, ina260_address=None, smbus_factory=None,
                          ina260_rail_name=INA260_RAIL_NAME, poll_period_s=DEFAULT_POLL_PERIOD_S,
                          regeneration_rail=False):
    # type: (str, int, Optional[int], Optional[SmbusFactory], str, float, bool) -> List[RailReader]
    """The readers a system has: ina3221x (iio), ina3221 (hwmon), ina2xx (hwmon, INA260 only) under
    sysfs_root, plus an Ina260I2c at ina260_address on i2c_bus when given (skipped if a kernel driver
    already owns it; set to average over poll_period_s). The INA260's rail (ina2xx hwmon or I2C) is
    called ina260_rail_name; regeneration_rail adds its <rail>_REGEN."""
    if not str(ina260_rail_name).strip():
        raise InaDeviceError('the INA260 rail needs a non-empty name')
    drivers = os.path.join(sysfs_root, 'bus', 'i2c', 'drivers')
    ina260_options = {'rail_name': ina260_rail_name, 'regeneration_rail': regeneration_rail}  # type: Dict[str, Any]
    candidates = ((Ina3221Iio, 'ina3221x', {}), (Ina3221Hwmon, 'ina3221', {}),
                  (Ina260Hwmon, 'ina2xx', ina260_options)
                  )  # type: Tuple[Tuple[Callable[..., SysfsRailReader], str, Dict[str, Any]], ...]
    readers = []  # type: List[RailReader]
    for cls, driver, options in candidates:
        root = os.path.join(drivers, driver)
        if not os.path.isdir(root):
            continue
        try:
            readers.append(cls(root, **options))
        except InaDeviceError as error:
            LOG.info('power rails: %s', error)
    if ina260_address is not None:
        kernel_owned = os.path.join(drivers, 'ina2xx', '%d-%04x' % (int(i2c_bus), int(ina260_address)))
        if os.path.isdir(kernel_owned):
            LOG.info('power rails: %s is driven by the kernel; not reading it over I2C', kernel_owned)
        else:
            readers.append(Ina260I2c(i2c_bus, ina260_address, smbus_factory, rail_name=ina260_rail_name,
                                     poll_period_s=poll_period_s, regeneration_rail=regeneration_rail))
    return readers


def _missing_ina260_hint(rails, readers, ina260_rail_name):
    # type: (Optional[Sequence[str]], Sequence[RailReader], str) -> str
    """Why a requested INA260 rail is absent, when it is: no address given and no kernel driver for it."""
    wanted = set(name.lower() for name in rails or ())
    found = set(name.lower() for reader in readers for name in reader.rail_names())
    if ina260_rail_name.lower() not in wanted or ina260_rail_name.lower() in found:
        return ''
    return ('; %s is the INA260 on the motor supply: give its I2C address (ina_publisher ~ina260_address, '
            'with ~i2c_bus) unless the ina2xx kernel driver reads it' % ina260_rail_name)


def open_rail_reader(sysfs_root='/sys', rails=None, i2c_bus=1, ina260_address=None, smbus_factory=None,
                     ina260_rail_name=INA260_RAIL_NAME, poll_period_s=DEFAULT_POLL_PERIOD_S, regeneration_rail=False):
    # type: (str, Optional[Sequence[str]], int, Optional[int], Optional[SmbusFactory], str, float, bool) -> MultiRailReader
    """discover_rail_readers() combined and filtered to rails; InaDeviceError when nothing is found or a
    requested rail is missing. A requested <rail>_REGEN turns regeneration_rail on."""
    regeneration_rail = regeneration_rail or _without_regeneration(rails)[1]
    readers = discover_rail_readers(sysfs_root, i2c_bus, ina260_address, smbus_factory, ina260_rail_name,
                                    poll_period_s, regeneration_rail)
    if not readers:
        raise InaDeviceError('%s: no INA3221/INA260 power sensor found (bus/i2c/drivers/ina3221x, ina3221, '
                             'ina2xx; no INA260 address given)' % sysfs_root)
    hint = _missing_ina260_hint(rails, readers, ina260_rail_name)
    try:
        return MultiRailReader(readers, rails)
    except InaDeviceError as error:
        for reader in readers:
            reader.close()
        raise InaDeviceError('%s%s' % (error, hint))
