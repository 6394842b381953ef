"""INA3221 (iio, hwmon) and INA260 (hwmon, SMBus) readers on fake trees and a fake bus."""
import errno
import os
import subprocess
import sys

import pytest

from pecc_ros1.hardware import _sysfs
from pecc_ros1.testing import fake_sysfs as fs
from pecc_ros1.hardware.ina import (Ina260Hwmon, Ina260I2c, Ina3221Hwmon, Ina3221Iio, InaDeviceError, InaError,
                                    InaReadError, IneReadError, MultiRailReader, discover_rail_readers,
                                    open_rail_reader)

XAVIER_W = dict(fs.XAVIER_RAILS_W)


def write(path, value):
    with open(path, 'w') as handle:
        handle.write('%s\n' % value)


@pytest.fixture
def sysfs(tmp_path):
    return str(tmp_path)


def iio_dir(driver, device='1-0040', index=0):
    return os.path.join(driver, device, 'iio:device%d' % index)


# ---------------------------------------------------------------------- INA3221, JetPack 4 iio
def test_iio_reads_every_xavier_rail_in_watts(sysfs):
    reader = Ina3221Iio(fs.make_ina3221_iio_tree(sysfs))
    assert reader.rail_names() == ['GPU', 'CPU', 'SOC', 'CV', 'VDDRQ', 'SYS5V']
    assert reader.read_rails() == XAVIER_W


def test_iio_follows_new_readings(sysfs):
    reader = Ina3221Iio(fs.make_ina3221_iio_tree(sysfs))
    fs.set_ina3221_iio_rails(sysfs, {'CPU': 4.321, 'SYS5V': 0.0})
    rails = reader.read_rails()
    assert rails['CPU'] == 4.321 and rails['SYS5V'] == 0.0 and rails['GPU'] == 0.6


def test_iio_device_numbers_are_globbed_not_assumed(sysfs):
    driver = fs.make_ina3221_iio_tree(sysfs)
    os.rename(iio_dir(driver, '1-0041', 1), iio_dir(driver, '1-0041', 7))
    os.rename(iio_dir(driver, '1-0040', 0), iio_dir(driver, '1-0040', 3))
    assert Ina3221Iio(driver).read_rails() == XAVIER_W


def test_iio_without_power_files_multiplies_voltage_and_current(sysfs):
    driver = fs.make_ina3221_iio_tree(sysfs, rails_w=[('VDD_IN', 4.0)], voltage_v=5.0, devices=['7-0040'],
                                      with_power_files=False)
    assert not os.path.exists(os.path.join(iio_dir(driver, '7-0040'), 'in_power0_input'))
    assert Ina3221Iio(driver).read_rails() == {'VDD_IN': 4.0}     # 5000 mV x 800 mA
    fs.set_ina3221_iio_rails(sysfs, {'VDD_IN': 2.5}, voltage_v=5.0)
    assert Ina3221Iio(driver).read_rails() == {'VDD_IN': 2.5}


def test_iio_rail_selection_is_case_insensitive(sysfs):
    driver = fs.make_ina3221_iio_tree(sysfs)
    reader = Ina3221Iio(driver, rails=['cpu', 'Gpu'])
    assert reader.rail_names() == ['GPU', 'CPU']
    assert reader.read_rails() == {'GPU': 0.6, 'CPU': 2.4}
    with pytest.raises(InaDeviceError, match='no rail named DDR.*GPU, CPU, SOC'):
        Ina3221Iio(driver, rails=['DDR'])


def test_iio_same_label_on_two_chips_gets_the_device_appended(sysfs):
    driver = fs.make_ina3221_iio_tree(sysfs, rails_w=[('A', 1.0), ('B', 2.0), ('C', 3.0), ('A', 4.0)])
    reader = Ina3221Iio(driver)
    assert reader.rail_names() == ['A', 'B', 'C', 'A_1_0041']
    assert reader.read_rails()['A_1_0041'] == 4.0


def test_iio_missing_driver_or_devices_are_device_errors(sysfs):
    with pytest.raises(InaDeviceError, match='ina3221x'):
        Ina3221Iio(os.path.join(sysfs, 'bus', 'i2c', 'drivers', 'ina3221x'))
    empty = os.path.join(sysfs, 'empty')
    os.makedirs(os.path.join(empty, '1-0040'))
    with pytest.raises(InaDeviceError, match='no power rail found'):
        Ina3221Iio(empty)


def test_iio_missing_file_at_read_time_names_it(sysfs):
    driver = fs.make_ina3221_iio_tree(sysfs)
    reader = Ina3221Iio(driver)
    path = os.path.join(iio_dir(driver, '1-0041', 1), 'in_power2_input')
    os.remove(path)
    with pytest.raises(InaReadError, match=path):
        reader.read_rails()


@pytest.mark.parametrize('content', ['', 'n/a', '12.5', '0x10'])
def test_iio_garbage_reading_names_the_file_and_content(sysfs, content):
    driver = fs.make_ina3221_iio_tree(sysfs)
    reader = Ina3221Iio(driver)
    path = os.path.join(iio_dir(driver), 'in_power1_input')
    write(path, content)
    with pytest.raises(InaReadError) as caught:
        reader.read_rails()
    assert path in str(caught.value) and repr(content) in str(caught.value)


def test_iio_unreadable_file_is_a_read_error(sysfs, monkeypatch):
    reader = Ina3221Iio(fs.make_ina3221_iio_tree(sysfs))
    real = _sysfs.read_text

    def failing(path):
        if path.endswith('in_power0_input'):
            raise OSError(errno.EIO, 'Input/output error', path)
        return real(path)
    monkeypatch.setattr(_sysfs, 'read_text', failing)
    with pytest.raises(InaReadError, match='in_power0_input: cannot read: Input/output error'):
        reader.read_rails()


def test_read_each_keeps_the_good_channels_of_a_chip(sysfs):
    driver = fs.make_ina3221_iio_tree(sysfs)
    reader = Ina3221Iio(driver)
    write(os.path.join(iio_dir(driver), 'in_power1_input'), 'garbage')
    values, errors = reader.read_each()
    assert sorted(values) == ['CV', 'GPU', 'SOC', 'SYS5V', 'VDDRQ']
    assert len(errors) == 1 and 'in_power1_input' in str(errors[0])
    combined = MultiRailReader([reader])
    assert combined.read_each()[0] == values
    fs.set_ina3221_iio_rails(sysfs, {'CPU': 2.0})
    assert combined.read_each() == (dict(XAVIER_W, CPU=2.0), [])


def test_read_error_is_the_spelling_in_the_task_notes():
    assert IneReadError is InaReadError and issubclass(InaReadError, InaError)


# ---------------------------------------------------------------------- INA3221, JetPack 5 hwmon
def test_hwmon_multiplies_millivolts_by_milliamps(sysfs):
    driver = fs.make_ina3221_hwmon_tree(sysfs, voltage_v=5.0)
    reader = Ina3221Hwmon(driver)
    assert reader.rail_names() == ['GPU', 'CPU', 'SOC', 'CV', 'VDDRQ', 'SYS5V']   # not the unlabelled shunts
    assert reader.read_rails() == XAVIER_W
    fs.set_ina3221_hwmon_rails(sysfs, {'SOC': 1.25})
    assert reader.read_rails()['SOC'] == 1.25


def test_hwmon_skips_disabled_channels(sysfs):
    driver = fs.make_ina3221_hwmon_tree(sysfs)
    write(os.path.join(driver, '1-0041', 'hwmon', 'hwmon1', 'in2_enable'), 0)
    assert 'VDDRQ' not in Ina3221Hwmon(driver).rail_names()


def test_hwmon_missing_current_file_is_a_read_error(sysfs):
    driver = fs.make_ina3221_hwmon_tree(sysfs)
    reader = Ina3221Hwmon(driver)
    path = os.path.join(driver, '1-0040', 'hwmon', 'hwmon0', 'curr3_input')
    os.remove(path)
    with pytest.raises(InaReadError, match=path):
        reader.read_rails()


def test_hwmon_sum_channel_7_is_not_a_rail_and_every_read_cycle_succeeds(sysfs):
    """JetPack 5/6: in7_label 'sum of shunt voltages' with in7_input [uV] and no curr7_input."""
    driver = fs.make_ina3221_hwmon_tree(sysfs, rails_w=fs.ORIN_NX_RAILS_W, devices=fs.ORIN_NX_INA3221_DEVICES)
    hwmon = os.path.join(driver, '1-0040', 'hwmon', 'hwmon0')
    assert open(os.path.join(hwmon, 'in7_label')).read().strip() == fs.HWMON_SUM_LABEL
    assert not os.path.exists(os.path.join(hwmon, 'curr7_input'))
    reader = open_rail_reader(sysfs)
    assert reader.rail_names() == ['VDD_IN', 'VDD_CPU_GPU_CV', 'VDD_SOC']
    values, errors = reader.read_each()
    assert errors == []
    assert values == dict(fs.ORIN_NX_RAILS_W)


def test_hwmon_nc_channels_are_skipped_on_the_agx_orin(sysfs):
    driver = fs.make_ina3221_hwmon_tree(sysfs, rails_w=fs.AGX_ORIN_RAILS_W, devices=fs.AGX_ORIN_INA3221_DEVICES)
    reader = Ina3221Hwmon(driver)
    assert reader.rail_names() == ['VDD_GPU_SOC', 'VDD_CPU_CV', 'VIN_SYS_5V0', 'VDDQ_VDD2_1V8AO']
    assert reader.read_each()[1] == []


def test_hwmon_nc_is_a_word_of_the_label_not_any_two_letters(sysfs):
    driver = fs.make_ina3221_hwmon_tree(sysfs, rails_w=[('VDD_ENC', 1.0), ('NC_2', 0.0), ('nc', 0.0)],
                                        devices=['1-0040'])
    assert Ina3221Hwmon(driver).rail_names() == ['VDD_ENC']


def test_hwmon_a_label_without_its_current_file_is_not_a_rail(sysfs):
    driver = fs.make_ina3221_hwmon_tree(sysfs, rails_w=fs.XAVIER_NX_RAILS_W, devices=['1-0040'])
    os.remove(os.path.join(driver, '1-0040', 'hwmon', 'hwmon0', 'curr2_input'))
    reader = Ina3221Hwmon(driver)
    assert reader.rail_names() == ['VDD_IN', 'VDD_SOC']
    assert reader.read_each()[1] == []


def test_hwmon_shunt_and_sum_files_are_in_the_kernels_units(sysfs):
    driver = fs.make_ina3221_hwmon_tree(sysfs, rails_w=[('A', 5.0), ('B', 2.5), ('C', 0.0)], voltage_v=5.0,
                                        devices=['1-0040'])
    hwmon = os.path.join(driver, '1-0040', 'hwmon', 'hwmon0')

    def number(name):
        return int(open(os.path.join(hwmon, name)).read())
    assert number('in4_input') == 5000   # 1 A through 5 mOhm = 5000 uV
    assert number('in7_input') == 7500
    assert number('curr4_input') == 1500
    fs.set_ina3221_hwmon_rails(sysfs, {'C': 5.0})
    assert number('curr4_input') == 2500


# ---------------------------------------------------------------------- INA260, hwmon
def test_ina260_hwmon_reads_microwatts(sysfs):
    driver = fs.make_ina260_hwmon_tree(sysfs, power_w=7.25, voltage_v=14.5)
    reader = Ina260Hwmon(driver)
    assert reader.read_rails() == {'MOTORS': 7.25}
    fs.set_ina260_hwmon(sysfs, 3.5, voltage_v=14.0)
    assert reader.read_rails() == {'MOTORS': 3.5}


def test_ina260_hwmon_without_power_file_uses_v_times_i(sysfs):
    driver = fs.make_ina260_hwmon_tree(sysfs, power_w=6.0, voltage_v=12.0, with_power_file=False)
    assert Ina260Hwmon(driver, rail_name='BASE').read_rails() == {'BASE': 6.0}


def test_ina260_hwmon_several_devices_and_device_filter(sysfs):
    fs.make_ina260_hwmon_tree(sysfs, power_w=1.0, device='1-0044')
    driver = fs.make_ina260_hwmon_tree(sysfs, power_w=2.0, device='1-0045')
    assert Ina260Hwmon(driver).read_rails() == {'MOTORS_1_0044': 1.0, 'MOTORS_1_0045': 2.0}
    assert Ina260Hwmon(driver, device='1-0045').read_rails() == {'MOTORS': 2.0}
    with pytest.raises(InaDeviceError):
        Ina260Hwmon(driver, device='1-0046')


def test_ina260_hwmon_takes_only_chips_named_ina260(sysfs, caplog):
    """The ina2xx driver serves INA219/226/230 too: another unit's board sensor is not the motors."""
    caplog.set_level('INFO')
    fs.make_ina260_hwmon_tree(sysfs, power_w=1.0, device='1-0040', chip='ina226')
    driver = fs.make_ina260_hwmon_tree(sysfs, power_w=2.0, device='1-0045')
    assert Ina260Hwmon(driver).read_rails() == {'MOTORS': 2.0}
    assert '1-0040 (ina226)' in caplog.text


def test_ina2xx_without_an_ina260_is_no_motors_rail(sysfs):
    driver = fs.make_ina260_hwmon_tree(sysfs, power_w=1.0, device='1-0040', chip='ina219')
    with pytest.raises(InaDeviceError, match=r'no INA260 \(the ina2xx driver serves 1-0040 \(ina219\)\)'):
        Ina260Hwmon(driver)
    assert discover_rail_readers(sysfs) == []


@pytest.mark.parametrize('with_power_file', [True, False])
def test_ina260_hwmon_regeneration_is_not_consumption(sysfs, with_power_file):
    driver = fs.make_ina260_hwmon_tree(sysfs, power_w=6.0, voltage_v=12.0, with_power_file=with_power_file)
    reader = Ina260Hwmon(driver, regeneration_rail=True)
    assert reader.rail_names() == ['MOTORS', 'MOTORS_REGEN']
    assert reader.read_rails() == {'MOTORS': 6.0, 'MOTORS_REGEN': 0.0}
    fs.set_ina260_hwmon(sysfs, -3.0, voltage_v=12.0)           # braking: 250 mA back into the battery
    assert reader.read_rails() == {'MOTORS': 0.0, 'MOTORS_REGEN': 3.0}
    state = reader.regeneration()['MOTORS']
    assert (state.samples, state.regenerating_samples, state.peak_w) == (2, 1, 3.0)


# ---------------------------------------------------------------------- INA260 regeneration and averaging
def test_i2c_regeneration_is_counted_and_can_be_its_own_rail():
    bus = fs.FakeIna260Bus(address=0x45, voltage_v=24.0, current_a=2.0)
    ina = Ina260I2c(address=0x45, smbus_factory=lambda number: bus, regeneration_rail=True)
    assert ina.read_rails() == {'MOTORS': 48.0, 'MOTORS_REGEN': 0.0}
    bus.set_measurement(24.0, -1.0)
    assert ina.read_rails() == {'MOTORS': 0.0, 'MOTORS_REGEN': 24.0}
    assert ina.regeneration()['MOTORS'].regenerating_samples == 1


def test_a_requested_regen_rail_turns_it_on_and_rail_sets_never_sum_it(sysfs):
    from pecc_ros1.hardware import rail_sets
    bus = fs.FakeIna260Bus(address=0x45, voltage_v=24.0, current_a=-1.0)
    reader = open_rail_reader(sysfs, rails=['MOTORS', 'MOTORS_REGEN'], ina260_address=0x45,
                              smbus_factory=lambda number: bus)
    values = reader.read_rails()
    assert values == {'MOTORS': 0.0, 'MOTORS_REGEN': 24.0}
    assert rail_sets.total_power_w(values) == 0.0
    rail_sets.check_rail_set(['MOTORS', 'MOTORS_REGEN'])  # allowed: metered on its own, never summed
    assert rail_sets.summed_rails({'MOTORS': 0.0, 'MOTORS_REGEN': 24.0}) == ['MOTORS']


@pytest.mark.parametrize('period_s, averages, conversion_s, word', [
    (0.02, 16, 588e-6, 0x64DF),      # 50 Hz: 16 x 2 x 0.588 ms = 18.8 ms of each 20 ms
    (0.1, 128, 332e-6, 0x6897),      # 10 Hz: 128 x 2 x 0.332 ms = 85 ms
    (0.0001, 1, 140e-6, 0x6007),     # faster than one conversion pair: no averaging
])
def test_ina260_averaging_fills_the_polling_period(period_s, averages, conversion_s, word):
    from pecc_ros1.hardware.ina import ina260_averaging, ina260_config_word
    assert ina260_averaging(period_s) == (averages, conversion_s)
    assert ina260_config_word(averages, conversion_s) == word


def test_i2c_sets_the_configuration_register_at_open():
    bus = fs.FakeIna260Bus(address=0x45)
    assert bus.registers[0x00] == 0x6127                      # power-on: no averaging, 1.1 ms
    ina = Ina260I2c(address=0x45, smbus_factory=lambda number: bus, poll_period_s=0.02)
    assert bus.writes == [(0x00, 0x64DF)] and ina.config_word == 0x64DF
    Ina260I2c(address=0x45, smbus_factory=lambda number: bus, configure=False)
    assert len(bus.writes) == 1


def test_a_failed_configuration_write_warns_and_reads_on(caplog):
    bus = fs.FakeIna260Bus(address=0x45)

    def refuse(address, register, word):
        raise OSError(errno.EREMOTEIO, 'Remote I/O error')
    bus.write_word_data = refuse
    ina = Ina260I2c(address=0x45, smbus_factory=lambda number: bus)
    assert ina.config_word is None and 'averaging not set' in caplog.text
    assert ina.read_rails() == {'MOTORS': 6.0}


# ---------------------------------------------------------------------- INA260, SMBus
def test_i2c_decodes_swapped_words_and_signed_current():
    bus = fs.FakeIna260Bus(address=0x40, voltage_v=12.0, current_a=-0.5)
    ina = Ina260I2c(bus=1, address=0x40, smbus_factory=lambda number: bus)
    assert ina.read_bus_voltage_v() == 12.0
    assert ina.read_current_a() == -0.5
    assert ina.read_power_w() == 6.0                        # the chip's register: |I| x V
    assert ina.read_signed_power_w() == -6.0
    assert ina.read_rails() == {'MOTORS': 0.0} and ina.rail_names() == ['MOTORS']   # nothing drawn
    assert ina.regeneration()['MOTORS'].last_w == 6.0
    bus.set_measurement(24.0, 15.0)
    assert ina.read_rails() == {'MOTORS': 360.0}


def test_i2c_byte_order_against_raw_words():
    class RawBus(object):
        words = {0xFE: 0x4954, 0xFF: 0x7022, 0x01: 0x00FC, 0x02: 0x8025, 0x03: 0x5802}

        def read_word_data(self, address, register):
            return self.words[register]

    ina = Ina260I2c(smbus_factory=lambda number: RawBus(), configure=False)
    assert ina.read_current_a() == -1.28                  # 0xFC00 = -1024 LSB x 1.25 mA
    assert ina.read_bus_voltage_v() == 12.0               # 0x2580 = 9600 LSB
    assert ina.read_power_w() == 6.0                      # 0x0258 = 600 LSB


def test_i2c_wrong_manufacturer_id_is_rejected_and_the_bus_closed():
    bus = fs.FakeIna260Bus(manufacturer_id=0x1234)
    with pytest.raises(InaDeviceError, match='not an INA260 .*manufacturer id 0x1234'):
        Ina260I2c(smbus_factory=lambda number: bus)
    assert bus.closed


def test_i2c_wrong_die_id_is_rejected():
    with pytest.raises(InaDeviceError, match='die id 0x2260'):
        Ina260I2c(smbus_factory=lambda number: fs.FakeIna260Bus(die_id=0x2260))   # an INA226
    assert Ina260I2c(smbus_factory=lambda number: fs.FakeIna260Bus(die_id=0x2271)).read_power_w() > 0


def test_i2c_no_device_at_the_address_is_a_device_error():
    with pytest.raises(InaDeviceError, match='i2c-1 0x41: no answer'):
        Ina260I2c(address=0x41, smbus_factory=lambda number: fs.FakeIna260Bus(address=0x40))


def test_i2c_os_error_while_reading_is_a_read_error_naming_the_register():
    bus = fs.FakeIna260Bus()
    ina = Ina260I2c(smbus_factory=lambda number: bus)
    bus.fail_reads(1)
    with pytest.raises(InaReadError, match=r'i2c-1 0x40 register 0x03 \(power\): Remote I/O error'):
        ina.read_rails()
    assert ina.read_rails() == {'MOTORS': 6.0}            # the next read works again


def test_i2c_bus_that_cannot_be_opened_is_a_device_error():
    def no_bus(number):
        raise OSError(errno.ENOENT, 'No such file or directory')
    with pytest.raises(InaDeviceError, match='/dev/i2c-3: cannot open'):
        Ina260I2c(bus=3, smbus_factory=no_bus)


def test_i2c_default_factory_uses_smbus2_lazily():
    code = ('import sys; import pecc_ros1.hardware.ina as ina; assert "smbus2" not in sys.modules\n'
            'try:\n    ina.Ina260I2c(bus=99)\nexcept ina.InaDeviceError as error:\n    print(error)\n')
    output = subprocess.check_output([sys.executable, '-c', code], universal_newlines=True,
                                     cwd=os.path.dirname(os.path.dirname(os.path.dirname(__file__))))
    assert '/dev/i2c-99: cannot open' in output or 'smbus2 is not installed' in output


# ---------------------------------------------------------------------- several readers
def test_multi_reader_merges_and_selects_across_readers(sysfs):
    iio = Ina3221Iio(fs.make_ina3221_iio_tree(sysfs))
    ina260 = Ina260Hwmon(fs.make_ina260_hwmon_tree(sysfs, power_w=6.0))
    combined = MultiRailReader([iio, ina260], rails=['CPU', 'motors'])
    assert combined.rail_names() == ['CPU', 'MOTORS']
    assert combined.read_rails() == {'CPU': 2.4, 'MOTORS': 6.0}
    only_iio = MultiRailReader([Ina3221Iio(fs.make_ina3221_iio_tree(sysfs)),
                                Ina260Hwmon(os.path.join(sysfs, 'bus', 'i2c', 'drivers', 'ina2xx'))], rails=['SOC'])
    assert len(only_iio.readers) == 1 and only_iio.read_rails() == {'SOC': 1.9}


def test_multi_reader_unknown_or_duplicate_rails_are_errors(sysfs):
    driver = fs.make_ina3221_iio_tree(sysfs)
    with pytest.raises(InaDeviceError, match='no rail named VDD_IN'):
        MultiRailReader([Ina3221Iio(driver)], rails=['VDD_IN'])
    with pytest.raises(InaDeviceError, match='rail GPU is given by both'):
        MultiRailReader([Ina3221Iio(driver), Ina3221Iio(driver)])
    with pytest.raises(InaDeviceError, match='no power rail reader'):
        MultiRailReader([])


def test_multi_reader_keeps_the_good_readers_when_one_fails(sysfs):
    iio = Ina3221Iio(fs.make_ina3221_iio_tree(sysfs))
    bus = fs.FakeIna260Bus()
    combined = MultiRailReader([iio, Ina260I2c(smbus_factory=lambda number: bus)])
    bus.fail_reads(-1)
    values, errors = combined.read_each()
    assert values == XAVIER_W
    assert len(errors) == 1 and 'register 0x03' in str(errors[0])
    with pytest.raises(InaReadError, match='register 0x03'):
        combined.read_rails()
    combined.close()
    assert bus.closed


# ---------------------------------------------------------------------- discovery
def test_discovery_on_an_empty_tree_finds_nothing(sysfs):
    assert discover_rail_readers(sysfs) == []
    with pytest.raises(InaDeviceError, match='no INA3221/INA260 power sensor found'):
        open_rail_reader(sysfs)


def test_discovery_finds_jetpack4_rails_and_the_i2c_ina260(sysfs):
    fs.make_ina3221_iio_tree(sysfs)
    bus = fs.FakeIna260Bus(address=0x45)
    reader = open_rail_reader(sysfs, rails=[], i2c_bus=1, ina260_address=0x45, smbus_factory=lambda n: bus)
    assert reader.rail_names() == ['GPU', 'CPU', 'SOC', 'CV', 'VDDRQ', 'SYS5V', 'MOTORS']
    assert reader.read_rails()['MOTORS'] == 6.0


def test_discovery_finds_jetpack5_hwmon_rails(sysfs):
    fs.make_ina3221_hwmon_tree(sysfs, rails_w=[('VDD_IN', 5.0), ('VDD_CPU_GPU_CV', 2.0), ('VDD_SOC', 1.5)],
                               devices=['7-0040'])
    assert open_rail_reader(sysfs, rails=['vdd_in']).read_rails() == {'VDD_IN': 5.0}


def test_discovery_skips_an_ina260_the_kernel_already_drives(sysfs):
    fs.make_ina260_hwmon_tree(sysfs, power_w=6.5, device='1-0045')

    def must_not_open(number):
        raise AssertionError('the kernel owns 1-0045')
    readers = discover_rail_readers(sysfs, i2c_bus=1, ina260_address=0x45, smbus_factory=must_not_open)
    assert [type(reader).__name__ for reader in readers] == ['Ina260Hwmon']


def test_discovery_ignores_a_driver_directory_without_devices(sysfs):
    os.makedirs(os.path.join(sysfs, 'bus', 'i2c', 'drivers', 'ina3221'))
    fs.make_ina3221_iio_tree(sysfs)
    assert [type(reader).__name__ for reader in discover_rail_readers(sysfs)] == ['Ina3221Iio']


def test_discovery_propagates_a_wrong_chip_at_the_given_address(sysfs):
    with pytest.raises(InaDeviceError, match='not an INA260'):
        discover_rail_readers(sysfs, ina260_address=0x40,
                              smbus_factory=lambda n: fs.FakeIna260Bus(manufacturer_id=0))
