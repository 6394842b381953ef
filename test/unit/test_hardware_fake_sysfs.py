"""The fake hardware itself: what its trees contain and what the simulator reads back from them."""
import os
import sys

import pytest

from pecc_ros1.testing import fake_nvpmodel, fake_sysfs as fs


def read(path):
    with open(path) as handle:
        return handle.read().strip()


def write(path, value):
    with open(path, 'w') as handle:
        handle.write('%s\n' % value)


@pytest.fixture
def cpu_root(tmp_path):
    return fs.make_xavier_cpufreq_tree(str(tmp_path))


def test_xavier_tree_layout(tmp_path):
    cpu_root = fs.make_xavier_cpufreq_tree(str(tmp_path))
    assert cpu_root == os.path.join(str(tmp_path), 'devices', 'system', 'cpu')
    policy4 = os.path.join(cpu_root, 'cpufreq', 'policy4')
    assert read(os.path.join(policy4, 'related_cpus')) == '4 5'
    assert 'userspace' in read(os.path.join(policy4, 'scaling_available_governors')).split()
    assert read(os.path.join(policy4, 'scaling_setspeed')) == '<unsupported>'
    assert os.path.realpath(os.path.join(cpu_root, 'cpu5', 'cpufreq')) == os.path.realpath(policy4)
    assert read(os.path.join(cpu_root, 'cpu7', 'online')) == '1'


def test_effective_frequency_follows_setspeed_under_userspace(cpu_root):
    for policy in ('policy0', 'policy2', 'policy4', 'policy6'):
        base = os.path.join(cpu_root, 'cpufreq', policy)
        write(os.path.join(base, 'scaling_governor'), 'userspace')
        write(os.path.join(base, 'scaling_setspeed'), 1497600)
    assert fs.effective_frequency_hz(cpu_root) == 1497.6e6
    base = os.path.join(cpu_root, 'cpufreq', 'policy2')
    write(os.path.join(base, 'scaling_max_freq'), 1200000)     # a cap clamps setspeed: resolved below it
    assert fs.effective_policy_frequencies_hz(cpu_root)[base] == 1190.4e6
    assert fs.effective_frequency_hz(cpu_root) == 1190.4e6      # the slowest policy


def test_effective_frequency_is_the_pinned_or_capped_max_otherwise(cpu_root):
    assert fs.effective_frequency_hz(cpu_root) == 2265.6e6
    for policy in ('policy0', 'policy2', 'policy4', 'policy6'):
        base = os.path.join(cpu_root, 'cpufreq', policy)
        write(os.path.join(base, 'scaling_min_freq'), 883200)
        write(os.path.join(base, 'scaling_max_freq'), 883200)
    assert fs.effective_frequency_hz(cpu_root) == 883.2e6
    for policy in ('policy0', 'policy2', 'policy4', 'policy6'):
        write(os.path.join(cpu_root, 'cpufreq', policy, 'scaling_max_freq'), 1450000)  # nvpmodel-style cap
    assert fs.effective_frequency_hz(cpu_root) == 1420.8e6


def test_sync_cur_freq_mirrors_the_effective_frequency(cpu_root):
    write(os.path.join(cpu_root, 'cpufreq', 'policy0', 'scaling_max_freq'), 960000)
    fs.sync_cur_freq(cpu_root)
    assert read(os.path.join(cpu_root, 'cpufreq', 'policy0', 'scaling_cur_freq')) == '960000'
    assert read(os.path.join(cpu_root, 'cpufreq', 'policy2', 'scaling_cur_freq')) == '2265600'


def test_offline_policies_do_not_count(cpu_root):
    write(os.path.join(cpu_root, 'cpufreq', 'policy6', 'scaling_max_freq'), 115200)
    fs.set_cpus_online(cpu_root, [0, 1, 2, 3, 4, 5])
    assert read(os.path.join(cpu_root, 'cpufreq', 'policy6', 'affected_cpus')) == ''
    assert read(os.path.join(cpu_root, 'cpu6', 'online')) == '0'
    assert fs.effective_frequency_hz(cpu_root) == 2265.6e6
    fs.set_cpus_online(cpu_root, [])
    with pytest.raises(ValueError, match='no active'):
        fs.effective_frequency_hz(cpu_root)


def test_fake_nvpmodel_applies_modes_to_the_cpufreq_tree(tmp_path, cpu_root):
    conf = fs.write_xavier_nvpmodel_conf(str(tmp_path / 'nvpmodel.conf'))
    script = fs.make_fake_nvpmodel(str(tmp_path / 'bin'), conf, cpu_root=cpu_root, initial_mode=0)
    assert os.access(script, os.X_OK)
    os.system('%s -m 4' % script)
    assert fs.fake_nvpmodel_mode(script) == 4
    policy0 = os.path.join(cpu_root, 'cpufreq', 'policy0')
    assert read(os.path.join(policy0, 'scaling_max_freq')) == '1450000'
    assert read(os.path.join(cpu_root, 'cpufreq', 'policy6', 'affected_cpus')) == ''
    assert read(os.path.join(cpu_root, 'cpu6', 'online')) == '0'
    assert fs.effective_frequency_hz(cpu_root) == 1420.8e6
    os.system('%s -m 0' % script)
    assert read(os.path.join(policy0, 'scaling_max_freq')) == '2265600'     # MAX_FREQ -1 = cpuinfo max
    assert read(os.path.join(cpu_root, 'cpufreq', 'policy6', 'affected_cpus')) == '6 7'
    assert fs.fake_nvpmodel_calls(script) == [['-m', '4'], ['-m', '0']]


def test_fake_nvpmodel_is_the_program_file_under_this_interpreter(tmp_path):
    conf = fs.write_xavier_nvpmodel_conf(str(tmp_path / 'nvpmodel.conf'))
    script = fs.make_fake_nvpmodel(str(tmp_path / 'bin'), conf)
    copied = open(script).read().split('\n', 1)
    assert copied[0] == '#!' + sys.executable
    assert copied[1] == open(fs.FAKE_NVPMODEL_PROGRAM).read().split('\n', 1)[1]
    assert not [line for line in copied[1].splitlines() if line.startswith(('import', 'from')) and 'pecc_ros1' in line]
    params, modes = fake_nvpmodel.parse(conf)   # importable too: nothing runs at import
    assert sorted(modes) == list(range(7)) and modes[0]['name'] == 'MAXN'
    assert params['CPU_DENVER_0']['MAX_FREQ'] == '/sys/devices/system/cpu/cpu0/cpufreq/scaling_max_freq'


def test_fake_nvpmodel_rejects_unknown_behaviours(tmp_path):
    script = fs.make_fake_nvpmodel(str(tmp_path), fs.write_xavier_nvpmodel_conf(str(tmp_path / 'c.conf')))
    with pytest.raises(ValueError):
        fs.set_fake_nvpmodel_behaviour(script, 'explode')


def test_ina_builders_lay_out_the_driver_trees(tmp_path):
    root = str(tmp_path)
    driver = fs.make_ina3221_iio_tree(root)
    assert read(os.path.join(driver, '1-0041', 'iio:device1', 'rail_name_2')) == 'SYS5V'
    assert read(os.path.join(driver, '1-0040', 'iio:device0', 'in_power1_input')) == '2400'
    fs.set_ina3221_iio_rails(root, {'CPU': 3.3})
    assert read(os.path.join(driver, '1-0040', 'iio:device0', 'in_power1_input')) == '3300'
    assert read(os.path.join(driver, '1-0040', 'iio:device0', 'in_current1_input')) == '660'
    with pytest.raises(KeyError):
        fs.set_ina3221_iio_rails(root, {'GPU2': 1.0})
    hwmon_driver = fs.make_ina3221_hwmon_tree(root, rails_w=[('VDD_IN', 5.0)], voltage_v=19.0, devices=['1-0040'])
    hwmon = os.path.join(hwmon_driver, '1-0040', 'hwmon', 'hwmon0')
    assert read(os.path.join(hwmon, 'in1_label')) == 'VDD_IN' and read(os.path.join(hwmon, 'in1_input')) == '19000'
    ina260 = fs.make_ina260_hwmon_tree(root, power_w=7.5, voltage_v=15.0)
    assert read(os.path.join(ina260, '1-0045', 'hwmon', 'hwmon1', 'power1_input')) == '7500000'


def test_too_many_rails_for_the_devices_is_an_error(tmp_path):
    with pytest.raises(ValueError, match='do not fit'):
        fs.make_ina3221_iio_tree(str(tmp_path), rails_w=[('R%d' % i, 1.0) for i in range(4)], devices=['1-0040'])


def test_fake_ina260_bus_speaks_little_endian_words():
    bus = fs.FakeIna260Bus(address=0x40, voltage_v=12.0, current_a=-0.5)
    assert bus.read_word_data(0x40, 0xFE) == 0x4954          # 0x5449 with its bytes swapped
    assert bus.read_word_data(0x40, 0x02) == 0x8025          # 12 V = 9600 = 0x2580
    with pytest.raises(OSError):
        bus.read_word_data(0x41, 0x02)
    bus.fail_reads(2)
    for _ in range(2):
        with pytest.raises(OSError):
            bus.read_word_data(0x40, 0x02)
    assert bus.read_word_data(0x40, 0x02) == 0x8025
