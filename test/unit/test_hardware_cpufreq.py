"""CpuFreq on fake Xavier cpufreq trees: discovery, tables, pinning, write order, restore, faults."""
import errno
import os

import pytest
from hypothesis import given, settings, HealthCheck
from hypothesis import strategies as st

from pecc_ros1.hardware import _sysfs
from pecc_ros1.testing import fake_sysfs as fs
from pecc_ros1.hardware.cpufreq import (CpuFreq, CpuFreqError, CpuFreqPermissionError, CpuFreqSnapshot,
                                        SnapshotFormatError, discover_policy_dirs)

XAVIER_HZ = [khz * 1000.0 for khz in fs.XAVIER_CARMEL_FREQUENCIES_KHZ]
POLICIES = ('policy0', 'policy2', 'policy4', 'policy6')


@pytest.fixture
def cpu_root(tmp_path):
    return fs.make_xavier_cpufreq_tree(str(tmp_path))


def read(cpu_root, policy, name):
    with open(os.path.join(cpu_root, 'cpufreq', policy, name)) as handle:
        return handle.read().strip()


def write(cpu_root, policy, name, value):
    with open(os.path.join(cpu_root, 'cpufreq', policy, name), 'w') as handle:
        handle.write('%s\n' % value)


def limits_khz(cpu_root, policy):
    return int(read(cpu_root, policy, 'scaling_min_freq')), int(read(cpu_root, policy, 'scaling_max_freq'))


class StrictKernel(object):
    """Wraps _sysfs.write_text like a 4.9 kernel: a limit write that would make min > max fails EINVAL."""

    def __init__(self, monkeypatch):
        self.writes = []
        self._real = _sysfs.write_text
        monkeypatch.setattr(_sysfs, 'write_text', self)

    def __call__(self, path, text):
        name = os.path.basename(path)
        directory = os.path.dirname(path)
        if name in ('scaling_min_freq', 'scaling_max_freq'):
            with open(os.path.join(directory, 'scaling_min_freq')) as handle:
                low = int(handle.read())
            with open(os.path.join(directory, 'scaling_max_freq')) as handle:
                high = int(handle.read())
            low, high = (int(text), high) if name == 'scaling_min_freq' else (low, int(text))
            if low > high:
                raise OSError(errno.EINVAL, 'Invalid argument', path)
        self.writes.append((os.path.basename(directory), name, text))
        self._real(path, text)


def fail_writes(monkeypatch, error_number, matching):
    real = _sysfs.write_text

    def failing(path, text):
        if matching in path:
            raise OSError(error_number, os.strerror(error_number), path)
        real(path, text)
    monkeypatch.setattr(_sysfs, 'write_text', failing)


# ---------------------------------------------------------------------- discovery
def test_discovers_the_four_xavier_policies_in_numeric_order(cpu_root):
    cpufreq = CpuFreq(cpu_root)
    assert [os.path.basename(p) for p in cpufreq.policy_dirs] == list(POLICIES)


def test_policy_numbers_sort_numerically_not_as_text(tmp_path):
    cpu_root = fs.make_xavier_cpufreq_tree(str(tmp_path), policy_cpus={2: (2,), 10: (10,), 0: (0, 1)})
    assert [os.path.basename(p) for p in discover_policy_dirs(cpu_root)] == ['policy0', 'policy2', 'policy10']


def test_falls_back_to_per_cpu_directories_without_policy_dirs(tmp_path):
    cpu_root = fs.make_xavier_cpufreq_tree(str(tmp_path), with_policy_dirs=False)
    dirs = CpuFreq(cpu_root).policy_dirs
    assert [os.path.relpath(p, cpu_root) for p in dirs] == ['cpu0/cpufreq', 'cpu2/cpufreq', 'cpu4/cpufreq',
                                                            'cpu6/cpufreq']


def test_per_cpu_links_to_one_directory_count_once(tmp_path):
    cpu_root = fs.make_xavier_cpufreq_tree(str(tmp_path), policy_cpus={0: (0,)}, with_policy_dirs=False)
    os.makedirs(os.path.join(cpu_root, 'cpu1'))
    os.symlink(os.path.join('..', 'cpu0', 'cpufreq'), os.path.join(cpu_root, 'cpu1', 'cpufreq'))
    assert [os.path.relpath(p, cpu_root) for p in CpuFreq(cpu_root).policy_dirs] == ['cpu0/cpufreq']


def test_missing_root_is_an_error_naming_it(tmp_path):
    missing = str(tmp_path / 'no' / 'cpu')
    with pytest.raises(CpuFreqError, match=missing):
        CpuFreq(missing)


def test_root_without_cpufreq_is_an_error(tmp_path):
    with pytest.raises(CpuFreqError, match='no cpufreq policy'):
        CpuFreq(str(tmp_path))


def test_unknown_method_is_rejected(cpu_root):
    with pytest.raises(CpuFreqError, match='method'):
        CpuFreq(cpu_root, method='turbo')


# ---------------------------------------------------------------------- tables and snapping
def test_available_frequencies_are_read_and_converted_to_hz(cpu_root):
    assert CpuFreq(cpu_root).available_frequencies_hz() == XAVIER_HZ
    assert len(XAVIER_HZ) == 29 and XAVIER_HZ[0] == 115.2e6 and XAVIER_HZ[-1] == 2265.6e6


def test_the_table_is_read_from_the_file_not_assumed(cpu_root):
    for policy in POLICIES:
        write(cpu_root, policy, 'scaling_available_frequencies', '300000 600000 900000 ')
    cpufreq = CpuFreq(cpu_root)
    assert cpufreq.available_frequencies_hz() == [300e6, 600e6, 900e6]
    assert cpufreq.set_frequency(2e9) == 900e6
    assert read(cpu_root, 'policy6', 'scaling_setspeed') == '900000'


def test_without_a_table_the_cpuinfo_bounds_are_used(tmp_path):
    cpu_root = fs.make_xavier_cpufreq_tree(str(tmp_path), with_frequency_table=False)
    cpufreq = CpuFreq(cpu_root)
    assert not cpufreq.has_frequency_table()
    assert cpufreq.available_frequencies_hz() == [115.2e6, 2265.6e6]
    assert cpufreq.snap(1.5e9) == 1.5e9
    assert cpufreq.snap(5e9) == 2265.6e6 and cpufreq.snap(1e6) == 115.2e6


def test_snap_picks_the_nearest_and_the_lower_on_a_tie(cpu_root):
    cpufreq = CpuFreq(cpu_root)
    assert cpufreq.snap(1.5e9) == 1497.6e6
    assert cpufreq.snap(1113.6e6 + 38.4e6) == 1113.6e6        # exactly between 1113.6 and 1190.4 MHz
    assert cpufreq.snap(1113.6e6 + 38.5e6) == 1190.4e6
    assert cpufreq.snap(9e9) == 2265.6e6 and cpufreq.snap(1.0) == 115.2e6


@pytest.mark.parametrize('bad', [float('nan'), float('inf'), 0.0, -1e9, 'fast', None])
def test_invalid_frequencies_are_rejected(cpu_root, bad):
    cpufreq = CpuFreq(cpu_root)
    with pytest.raises(CpuFreqError, match='frequency'):
        cpufreq.set_frequency(bad)
    with pytest.raises(CpuFreqError):
        cpufreq.snap(bad)


def test_garbage_table_is_an_error_naming_the_file(cpu_root):
    write(cpu_root, 'policy0', 'scaling_available_frequencies', '115200 fast 2265600')
    with pytest.raises(CpuFreqError, match='policy0/scaling_available_frequencies'):
        CpuFreq(cpu_root).available_frequencies_hz()


def test_empty_table_is_an_error(cpu_root):
    write(cpu_root, 'policy0', 'scaling_available_frequencies', '')
    with pytest.raises(CpuFreqError, match='empty'):
        CpuFreq(cpu_root).available_frequencies_hz()


# ---------------------------------------------------------------------- userspace method
def test_userspace_pins_every_policy_with_setspeed(cpu_root):
    cpufreq = CpuFreq(cpu_root, method='userspace')
    assert cpufreq.set_frequency(1.5e9) == 1497.6e6
    for policy in POLICIES:
        assert read(cpu_root, policy, 'scaling_governor') == 'userspace'
        assert read(cpu_root, policy, 'scaling_setspeed') == '1497600'
    assert fs.effective_frequency_hz(cpu_root) == 1497.6e6
    fs.sync_cur_freq(cpu_root)
    assert cpufreq.current_frequency_hz() == 1497.6e6


def test_userspace_widens_limits_that_would_clamp_the_set_speed(cpu_root):
    for policy in POLICIES:     # nvpmodel MAXN leaves a 1.2 GHz floor; the paper goes down to 1.1136 GHz
        write(cpu_root, policy, 'scaling_min_freq', 1200000)
        write(cpu_root, policy, 'scaling_max_freq', 1420800)
    cpufreq = CpuFreq(cpu_root)
    assert cpufreq.set_frequency(1113.6e6) == 1113.6e6
    assert limits_khz(cpu_root, 'policy4') == (1113600, 1420800)
    assert fs.effective_frequency_hz(cpu_root) == 1113.6e6
    cpufreq.set_frequency(2265.6e6)
    assert limits_khz(cpu_root, 'policy4') == (1113600, 2265600)
    assert fs.effective_frequency_hz(cpu_root) == 2265.6e6


def test_userspace_governor_missing_from_the_kernel_is_an_error_naming_the_file(cpu_root):
    for policy in POLICIES:
        write(cpu_root, policy, 'scaling_available_governors', 'performance schedutil')
    with pytest.raises(CpuFreqError, match='scaling_available_governors'):
        CpuFreq(cpu_root).set_frequency(1.5e9)


# ---------------------------------------------------------------------- minmax method and ordering
def test_minmax_pins_min_and_max_and_keeps_the_governor(cpu_root):
    cpufreq = CpuFreq(cpu_root, method='minmax')
    assert cpufreq.set_frequency(1.2e9) == 1190.4e6
    for policy in POLICIES:
        assert limits_khz(cpu_root, policy) == (1190400, 1190400)
        assert read(cpu_root, policy, 'scaling_governor') == 'schedutil'
    assert fs.effective_frequency_hz(cpu_root) == 1190.4e6


def test_minmax_raising_writes_max_first_and_lowering_min_first(cpu_root, monkeypatch):
    cpufreq = CpuFreq(cpu_root, method='minmax')
    cpufreq.set_frequency(1190.4e6)
    kernel = StrictKernel(monkeypatch)
    cpufreq.set_frequency(2035.2e6)
    assert [name for policy, name, _ in kernel.writes if policy == 'policy0'] == ['scaling_max_freq',
                                                                                  'scaling_min_freq']
    kernel.writes[:] = []
    cpufreq.set_frequency(729.6e6)
    assert [name for policy, name, _ in kernel.writes if policy == 'policy0'] == ['scaling_min_freq',
                                                                                  'scaling_max_freq']
    assert limits_khz(cpu_root, 'policy6') == (729600, 729600)


khz_entries = st.sampled_from(fs.XAVIER_CARMEL_FREQUENCIES_KHZ)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(start=st.tuples(khz_entries, khz_entries), targets=st.lists(khz_entries, min_size=1, max_size=4),
       method=st.sampled_from(['minmax', 'userspace']))
def test_no_write_ever_makes_min_exceed_max(tmp_path_factory, start, targets, method):
    cpu_root = fs.make_xavier_cpufreq_tree(str(tmp_path_factory.mktemp('cpu')))
    low, high = sorted(start)
    for policy in POLICIES:
        write(cpu_root, policy, 'scaling_min_freq', low)
        write(cpu_root, policy, 'scaling_max_freq', high)
    with pytest.MonkeyPatch.context() as monkeypatch:
        StrictKernel(monkeypatch)          # raises EINVAL (-> CpuFreqError) on a bad order
        cpufreq = CpuFreq(cpu_root, method=method)
        before = cpufreq.snapshot()
        for khz in targets:
            assert cpufreq.set_frequency(khz * 1000.0) == khz * 1000.0
            assert fs.effective_frequency_hz(cpu_root) == khz * 1000.0
        cpufreq.restore()
        assert cpufreq.snapshot() == before


# ---------------------------------------------------------------------- snapshot and restore
def test_restore_puts_back_governor_limits_and_setspeed(tmp_path):
    cpu_root = fs.make_xavier_cpufreq_tree(str(tmp_path), governor='userspace')
    write(cpu_root, 'policy2', 'scaling_setspeed', 806400)
    write(cpu_root, 'policy4', 'scaling_min_freq', 1200000)
    cpufreq = CpuFreq(cpu_root, method='minmax')
    before = cpufreq.snapshot()
    assert before.policies[1].setspeed_hz == 806.4e6 and before.policies[2].min_freq_hz == 1.2e9
    cpufreq.set_frequency(345.6e6)
    assert cpufreq.snapshot() != before
    cpufreq.restore(before)
    assert cpufreq.snapshot() == before
    assert read(cpu_root, 'policy2', 'scaling_setspeed') == '806400'


def test_restore_without_argument_undoes_everything_since_the_first_write(cpu_root):
    cpufreq = CpuFreq(cpu_root, method='userspace')
    cpufreq.restore()                          # nothing written yet: nothing to do
    untouched = cpufreq.snapshot()
    cpufreq.set_frequency(1.1e9)
    cpufreq.set_frequency(2.0e9)
    cpufreq.restore()
    assert cpufreq.snapshot() == untouched
    assert read(cpu_root, 'policy0', 'scaling_governor') == 'schedutil'


def test_snapshot_records_setspeed_only_under_userspace(cpu_root):
    snapshot = CpuFreq(cpu_root).snapshot()
    assert isinstance(snapshot, CpuFreqSnapshot)
    assert [state.governor for state in snapshot.policies] == ['schedutil'] * 4
    assert all(state.setspeed_hz is None for state in snapshot.policies)
    assert snapshot.policies[0].max_freq_hz == 2265.6e6


def test_restore_tries_every_policy_and_then_raises(cpu_root, monkeypatch):
    cpufreq = CpuFreq(cpu_root, method='minmax')
    cpufreq.set_frequency(652.8e6)
    fail_writes(monkeypatch, errno.EIO, 'policy2/')
    with pytest.raises(CpuFreqError, match='policy2/scaling_min_freq'):  # lowering min comes first
        cpufreq.restore()
    for policy in ('policy0', 'policy4', 'policy6'):
        assert limits_khz(cpu_root, policy) == (115200, 2265600)
    assert limits_khz(cpu_root, 'policy2') == (652800, 652800)


# ---------------------------------------------------------------------- offline CPUs
def test_policies_whose_cpus_are_offline_are_skipped(cpu_root):
    fs.set_cpus_online(cpu_root, [0, 1, 2, 3])
    cpufreq = CpuFreq(cpu_root, method='minmax')
    assert [os.path.basename(p) for p in cpufreq.active_policy_dirs()] == ['policy0', 'policy2']
    cpufreq.set_frequency(1497.6e6)
    assert limits_khz(cpu_root, 'policy2') == (1497600, 1497600)
    assert limits_khz(cpu_root, 'policy6') == (115200, 2265600)
    assert len(cpufreq.snapshot().policies) == 2


def test_all_policies_offline_is_an_error(cpu_root):
    fs.set_cpus_online(cpu_root, [])
    with pytest.raises(CpuFreqError, match='offline'):
        CpuFreq(cpu_root).set_frequency(1e9)


def newer_kernel(monkeypatch, cpu_root):
    """Inactive policies answer EBUSY to every file (and affected_cpus is not emptied)."""
    read, write_ = fs.ebusy_for_inactive_policies(cpu_root, _sysfs.read_text, _sysfs.write_text)
    monkeypatch.setattr(_sysfs, 'read_text', read)
    monkeypatch.setattr(_sysfs, 'write_text', write_)


def test_newer_kernels_ebusy_policies_are_inactive_from_related_cpus_and_online(cpu_root, monkeypatch):
    newer_kernel(monkeypatch, cpu_root)
    fs.set_cpus_online(cpu_root, [0, 1, 2, 3], empty_affected_cpus=False)
    cpufreq = CpuFreq(cpu_root, method='minmax')
    assert [os.path.basename(p) for p in cpufreq.active_policy_dirs()] == ['policy0', 'policy2']
    assert cpufreq.online_cpus() == [0, 1, 2, 3]
    assert len(cpufreq.snapshot().policies) == 2
    assert cpufreq.set_frequency(1497.6e6) == 1497.6e6
    assert limits_khz(cpu_root, 'policy2') == (1497600, 1497600)
    assert limits_khz(cpu_root, 'policy4') == (115200, 2265600)
    cpufreq.restore()
    assert limits_khz(cpu_root, 'policy0') == (115200, 2265600)


def test_a_cpu_without_an_online_file_is_online(cpu_root):
    os.remove(os.path.join(cpu_root, 'cpu0', 'online'))
    fs.set_cpus_online(cpu_root, [], empty_affected_cpus=False)
    cpufreq = CpuFreq(cpu_root)
    assert cpufreq.online_cpus() == [0]
    assert [os.path.basename(p) for p in cpufreq.active_policy_dirs()] == ['policy0']


def test_a_policy_going_offline_between_the_check_and_the_write_is_skipped(cpu_root, monkeypatch):
    newer_kernel(monkeypatch, cpu_root)
    cpufreq = CpuFreq(cpu_root, method='minmax')
    real_write = _sysfs.write_text

    def hotplug_during_write(path, text):
        if 'policy6' in path:   # nvpmodel takes cpu6-7 down just now
            fs.set_cpus_online(cpu_root, range(6), empty_affected_cpus=False)
        real_write(path, text)
    monkeypatch.setattr(_sysfs, 'write_text', hotplug_during_write)
    assert cpufreq.set_frequency(1497.6e6) == 1497.6e6
    assert [limits_khz(cpu_root, p) for p in ('policy0', 'policy2', 'policy4')] == [(1497600, 1497600)] * 3
    cpufreq.restore()   # policy6 is down: skipped, not an error
    assert limits_khz(cpu_root, 'policy4') == (115200, 2265600)


def test_ebusy_from_a_policy_whose_cpus_are_online_is_a_failed_write(cpu_root, monkeypatch):
    fail_writes(monkeypatch, errno.EBUSY, 'policy2/scaling_max_freq')
    with pytest.raises(CpuFreqError, match='policy2/scaling_max_freq') as caught:
        CpuFreq(cpu_root, method='minmax').set_frequency(2265.6e6 - 76.8e6 * 28)
    assert caught.value.errno == errno.EBUSY


# ---------------------------------------------------------------------- faults
@pytest.mark.parametrize('error_number', [errno.EACCES, errno.EPERM])
def test_permission_denied_raises_the_permission_subclass_naming_the_file(cpu_root, monkeypatch, error_number):
    fail_writes(monkeypatch, error_number, 'scaling_governor')
    with pytest.raises(CpuFreqPermissionError) as caught:
        CpuFreq(cpu_root).set_frequency(1.5e9)
    assert 'policy0/scaling_governor' in str(caught.value)
    assert isinstance(caught.value, CpuFreqError)


def test_other_write_errors_are_not_permission_errors(cpu_root, monkeypatch):
    fail_writes(monkeypatch, errno.EBUSY, 'scaling_setspeed')
    with pytest.raises(CpuFreqError) as caught:
        CpuFreq(cpu_root).set_frequency(1.5e9)
    assert not isinstance(caught.value, CpuFreqPermissionError)
    assert 'scaling_setspeed' in str(caught.value) and "'1497600'" in str(caught.value)


@pytest.mark.skipif(os.geteuid() == 0, reason='root ignores file modes; the monkeypatched tests cover this')
def test_a_read_only_file_gives_a_permission_error(cpu_root):
    os.chmod(os.path.join(cpu_root, 'cpufreq', 'policy0', 'scaling_max_freq'), 0o444)
    with pytest.raises(CpuFreqPermissionError, match='scaling_max_freq'):
        CpuFreq(cpu_root, method='minmax').set_frequency(2035.2e6)


def test_a_directory_where_a_file_should_be_is_an_error_naming_it(cpu_root):
    path = os.path.join(cpu_root, 'cpufreq', 'policy4', 'scaling_max_freq')
    os.remove(path)
    os.mkdir(path)
    with pytest.raises(CpuFreqError, match='policy4/scaling_max_freq'):
        CpuFreq(cpu_root, method='minmax').set_frequency(1e9)


def test_a_missing_file_is_an_error_naming_it(cpu_root):
    os.remove(os.path.join(cpu_root, 'cpufreq', 'policy6', 'scaling_governor'))
    with pytest.raises(CpuFreqError, match='policy6/scaling_governor'):
        CpuFreq(cpu_root).snapshot()


def test_garbage_in_a_limit_file_is_an_error_naming_it(cpu_root):
    write(cpu_root, 'policy2', 'scaling_min_freq', 'lots')
    with pytest.raises(CpuFreqError, match="policy2/scaling_min_freq.*'lots'"):
        CpuFreq(cpu_root, method='minmax').set_frequency(1e9)


def test_garbage_in_scaling_cur_freq_is_an_error(cpu_root):
    write(cpu_root, 'policy0', 'scaling_cur_freq', '')
    with pytest.raises(CpuFreqError, match='scaling_cur_freq'):
        CpuFreq(cpu_root).current_frequency_hz()


# ---------------------------------------------------------------------- status (issue 15 item 3)
def test_status_reports_the_measured_frequency_and_the_cores_online_not_the_pin(cpu_root):
    backend = CpuFreq(cpu_root)
    backend.set_frequency(XAVIER_HZ[-3])
    write(cpu_root, 'policy0', 'scaling_cur_freq', fs.XAVIER_CARMEL_FREQUENCIES_KHZ[4])  # the kernel throttled
    with open(os.path.join(cpu_root, 'cpu5', 'online'), 'w') as handle:
        handle.write('0\n')
    status = backend.status()
    assert status.cur_freq_hz == XAVIER_HZ[4] != XAVIER_HZ[-3]
    assert (status.cores_online, status.online_cpus) == (7, [0, 1, 2, 3, 4, 6, 7])
    assert status.cap_hz == XAVIER_HZ[-1]
    assert status.as_dict() == {'mode_id': -1, 'mode': '', 'cores_online': 7, 'online_cpus': [0, 1, 2, 3, 4, 6, 7],
                                'cur_freq_hz': XAVIER_HZ[4], 'cap_hz': XAVIER_HZ[-1]}
    assert 'running %.4g GHz (scaling_cur_freq)' % (XAVIER_HZ[4] / 1e9) in status.describe()


def test_status_reads_each_online_file_once_and_takes_the_first_active_policy(cpu_root, monkeypatch):
    fs.set_cpus_online(cpu_root, [4, 5, 6, 7])  # policy0 and policy2 inactive
    write(cpu_root, 'policy4', 'scaling_cur_freq', fs.XAVIER_CARMEL_FREQUENCIES_KHZ[3])
    backend = CpuFreq(cpu_root)
    reads = []
    real_read = _sysfs.read_text

    def counting_read(path):
        reads.append(os.path.relpath(path, cpu_root))
        return real_read(path)

    monkeypatch.setattr(_sysfs, 'read_text', counting_read)
    status = backend.status()
    assert status.online_cpus == [4, 5, 6, 7]
    assert status.cur_freq_hz == XAVIER_HZ[3]
    online_reads = [path for path in reads if path.endswith('online')]
    assert sorted(online_reads) == sorted(set(online_reads)) and len(online_reads) == 8
    assert not any(path.startswith(os.path.join('cpufreq', 'policy6')) for path in reads)  # past the first active


def test_the_frequency_actuator_carries_the_cpufreq_status_for_status_messages(cpu_root):
    from pecc_ros1.actuators.frequency import FrequencyActuator
    actuator = FrequencyActuator(CpuFreq(cpu_root), 'cpufreq')
    actuator.start()
    assert actuator.state()['backend_fields']['cores_online'] == 8
    write(cpu_root, 'policy0', 'scaling_cur_freq', fs.XAVIER_CARMEL_FREQUENCIES_KHZ[2])
    actuator.refresh_status()
    assert actuator.state()['backend_fields']['cur_freq_hz'] == XAVIER_HZ[2]
    assert actuator.shutdown(2.0)


@pytest.mark.parametrize('value', [10 ** 400, float('nan'), True, 0, '2265600000'],
                         ids=['past_1e308', 'nan', 'bool', 'zero', 'text'])
def test_a_snapshot_frequency_that_is_no_finite_float_is_a_format_error(tmp_path, value):
    """A state file's JSON may hold an integer past 1e308: a SnapshotFormatError, not OverflowError."""
    data = CpuFreq(fs.make_xavier_cpufreq_tree(str(tmp_path))).snapshot().to_dict()
    data['policies'][0]['max_freq_hz'] = value
    with pytest.raises(SnapshotFormatError) as caught:
        CpuFreqSnapshot.from_dict(data, 'cpu.found')
    assert caught.value.field == 'cpu.found.policies[0].max_freq_hz'
