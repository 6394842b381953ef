"""nvpmodel.conf parsing and NvpModel against a fake nvpmodel executable."""
import os
import stat
import sys
import time

import pytest

from pecc_ros1.testing import fake_sysfs as fs
from pecc_ros1.hardware.cpufreq import CpuFreq
from pecc_ros1.hardware.nvpmodel import (NvpModel, NvpModelCpuFreq, NvpModelError, NvpModeState,
                                         load_nvpmodel_conf, parse_nvpmodel_conf)


@pytest.fixture
def rig(tmp_path):
    """A Xavier cpufreq tree, its nvpmodel.conf and a fake nvpmodel that applies modes to the tree."""
    cpu_root = fs.make_xavier_cpufreq_tree(str(tmp_path / 'sys'))
    conf = fs.write_xavier_nvpmodel_conf(str(tmp_path / 'nvpmodel.conf'))
    script = fs.make_fake_nvpmodel(str(tmp_path / 'bin'), conf, cpu_root=cpu_root, initial_mode=0)
    return cpu_root, conf, script


def scripted_command(tmp_path, output, status=0, name='nvpmodel_scripted'):
    """A command that prints output and exits with status, whatever its arguments."""
    path = str(tmp_path / name)
    with open(path, 'w') as handle:
        handle.write('#!%s\nimport sys\nsys.stdout.write(%r)\nsys.exit(%d)\n' % (sys.executable, output, status))
    os.chmod(path, os.stat(path).st_mode | stat.S_IXUSR)
    return path


def modes_by_id(text):
    modes, default_id = parse_nvpmodel_conf(text)
    return {mode.mode_id: mode for mode in modes}, default_id


# ---------------------------------------------------------------------- parsing
def test_parses_the_xavier_conf():
    modes, default_id = modes_by_id(fs.xavier_nvpmodel_conf(default_mode=2))
    assert default_id == 2
    assert sorted(modes) == list(range(7))
    assert modes[0].name == 'MAXN' and modes[0].cpu_max_freq_hz == float('inf') and modes[0].online_cores == 8
    assert modes[1].cpu_max_freq_hz == 1.2e9 and modes[1].online_cores == 2
    assert modes[4].cpu_max_freq_hz == 1.45e9 and modes[4].online_cores == 6
    assert modes[6].cpu_max_freq_hz == 2.1e9 and modes[6].online_cores == 2


def test_only_cpu_clocks_set_the_cap_and_the_largest_cap_wins():
    text = '\n'.join([
        '< POWER_MODEL ID=3 NAME=MIXED >',
        'CPU_ONLINE CORE_0 1', 'CPU_ONLINE CORE_1 0',
        'CPU_A 57_0 junk',                   # not a 3-field frequency line we care about
        'CPU_A57_0 MAX_FREQ 1100000', 'CPU_A57_1 MAX_FREQ 1300000', 'GPU MAX_FREQ 900000000',
        'CPU_A57_0 MIN_FREQ 500000',
        '# PARAM declared after the mode that uses it',
        '< PARAM TYPE=CLOCK NAME=GPU >', 'MAX_FREQ /sys/devices/gpu.0/devfreq/max_freq',
        '< PARAM TYPE=CLOCK NAME=CPU_A57_1 >', 'MAX_FREQ /sys/devices/system/cpu/cpu4/cpufreq/scaling_max_freq',
    ])
    modes, default_id = modes_by_id(text)
    assert default_id is None
    assert modes[3].cpu_max_freq_hz == 1.3e9 and modes[3].online_cores == 1


def test_a_declared_non_cpufreq_clock_named_cpu_is_not_a_cpu_cap():
    text = ('< PARAM TYPE=CLOCK NAME=CPU_EMC >\nMAX_FREQ /sys/kernel/emc_cap\n'
            '< POWER_MODEL ID=0 NAME=A >\nCPU_EMC MAX_FREQ 1600000\n')
    modes, _ = modes_by_id(text)
    assert modes[0].cpu_max_freq_hz is None and modes[0].online_cores is None


@pytest.mark.parametrize('text, message', [
    ('< POWER_MODEL ID=zero NAME=A >\n', r'<text>:1: POWER_MODEL ID'),
    ('< POWER_MODEL ID=0 NAME=A >\n< POWER_MODEL ID=0 NAME=B >\n', 'appears twice'),
    ('< POWER_MODEL NAME=A >\n', 'needs ID= and NAME='),
    ('< POWER_MODEL ID=0 NAME=A >\nCPU_DENVER_0 MAX_FREQ {cpu_clock}\n', r'<text>:2: CPU_DENVER_0 MAX_FREQ'),
    ('< POWER_MODEL ID=0 NAME=A >\nCPU_DENVER_0 MAX_FREQ -5\n', 'kHz or -1'),
    ('< POWER_MODEL ID=0 NAME=A >\nCPU_ONLINE CORE_0 yes\n', 'CPU_ONLINE CORE_0'),
    ('# nothing here\n', 'no < POWER_MODEL'),
])
def test_bad_conf_lines_are_errors_naming_the_line(text, message):
    with pytest.raises(NvpModelError, match=message):
        parse_nvpmodel_conf(text)


def test_missing_conf_is_an_error_naming_it(tmp_path):
    missing = str(tmp_path / 'nvpmodel.conf')
    with pytest.raises(NvpModelError, match=missing):
        load_nvpmodel_conf(missing)
    with pytest.raises(NvpModelError, match=missing):
        NvpModel(missing, command='true')


# ---------------------------------------------------------------------- choosing a mode for f
def test_derived_mapping_resolves_caps_to_the_cpufreq_table(rig):
    cpu_root, conf, script = rig
    nvp = NvpModel(conf, command=script, cpufreq_root=cpu_root)
    # 1.2 GHz runs at 1190.4 MHz (mode 3: 8 cores beats modes 1 and 2); no cap = the table's top.
    assert nvp.available_frequencies_hz() == [1190.4e6, 1420.8e6, 1728.0e6, 2035.2e6, 2265.6e6]
    assert nvp.mode_for(1190.4e6) == (3, 1190.4e6)
    assert nvp.mode_for(1190.5e6) == (4, 1420.8e6)
    assert nvp.mode_for(0.5e9) == (3, 1190.4e6)
    assert nvp.mode_for(1.5e9) == (5, 1728.0e6)
    assert nvp.mode_for(2.2656e9) == (0, 2265.6e6)
    assert nvp.mode_for(9e9) == (0, 2265.6e6)
    assert nvp.snap(2.0e9) == 2035.2e6


def test_without_a_table_caps_are_raw_and_uncapped_modes_unused(rig):
    _, conf, script = rig
    nvp = NvpModel(conf, command=script, cpufreq_root=None)
    assert nvp.available_frequencies_hz() == [1.2e9, 1.45e9, 1.78e9, 2.1e9]
    assert nvp.mode_for(5e9) == (6, 2.1e9)


def test_an_unreadable_cpufreq_root_falls_back_to_raw_caps(rig, tmp_path):
    _, conf, script = rig
    nvp = NvpModel(conf, command=script, cpufreq_root=str(tmp_path / 'nowhere'))
    assert nvp.available_frequencies_hz()[0] == 1.2e9


def test_explicit_mapping_from_parameters(rig):
    cpu_root, conf, script = rig
    nvp = NvpModel(conf, command=script, mode_for_f_hz={'1113600000': 1, 2265600000.0: '0'}, cpufreq_root=cpu_root)
    assert nvp.available_frequencies_hz() == [1113.6e6, 2265.6e6]
    assert nvp.mode_for(1e9) == (1, 1113.6e6)
    assert nvp.mode_for(1.2e9) == (0, 2265.6e6)


@pytest.mark.parametrize('mapping, message', [
    ({1e9: 9}, 'mode 9 is not in'),
    ({'fast': 1}, 'expected f_hz: mode id'),
    ({-1.0: 1}, 'finite and positive'),
])
def test_bad_explicit_mappings_are_rejected(rig, mapping, message):
    _, conf, script = rig
    with pytest.raises(NvpModelError, match=message):
        NvpModel(conf, command=script, mode_for_f_hz=mapping)


def test_a_conf_without_cpu_caps_cannot_set_frequencies(tmp_path):
    conf = str(tmp_path / 'nvpmodel.conf')
    with open(conf, 'w') as handle:
        handle.write('< POWER_MODEL ID=0 NAME=GPU_ONLY >\nGPU MAX_FREQ 900000000\n')
    with pytest.raises(NvpModelError, match='no mode with a usable CPU cap'):
        NvpModel(conf, command='true', cpufreq_root=None)


@pytest.mark.parametrize('bad', [float('nan'), 0.0, -2e9, 'max'])
def test_invalid_frequencies_are_rejected(rig, bad):
    _, conf, script = rig
    with pytest.raises(NvpModelError, match='finite positive'):
        NvpModel(conf, command=script).mode_for(bad)


# ---------------------------------------------------------------------- running nvpmodel
def test_query_parses_name_and_id(rig):
    _, conf, script = rig
    assert NvpModel(conf, command=script).query() == NvpModeState(0, 'MAXN')


def test_query_without_an_id_line_finds_the_mode_by_name(rig, tmp_path):
    _, conf, _ = rig
    command = scripted_command(tmp_path, 'NV Fan Mode:cool\nNV Power Mode: MODE_30W_4CORE\n')
    assert NvpModel(conf, command=command, cpufreq_root=None).query() == NvpModeState(5, 'MODE_30W_4CORE')


def test_set_frequency_switches_mode_and_restore_switches_back(rig):
    cpu_root, conf, script = rig
    nvp = NvpModel(conf, command=script, cpufreq_root=cpu_root)
    assert nvp.set_frequency(1.6e9) == 1728.0e6
    assert fs.fake_nvpmodel_mode(script) == 5
    assert fs.effective_frequency_hz(cpu_root) == 1728.0e6       # the fake applied the mode's cap
    fs.sync_cur_freq(cpu_root)                                    # what the kernel does on its own
    assert nvp.current_frequency_hz() == 1728.0e6 == nvp.cap_frequency_hz()
    assert nvp.set_frequency(1.0e9) == 1190.4e6
    nvp.restore()
    assert fs.fake_nvpmodel_mode(script) == 0
    assert ['-m', '5', '-f', conf] in fs.fake_nvpmodel_calls(script)     # -f: the conf that was parsed
    assert fs.fake_nvpmodel_calls(script)[-2:] == [['-m', '0', '-f', conf], ['-q']]    # restore, then its check


def test_snapshot_and_restore_an_explicit_state(rig):
    _, conf, script = rig
    nvp = NvpModel(conf, command=script, verify=False)
    nvp.set_mode(2)
    saved = nvp.snapshot()
    assert saved == NvpModeState(2, 'MODE_15W')
    nvp.set_mode(6)
    nvp.restore(saved)
    assert fs.fake_nvpmodel_mode(script) == 2


def test_command_as_an_argument_list(rig):
    _, conf, script = rig
    nvp = NvpModel(conf, command=[sys.executable, script], verify=False)
    nvp.set_mode(4)
    assert fs.fake_nvpmodel_mode(script) == 4


def test_nvpm_error_with_exit_status_zero_is_an_error(rig):
    _, conf, script = rig
    nvp = NvpModel(conf, command=script)
    fs.set_fake_nvpmodel_behaviour(script, 'nvpm_error')
    with pytest.raises(NvpModelError, match='-m 3 -f .*: failed .*NVPM ERROR'):
        nvp.set_frequency(1.1e9)
    assert fs.fake_nvpmodel_mode(script) == 0


def test_non_zero_exit_status_is_an_error(rig):
    _, conf, script = rig
    fs.set_fake_nvpmodel_behaviour(script, 'fail')
    with pytest.raises(NvpModelError, match=r'exit status 1.*simulated failure'):
        NvpModel(conf, command=script).query()


def test_unparsable_query_output_is_an_error(rig):
    _, conf, script = rig
    fs.set_fake_nvpmodel_behaviour(script, 'garbage')
    with pytest.raises(NvpModelError, match='something unexpected'):
        NvpModel(conf, command=script).query()


def test_a_hanging_nvpmodel_times_out(rig):
    _, conf, script = rig
    fs.set_fake_nvpmodel_behaviour(script, 'hang')
    started = time.monotonic()
    with pytest.raises(NvpModelError, match='no answer within 0.5 s'):
        NvpModel(conf, command=script, timeout_s=0.5).query()
    assert time.monotonic() - started < 5.0


def test_a_missing_command_is_an_error_naming_it(rig, tmp_path):
    _, conf, _ = rig
    missing = str(tmp_path / 'no_nvpmodel')
    with pytest.raises(NvpModelError, match='%s -q: cannot run' % missing):
        NvpModel(conf, command=missing).query()


def test_a_mode_that_does_not_take_is_detected(rig, tmp_path):
    _, conf, _ = rig
    command = scripted_command(tmp_path, 'NV Power Mode: MAXN\n0\n')    # -m "succeeds", -q still says MAXN
    with pytest.raises(NvpModelError, match='still 0 MAXN'):
        NvpModel(conf, command=command).set_mode(6)


def test_unknown_mode_is_rejected_without_running_nvpmodel(rig):
    _, conf, script = rig
    with pytest.raises(NvpModelError, match='mode 42 is not in'):
        NvpModel(conf, command=script).set_mode(42)
    assert fs.fake_nvpmodel_calls(script) == []


# ---------------------------------------------------------------------- modes that need a reboot
# Trimmed from the AGX Xavier's nvpmodel_t194.conf as `nvpmodel -p --verbose` prints it (jetson_stats
# tests/nvpmodel, show_verbose_xavier): MODE_10W gates GPU TPCs (TPC_PG_MASK 5), the other modes 0.
XAVIER_TPC_CONF = """
< PARAM TYPE=FILE NAME=TPC_POWER_GATING >
TPC_PG_MASK /sys/devices/gpu.0/tpc_pg_mask
< PARAM TYPE=CLOCK NAME=CPU_DENVER_0 >
MAX_FREQ /sys/devices/system/cpu/cpu0/cpufreq/scaling_max_freq
< POWER_MODEL ID=0 NAME=MAXN >
CPU_ONLINE CORE_0 1
CPU_ONLINE CORE_1 1
TPC_POWER_GATING TPC_PG_MASK 0
CPU_DENVER_0 MIN_FREQ 1200000
CPU_DENVER_0 MAX_FREQ 2147483647
GPU MAX_FREQ 2147483647
EMC MAX_FREQ 0
< POWER_MODEL ID=1 NAME=MODE_10W >
CPU_ONLINE CORE_0 1
CPU_ONLINE CORE_1 0
TPC_POWER_GATING TPC_PG_MASK 5
CPU_DENVER_0 MIN_FREQ 1200000
CPU_DENVER_0 MAX_FREQ 1200000
GPU MAX_FREQ 520000000
EMC MAX_FREQ 1065600000
< POWER_MODEL ID=2 NAME=MODE_15W >
CPU_ONLINE CORE_0 1
CPU_ONLINE CORE_1 1
TPC_POWER_GATING TPC_PG_MASK 0
CPU_DENVER_0 MIN_FREQ 1200000
CPU_DENVER_0 MAX_FREQ 1200000
GPU MAX_FREQ 670000000
EMC MAX_FREQ 1331200000
< POWER_MODEL ID=6 NAME=MODE_30W_2CORE >
CPU_ONLINE CORE_0 1
CPU_ONLINE CORE_1 0
TPC_POWER_GATING TPC_PG_MASK 0
CPU_DENVER_0 MIN_FREQ 1200000
CPU_DENVER_0 MAX_FREQ 2100000
< PM_CONFIG DEFAULT=2 >
"""
REBOOT_PROMPT = ('NVPM WARN: Reboot required for changing to this power mode: 1\n'
                 'NVPM WARN: DO YOU WANT TO REBOOT NOW? enter YES/yes to confirm:\n')


@pytest.fixture
def tpc_rig(tmp_path):
    cpu_root = fs.make_xavier_cpufreq_tree(str(tmp_path / 'sys'))
    conf = str(tmp_path / 'nvpmodel_t194.conf')
    with open(conf, 'w') as handle:
        handle.write(XAVIER_TPC_CONF)
    script = fs.make_fake_nvpmodel(str(tmp_path / 'bin'), conf, cpu_root=cpu_root, initial_mode=2)
    return cpu_root, conf, script


def test_the_tpc_mask_and_the_other_clocks_are_parsed_per_mode():
    modes, _ = modes_by_id(XAVIER_TPC_CONF)
    assert [modes[i].tpc_pg_mask for i in (0, 1, 2, 6)] == [0, 5, 0, 0]
    assert modes[0].cpu_max_freq_hz == float('inf')          # 2147483647 is -1 as nvpmodel -p prints it
    assert modes[1].cpu_min_freq_hz == 1.2e9 and modes[1].online_cores == 1
    assert modes[1].other_clocks == {'GPU MAX_FREQ': 520000000, 'EMC MAX_FREQ': 1065600000}
    assert 'TPC mask 5' in modes[1].describe() and '1 cores online' in modes[1].describe()


def test_modes_with_another_tpc_mask_are_left_out_and_named(tpc_rig, caplog):
    cpu_root, conf, script = tpc_rig
    nvp = NvpModel(conf, command=script, cpufreq_root=cpu_root)
    assert nvp.reboot_modes == [1]
    assert 'modes 1 MODE_10W are not used' in caplog.text
    assert 1 not in [mode_id for _, mode_id in nvp._choices]
    assert nvp.mode_for(1.1e9)[0] == 2
    with pytest.raises(NvpModelError, match='mode 1 MODE_10W: needs a reboot'):
        nvp.set_mode(1)
    assert ['-m', '1', '-f', conf] not in fs.fake_nvpmodel_calls(script)


def test_an_explicit_mapping_to_a_reboot_mode_is_left_out(tpc_rig):
    cpu_root, conf, script = tpc_rig
    nvp = NvpModel(conf, command=script, cpufreq_root=cpu_root, mode_for_f_hz={1.19e9: 1, 2.1e9: 6})
    assert nvp.available_frequencies_hz() == [2.1e9]
    with pytest.raises(NvpModelError, match='modes needing a reboot: \\[1\\]'):
        NvpModel(conf, command=script, cpufreq_root=cpu_root, mode_for_f_hz={1.19e9: 1})


def test_equal_masks_need_no_query_at_start(rig):
    _, conf, script = rig
    NvpModel(conf, command=script)
    assert fs.fake_nvpmodel_calls(script) == []


@pytest.mark.parametrize('status', [0, 1])
def test_a_reboot_prompt_is_a_failed_write_whatever_the_exit_status(tmp_path, status):
    conf = str(tmp_path / 'nvpmodel.conf')
    with open(conf, 'w') as handle:
        handle.write(fs.xavier_nvpmodel_conf())
    command = scripted_command(tmp_path, REBOOT_PROMPT, status=status)
    nvp = NvpModel(conf, command=command, cpufreq_root=None, verify=False)
    nvp._initial = NvpModeState(2, 'MODE_15W')
    with pytest.raises(NvpModelError, match='asks for a reboot.*Reboot required for changing to this power mode'):
        nvp.set_mode(1)
    with pytest.raises(NvpModelError, match='asks for a reboot'):
        nvp.restore()


def test_the_prompt_is_never_answered_stdin_is_closed(tmp_path):
    conf = str(tmp_path / 'nvpmodel.conf')
    with open(conf, 'w') as handle:
        handle.write(fs.xavier_nvpmodel_conf())
    path = str(tmp_path / 'nvpmodel_prompting')
    with open(path, 'w') as handle:   # prints the prompt, then switches only if it reads YES
        handle.write('#!%s\nimport sys\nsys.stdout.write(%r)\nsys.stdout.flush()\n'
                     'answer = sys.stdin.readline()\nopen(%r, "w").write(answer or "<eof>")\n'
                     % (sys.executable, REBOOT_PROMPT, str(tmp_path / 'answer')))
    os.chmod(path, os.stat(path).st_mode | stat.S_IXUSR)
    nvp = NvpModel(conf, command=path, cpufreq_root=None, verify=False, timeout_s=5.0)
    nvp._initial = NvpModeState(2, 'MODE_15W')
    with pytest.raises(NvpModelError, match='asks for a reboot'):
        nvp.set_mode(1)
    assert open(str(tmp_path / 'answer')).read() == '<eof>'


def test_a_non_default_conf_is_passed_with_f(tpc_rig):
    cpu_root, conf, script = tpc_rig
    NvpModel(conf, command=script, cpufreq_root=cpu_root).set_mode(6)
    assert ['-m', '6', '-f', conf] in fs.fake_nvpmodel_calls(script)
    assert fs.fake_nvpmodel_mode(script) == 6


def test_one_cpu_line_with_max_freq_0_is_ignored_not_fatal(caplog):
    text = XAVIER_TPC_CONF.replace('CPU_DENVER_0 MAX_FREQ 2100000',
                                   'CPU_DENVER_0 MAX_FREQ 2100000\nCPU_DENVER_1 MAX_FREQ 0')
    modes, _ = modes_by_id(text)
    assert modes[6].cpu_max_freq_hz == 2.1e9
    assert 'CPU_DENVER_1 MAX_FREQ 0 is not a CPU cap; line ignored' in caplog.text
    only_zero, _ = modes_by_id('< POWER_MODEL ID=0 NAME=A >\nCPU_DENVER_0 MAX_FREQ 0\n')
    assert only_zero[0].cpu_max_freq_hz is None


# ---------------------------------------------------------------------- what a mode does
def policy_file(cpu_root, policy, name):
    with open(os.path.join(cpu_root, 'cpufreq', policy, name)) as handle:
        return handle.read().strip()


def test_status_reports_the_mode_the_cores_online_and_the_measured_frequency(rig):
    cpu_root, conf, script = rig
    nvp = NvpModel(conf, command=script, cpufreq_root=cpu_root)
    nvp.set_frequency(1.6e9)                                      # -> MODE_30W_4CORE: 4 cores, 1.78 GHz cap
    for policy in ('policy0', 'policy2'):                         # the governor runs below the cap
        with open(os.path.join(cpu_root, 'cpufreq', policy, 'scaling_cur_freq'), 'w') as handle:
            handle.write('1190400\n')
    status = nvp.status()
    assert (status.mode_id, status.name, status.online_cpus) == (5, 'MODE_30W_4CORE', [0, 1, 2, 3])
    assert status.cur_freq_hz == 1190.4e6 and status.cap_hz == 1728.0e6
    assert nvp.current_frequency_hz() == 1190.4e6                  # measured, not the cap
    assert status.describe() == ('nvpmodel mode 5 MODE_30W_4CORE: 4 cores online (0,1,2,3), running 1.19 GHz '
                                 '(scaling_cur_freq), cap 1.728 GHz')
    assert status.as_dict()['cores_online'] == 4


def test_the_modes_the_map_picks_change_the_cores_online(rig):
    """On the AGX Xavier the derived map's caps come with 8, 6, 4, 2 and 8 cores: not one knob."""
    cpu_root, conf, script = rig
    nvp = NvpModel(conf, command=script, cpufreq_root=cpu_root)
    cores = [nvp.modes[mode_id].online_cores for _, mode_id in nvp._choices]
    assert cores == [8, 6, 4, 2, 8]
    nvp.set_frequency(2.0e9)
    assert nvp.status().online_cpus == [0, 1]


def test_without_a_cpufreq_tree_the_frequency_is_not_made_up(rig):
    _, conf, script = rig
    nvp = NvpModel(conf, command=script, cpufreq_root=None, mode_for_f_hz={1.2e9: 2})
    nvp.set_frequency(1.2e9)
    status = nvp.status()
    assert status.cur_freq_hz is None and status.online_cpus is None and status.cap_hz == 1.2e9
    with pytest.raises(NvpModelError, match='no cpufreq tree to measure'):
        nvp.current_frequency_hz()


def test_combined_backend_enters_maxn_once_and_cpufreq_pins_every_policy(rig):
    cpu_root, conf, script = rig
    fs.set_fake_nvpmodel_behaviour(script, 'ok')
    NvpModel(conf, command=script, cpufreq_root=cpu_root).set_mode(2)   # a stock robot: MODE_15W, 4 cores
    nvp = NvpModel(conf, command=script, cpufreq_root=cpu_root)
    combined = NvpModelCpuFreq(nvp, CpuFreq(cpu_root))
    assert combined.maxn.name == 'MAXN'
    assert combined.set_frequency(1.5e9) == 1497.6e6
    assert fs.fake_nvpmodel_mode(script) == 0
    assert nvp.status().online_cpus == list(range(8))
    assert fs.effective_policy_frequencies_hz(cpu_root) == {
        os.path.join(cpu_root, 'cpufreq', p): 1497.6e6 for p in ('policy0', 'policy2', 'policy4', 'policy6')}
    calls = len(fs.fake_nvpmodel_calls(script))
    assert combined.set_frequency(1.0e9) == 1036.8e6              # below MAXN's 1.2 GHz floor: widened
    assert len([c for c in fs.fake_nvpmodel_calls(script)[calls:] if '-m' in c]) == 0
    combined.restore()
    assert fs.fake_nvpmodel_mode(script) == 2
    assert [policy_file(cpu_root, p, 'scaling_governor') for p in ('policy0', 'policy4')] == ['schedutil'] * 2
    assert policy_file(cpu_root, 'policy0', 'scaling_max_freq') == '1200000'


def test_combined_backend_needs_an_uncapped_mode(tmp_path):
    conf = str(tmp_path / 'nvpmodel.conf')
    with open(conf, 'w') as handle:
        handle.write('< POWER_MODEL ID=0 NAME=CAPPED >\nCPU_DENVER_0 MAX_FREQ 1200000\n')
    cpu_root = fs.make_xavier_cpufreq_tree(str(tmp_path / 'sys'))
    with pytest.raises(NvpModelError, match='no mode with an uncapped CPU'):
        NvpModelCpuFreq(NvpModel(conf, command='true', cpufreq_root=cpu_root), CpuFreq(cpu_root))


def test_the_actuator_builds_the_combined_backend_and_reports_what_runs(rig):
    from pecc_ros1.actuators.frequency import FrequencyActuator, make_frequency_backend
    cpu_root, conf, script = rig
    NvpModel(conf, command=script, cpufreq_root=cpu_root).set_mode(2)
    backend = make_frequency_backend('nvpmodel_cpufreq', cpufreq_root=cpu_root, nvpmodel_conf=conf,
                                     nvpmodel_command=script)
    assert isinstance(backend, NvpModelCpuFreq)
    actuator = FrequencyActuator(backend, 'nvpmodel_cpufreq')
    actuator.start()
    assert actuator.state()['backend_status'].startswith('nvpmodel mode 2 MODE_15W: 4 cores online')
    actuator.request(1.5e9)
    assert actuator.wait_idle(10.0)
    fs.sync_cur_freq(cpu_root)
    actuator._refresh_status()
    assert actuator.state()['backend_status'] == ('nvpmodel mode 0 MAXN: 8 cores online (0,1,2,3,4,5,6,7), '
                                                  'running 1.498 GHz (scaling_cur_freq), cap 2.266 GHz')
    assert actuator.shutdown(10.0)
    assert fs.fake_nvpmodel_mode(script) == 2
