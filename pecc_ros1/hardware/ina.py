"""Power rail readers: INA3221 (Jetson on-module rails) and INA260 (the robot's own sensor), in watts.

Every reader has ``rail_names()``, ``read_rails() -> {rail name: W}`` (raises on the first bad rail),
``read_each() -> ({rail name: W}, [InaReadError])`` (keeps the good rails) and ``close()``:

* Ina3221Iio   JetPack 4, NVIDIA iio driver ina3221x: <root>/<dev>/iio:deviceK/ rail_name_N with
               in_powerN_input [mW] (else in_voltageN_input [mV] x in_currentN_input [mA]).
* Ina3221Hwmon JetPack 5/6, mainline ina3221: <root>/<dev>/hwmon/hwmonK/ inN_label, inN_input [mV],
               currN_input [mA]; no power file, so P = V x I. in7 (sum of shunt voltages), labels
               without a currN_input and NC (unconnected) labels are not rails.
* Ina260Hwmon  mainline ina2xx hwmon, where the kernel has INA260 support: power1_input [uW]
               (else in1_input [mV] x curr1_input [mA]).
* Ina260I2c    user-space SMBus: current 0x01 (signed, 1.25 mA/LSB), bus voltage 0x02 (1.25 mV/LSB),
               power 0x03 (10 mW/LSB); identity 0xFE = 0x5449 and 0xFF >> 4 = 0x227 checked at open.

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
from typing import Callable, Dict, Iterable, List, Optional, Sequence, Tuple

from . import _sysfs

LOG = logging.getLogger(__name__)

INA3221_IIO_ROOT = '/sys/bus/i2c/drivers/ina3221x'
INA3221_HWMON_ROOT = '/sys/bus/i2c/drivers/ina3221'
INA2XX_HWMON_ROOT = '/sys/bus/i2c/drivers/ina2xx'
INA3221_SUM_CHANNEL = 7   # hwmon in7_label/in7_input: the sum of the three shunt voltages
# What the INA260 measures, not the chip's part number: the name pecc_node's rails YAML, the simulated
# AGR (pecc_ros1.sim.compute.MOTOR_RAIL) and the profile's power all use for the motor supply.
INA260_RAIL_NAME = 'MOTORS'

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
_REGISTER_NAMES = {0x01: 'current', 0x02: 'bus voltage', 0x03: 'power', 0xFE: 'manufacturer id', 0xFF: 'die id'}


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


class SysfsRail(object):
    """One rail: a power file, or a voltage file x a current file, divided by its units per watt -> W.

    Dividing (1900 / 1000) rather than scaling (1900 * 1e-3) keeps readings exact to the last digit.
    """

    __slots__ = ('name', 'power_path', 'power_units_per_w', 'voltage_path', 'current_path', 'vi_units_per_w')

    def __init__(self, name, power_path=None, power_units_per_w=1.0, voltage_path=None, current_path=None,
                 vi_units_per_w=1.0):
        # type: (str, Optional[str], float, Optional[str], Optional[str], float) -> None
        if power_path is None and (voltage_path is None or current_path is None):
            raise ValueError('rail %s needs a power file or a voltage and a current file' % name)
        self.name = name
        self.power_path = power_path
        self.power_units_per_w = power_units_per_w
        self.voltage_path = voltage_path
        self.current_path = current_path
        self.vi_units_per_w = vi_units_per_w

    def read_w(self):
        # type: () -> float
        if self.power_path is not None:
            return _read_number(self.power_path) / self.power_units_per_w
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
                         current_path=os.path.join(iio_dir, 'in_current%d_input' % channel), vi_units_per_w=1e6)  # mV x mA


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


class Ina260Hwmon(SysfsRailReader):
    """INA260 (or another ina2xx chip) through the mainline hwmon driver; one rail per device.

    The rail is called rail_name (default MOTORS); with several devices each gets its I2C device appended.
    device (e.g. '1-0045') restricts the search to one device.
    """

    def __init__(self, root=INA2XX_HWMON_ROOT, rails=None, rail_name=INA260_RAIL_NAME, device=None):
        # type: (str, Optional[Sequence[str]], str, Optional[str]) -> None
        _require_dir(root, 'ina2xx')
        hwmons = sorted(glob.glob(os.path.join(root, device or '*', 'hwmon', 'hwmon*')))
        found = []  # type: List[SysfsRail]
        for hwmon in hwmons:
            dev = _device_of(hwmon, 2)
            name = rail_name if len(hwmons) == 1 else '%s_%s' % (rail_name, dev.replace('-', '_'))
            power_path = os.path.join(hwmon, 'power1_input')
            if os.path.exists(power_path):
                found.append(SysfsRail(name, power_path=power_path, power_units_per_w=1e6))  # uW
            else:
                found.append(SysfsRail(name, voltage_path=os.path.join(hwmon, 'in1_input'),
                                       current_path=os.path.join(hwmon, 'curr1_input'), vi_units_per_w=1e6))
        super(Ina260Hwmon, self).__init__(found, root, rails)


# ====================================================================== INA260 over SMBus
def _default_smbus_factory(bus):
    # type: (int) -> object
    try:
        import smbus2  # lazily: only robots reading an INA260 from user space need it
    except ImportError:
        raise InaDeviceError('smbus2 is not installed (pip install smbus2 / apt install python3-smbus2)')
    return smbus2.SMBus(bus)


def _to_signed16(value):
    # type: (int) -> int
    return value - 0x10000 if value & 0x8000 else value


class Ina260I2c(object):
    """An INA260 read over /dev/i2c-<bus> with smbus2 (or smbus_factory(bus) -> an object with
    read_word_data(address, register) and close()). Opens and checks the chip identity at construction."""

    def __init__(self, bus=1, address=0x40, smbus_factory=None, rail_name=INA260_RAIL_NAME, rails=None):
        # type: (int, int, Optional[Callable[[int], object]], str, Optional[Sequence[str]]) -> None
        self.bus_number = int(bus)
        self.address = int(address)
        self.rail_name = rail_name
        self.source = 'INA260 i2c-%d 0x%02x' % (self.bus_number, self.address)
        if rails and rail_name.lower() not in [name.lower() for name in rails]:
            raise InaDeviceError('%s: no rail named %s (rails: %s)' % (
                self.source, ', '.join(rails), rail_name))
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
        """The chip's power register (|I| x V from its own averaged samples)."""
        return self._read_register(INA260_REG_POWER) / INA260_LSB_PER_W

    def rail_names(self):
        # type: () -> List[str]
        return [self.rail_name]

    def read_rails(self):
        # type: () -> Dict[str, float]
        return {self.rail_name: self.read_power_w()}

    def read_each(self):
        # type: () -> Tuple[Dict[str, float], List[InaReadError]]
        try:
            return self.read_rails(), []
        except InaReadError as error:
            return {}, [error]

    def keep_only(self, names_lower):
        # type: (Iterable[str]) -> None
        if self.rail_name.lower() not in set(names_lower):
            raise InaDeviceError('%s: its rail %s cannot be deselected; do not open it' % (self.source, self.rail_name))

    def close(self):
        # type: () -> None
        close = getattr(self._bus, 'close', None) if hasattr(self, '_bus') else None
        if close is not None:
            close()


# ====================================================================== several readers as one
class MultiRailReader(object):
    """Several readers behind one read_rails(); rails selected by name (case-insensitive, empty = all)."""

    def __init__(self, readers, rails=None):
        # type: (Sequence[object], Optional[Sequence[str]]) -> None
        readers = list(readers)
        owner = {}  # type: Dict[str, object]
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
            kept = []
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
        # type: (Sequence[object]) -> List[str]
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
                          ina260_rail_name=INA260_RAIL_NAME):
    # type: (str, int, Optional[int], Optional[Callable[[int], object]], str) -> List[object]
    """The readers a system has: ina3221x (iio), ina3221 (hwmon), ina2xx (hwmon) under sysfs_root, plus
    an Ina260I2c at ina260_address on i2c_bus when given (skipped if a kernel driver already owns it).
    The INA260's rail (ina2xx hwmon or I2C) is called ina260_rail_name."""
    if not str(ina260_rail_name).strip():
        raise InaDeviceError('the INA260 rail needs a non-empty name')
    drivers = os.path.join(sysfs_root, 'bus', 'i2c', 'drivers')
    candidates = ((Ina3221Iio, 'ina3221x', {}), (Ina3221Hwmon, 'ina3221', {}),
                  (Ina260Hwmon, 'ina2xx', {'rail_name': ina260_rail_name}))
    readers = []  # type: List[object]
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
            readers.append(Ina260I2c(i2c_bus, ina260_address, smbus_factory, rail_name=ina260_rail_name))
    return readers


def _missing_ina260_hint(rails, readers, ina260_rail_name):
    # type: (Optional[Sequence[str]], Sequence[object], str) -> str
    """Why a requested INA260 rail is absent, when it is: no address given and no kernel driver for it."""
    wanted = set(name.lower() for name in rails or ())
    found = set(name.lower() for reader in readers for name in reader.rail_names())
    if ina260_rail_name.lower() not in wanted or ina260_rail_name.lower() in found:
        return ''
    return ('; %s is the INA260 on the motor supply: give its I2C address (ina_publisher ~ina260_address, '
            'with ~i2c_bus) unless the ina2xx kernel driver reads it' % ina260_rail_name)


def open_rail_reader(sysfs_root='/sys', rails=None, i2c_bus=1, ina260_address=None, smbus_factory=None,
                     ina260_rail_name=INA260_RAIL_NAME):
    # type: (str, Optional[Sequence[str]], int, Optional[int], Optional[Callable[[int], object]], str) -> MultiRailReader
    """discover_rail_readers() combined and filtered to rails; InaDeviceError when nothing is found or a
    requested rail is missing."""
    readers = discover_rail_readers(sysfs_root, i2c_bus, ina260_address, smbus_factory, ina260_rail_name)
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
