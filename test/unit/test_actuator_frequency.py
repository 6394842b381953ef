"""pecc_node's CPU frequency actuator on fake Xavier trees and a fake nvpmodel (no ROS master)."""
import errno
import logging
import os
import threading

import pytest

from pecc_ros1.hardware import _sysfs
from pecc_ros1.testing import fake_sysfs as fs
from pecc_ros1.actuators.frequency import FrequencyActuator, FrequencyBackendError, make_frequency_backend
from pecc_ros1.actuators.worker import LatestRequestWorker

POLICIES = ('policy0', 'policy2', 'policy4', 'policy6')


@pytest.fixture
def cpu_root(tmp_path):
    return fs.make_xavier_cpufreq_tree(str(tmp_path))


def files(cpu_root, name):
    result = []
    for policy in POLICIES:
        with open(os.path.join(cpu_root, 'cpufreq', policy, name)) as handle:
            result.append(handle.read().strip())
    return result


def tree_state(cpu_root):
    # scaling_setspeed is left out: a real kernel shows <unsupported> again once the governor is not
    # userspace, the fake tree keeps the last value written.
    return {name: files(cpu_root, name) for name in ('scaling_governor', 'scaling_min_freq', 'scaling_max_freq')}


def refuse_writes(monkeypatch, matching, error_number):
    real = _sysfs.write_text
    calls = []

    def write_text(path, text):
        calls.append(path)
        if matching in path:
            raise OSError(error_number, os.strerror(error_number), path)
        real(path, text)
    monkeypatch.setattr(_sysfs, 'write_text', write_text)
    return calls


def started(backend, kind='cpufreq'):
    actuator = FrequencyActuator(backend, kind)
    actuator.start()
    return actuator


def test_sets_every_policy_and_restores_what_it_found(cpu_root):
    found = tree_state(cpu_root)
    actuator = started(make_frequency_backend('cpufreq', cpu_root))
    actuator.request(1574400000.0)
    assert actuator.wait_idle(2.0)
    assert files(cpu_root, 'scaling_governor') == ['userspace'] * 4
    assert files(cpu_root, 'scaling_setspeed') == ['1574400'] * 4
    assert actuator.state()['applied_f_hz'] == 1574400000.0 and not actuator.failed
    assert actuator.shutdown(2.0)
    assert tree_state(cpu_root) == found


def test_minmax_method(cpu_root):
    actuator = started(make_frequency_backend('cpufreq', cpu_root, cpufreq_method='minmax'))
    actuator.request(1113600000.0)
    assert actuator.wait_idle(2.0)
    assert files(cpu_root, 'scaling_min_freq') == files(cpu_root, 'scaling_max_freq') == ['1113600'] * 4
    assert files(cpu_root, 'scaling_governor') == ['schedutil'] * 4


def test_restore_without_a_write_writes_nothing(cpu_root, monkeypatch):
    actuator = started(make_frequency_backend('cpufreq', cpu_root))
    calls = refuse_writes(monkeypatch, 'nothing-matches', errno.EIO)
    actuator.request_restore()
    assert actuator.shutdown(2.0)
    assert calls == []


@pytest.mark.parametrize('error_number, hint', [(errno.EACCES, 'needs root'), (errno.EIO, ''), (errno.EROFS, '')])
def test_a_refused_write_is_logged_once_then_speed_only_until_a_retry_succeeds(cpu_root, monkeypatch, caplog,
                                                                               error_number, hint):
    actuator = started(make_frequency_backend('cpufreq', cpu_root))
    refuse_writes(monkeypatch, os.path.join('policy4', 'scaling_setspeed'), error_number)
    with caplog.at_level(logging.INFO, logger='pecc_ros1.actuators.frequency'):
        for f_hz in (2265600000.0, 1574400000.0, 1113600000.0):
            actuator.request(f_hz)
            assert actuator.wait_idle(2.0)
            actuator.retry()  # what each control period does while the write fails
            assert actuator.wait_idle(2.0)
        # Only the errors: another test may have left the pecc_ros1 loggers at INFO (start-up lines).
        errors = [r.getMessage() for r in caplog.records if r.levelno >= logging.ERROR]
        assert len(errors) == 1, errors
        assert 'policy4/scaling_setspeed' in errors[0] and os.strerror(error_number) in errors[0]
        assert hint in errors[0] and 'speed cap only' in errors[0]
        assert actuator.failed and actuator.enabled and actuator.state()['faults'] == 1
        assert files(cpu_root, 'scaling_setspeed')[:2] == ['1113600'] * 2, 'the newest target is the one tried'
        monkeypatch.undo()  # the fault clears: the next retry takes the target
        actuator.retry()
        assert actuator.wait_idle(2.0)
    assert not actuator.failed and actuator.state()['error'] is None
    assert files(cpu_root, 'scaling_setspeed') == ['1113600'] * 4
    recovery = actuator.state()['last_recovery']
    assert recovery.startswith('recovered after ') and os.strerror(error_number) in recovery
    resumed = [r.getMessage() for r in caplog.records if 'frequency control resumed' in r.getMessage()]
    assert len(resumed) == 1 and '1.114 GHz applied' in resumed[0], resumed
    actuator.retry()  # nothing to retry: nothing written
    assert actuator.wait_idle(2.0) and actuator.state()['writes'] == 1
    assert actuator.shutdown(2.0)
    assert files(cpu_root, 'scaling_governor') == ['schedutil'] * 4


def test_a_retry_never_overtakes_a_newer_request(cpu_root, monkeypatch):
    actuator = started(make_frequency_backend('cpufreq', cpu_root))
    refuse_writes(monkeypatch, 'scaling_setspeed', errno.EROFS)
    actuator.request(2265600000.0)
    assert actuator.wait_idle(2.0) and actuator.failed
    monkeypatch.undo()
    actuator.request(1113600000.0)  # a new decision, then the period's retry of the failed 2.27 GHz
    actuator.retry()
    assert actuator.wait_idle(2.0)
    assert files(cpu_root, 'scaling_setspeed') == ['1113600'] * 4 and not actuator.failed


def test_a_failed_restore_is_retried_until_it_is_done(cpu_root, monkeypatch):
    actuator = started(make_frequency_backend('cpufreq', cpu_root))
    actuator.request(1574400000.0)
    assert actuator.wait_idle(2.0)
    refuse_writes(monkeypatch, 'scaling_governor', errno.EROFS)
    actuator.request_restore()
    assert actuator.wait_idle(2.0) and actuator.failed and 'cannot restore' in actuator.state()['error']
    monkeypatch.undo()
    actuator.retry()
    assert actuator.wait_idle(2.0) and not actuator.failed
    assert files(cpu_root, 'scaling_governor') == ['schedutil'] * 4 and actuator.state()['restores'] == 1


def test_an_unreadable_tree_at_start_disables_writes(cpu_root, monkeypatch, caplog):
    backend = make_frequency_backend('cpufreq', cpu_root)
    real = _sysfs.read_text
    monkeypatch.setattr(_sysfs, 'read_text', lambda path: (_ for _ in ()).throw(
        OSError(errno.EIO, 'Input/output error', path)) if 'scaling_governor' in path else real(path))
    actuator = FrequencyActuator(backend, 'cpufreq')
    actuator.start()
    monkeypatch.undo()
    actuator.request(1574400000.0)
    assert actuator.wait_idle(1.0)
    assert actuator.failed and 'restore' in actuator.state()['error']
    assert files(cpu_root, 'scaling_governor') == ['schedutil'] * 4


def test_backends_none_and_unavailable(tmp_path):
    assert make_frequency_backend('none') is None
    none = FrequencyActuator(None, 'none')
    none.start()
    none.request(1e9)
    assert not none.enabled and not none.failed and none.shutdown(0.1)
    with pytest.raises(FrequencyBackendError, match='no/such/cpu'):
        make_frequency_backend('cpufreq', str(tmp_path / 'no' / 'such' / 'cpu'))
    with pytest.raises(FrequencyBackendError, match='nvpmodel.conf'):
        make_frequency_backend('nvpmodel', nvpmodel_conf=str(tmp_path / 'nvpmodel.conf'))
    with pytest.raises(FrequencyBackendError, match='turbo'):
        make_frequency_backend('turbo')
    unavailable = FrequencyActuator(None, 'cpufreq', unavailable_reason='frequency backend cpufreq: no tree')
    assert unavailable.failed and unavailable.state()['error'] == 'frequency backend cpufreq: no tree'


def test_nvpmodel_switches_modes_and_restores_the_mode_found(tmp_path, cpu_root):
    conf = fs.write_xavier_nvpmodel_conf(str(tmp_path / 'nvpmodel.conf'))
    script = fs.make_fake_nvpmodel(str(tmp_path / 'bin'), conf, cpu_root=cpu_root, initial_mode=2)
    backend = make_frequency_backend('nvpmodel', cpufreq_root=cpu_root, nvpmodel_conf=conf, nvpmodel_command=script,
                                     nvpmodel_modes={2265600000.0: 0, 1200000000.0: 3})
    actuator = started(backend, 'nvpmodel')
    actuator.request(1100000000.0)
    assert actuator.wait_idle(10.0)
    assert fs.fake_nvpmodel_mode(script) == 3
    assert actuator.shutdown(10.0)
    assert fs.fake_nvpmodel_mode(script) == 2


def test_a_failing_nvpmodel_disables_frequency_control(tmp_path, cpu_root):
    conf = fs.write_xavier_nvpmodel_conf(str(tmp_path / 'nvpmodel.conf'))
    script = fs.make_fake_nvpmodel(str(tmp_path / 'bin'), conf, cpu_root=cpu_root, initial_mode=2)
    actuator = started(make_frequency_backend('nvpmodel', cpufreq_root=cpu_root, nvpmodel_conf=conf,
                                              nvpmodel_command=script), 'nvpmodel')
    fs.set_fake_nvpmodel_behaviour(script, 'nvpm_error')
    actuator.request(2265600000.0)
    assert actuator.wait_idle(10.0)
    assert actuator.failed and 'NVPM ERROR' in actuator.state()['error']


def test_the_worker_acts_on_the_latest_request_only():
    gate, started = threading.Event(), threading.Event()
    handled = []

    def handler(request):
        started.set()
        gate.wait(2.0)
        handled.append(request)
    worker = LatestRequestWorker('test', handler)
    worker.post(1)
    assert started.wait(2.0)  # the worker holds 1: 2, 3 and 4 come while it is busy
    for request in (2, 3, 4):
        worker.post(request)
    gate.set()
    assert worker.wait_idle(2.0)
    assert handled == [1, 4]
    assert worker.stop(1.0)
    worker.post(5)
    assert handled[-1] == 4


def test_the_worker_survives_a_failing_handler():
    handled = []

    def handler(request):
        if request == 'boom':
            raise RuntimeError('boom')
        handled.append(request)
    worker = LatestRequestWorker('test', handler)
    worker.post('boom')
    assert worker.wait_idle(2.0)
    worker.post('ok')
    assert worker.wait_idle(2.0)
    assert handled == ['ok']
    worker.stop(1.0)


def test_the_shutdown_says_what_was_restored_and_what_not(cpu_root, monkeypatch):
    none = FrequencyActuator(None, 'none')
    assert none.restore_outcome(none.shutdown(0.1)) == 'not used (no frequency backend)'
    unavailable = FrequencyActuator(None, 'cpufreq', unavailable_reason='frequency backend cpufreq: no tree')
    assert unavailable.restore_outcome(unavailable.shutdown(0.1)) == \
        'not available (frequency backend cpufreq: no tree)'
    untouched = started(make_frequency_backend('cpufreq', cpu_root))
    assert untouched.restore_outcome(untouched.shutdown(2.0)) == 'nothing changed'
    written = started(make_frequency_backend('cpufreq', cpu_root))
    written.request(1574400000.0)
    assert written.wait_idle(2.0)
    assert written.restore_outcome(written.shutdown(2.0)) == 'restored'
    failing = started(make_frequency_backend('cpufreq', cpu_root))
    failing.request(1574400000.0)
    assert failing.wait_idle(2.0)
    refuse_writes(monkeypatch, 'scaling_governor', errno.EACCES)
    assert failing.restore_outcome(failing.shutdown(2.0)).startswith('NOT restored')
