"""The state file of what the actuators found (issue 11, item 8): written before the first write,
atomically; a start that finds it restores from it; a broken file is set aside. (The speed actuator's
side is in test_actuator_speed.py, beside its fake DWA.)"""
import base64
import json
import logging
import os
import pickle

import pytest

from pecc_ros1.actuators.frequency import FrequencyActuator, make_frequency_backend
from pecc_ros1.actuators.state import StateFile, cpu_section, cpu_snapshot, dwa_section, dwa_values
from pecc_ros1.hardware.cpufreq import CpuFreq, CpuFreqError, CpuFreqSnapshot, PolicyState, SnapshotFormatError
from pecc_ros1.hardware.nvpmodel import CombinedSnapshot, NvpModeState
from pecc_ros1.testing import fake_sysfs as fs


def test_sections_round_trip_and_the_file_is_json(tmp_path):
    path = str(tmp_path / 'state.json')
    state = StateFile(path)
    state.save('dwa', dwa_section('/move_base/DWAPlannerROS', {'max_vel_x': 0.55}))
    cpu_root = fs.make_xavier_cpufreq_tree(str(tmp_path))
    snapshot = make_frequency_backend('cpufreq', cpu_root).snapshot()
    state.save('cpu', cpu_section('cpufreq', snapshot))
    left = StateFile(path).load()
    assert dwa_values(left['dwa'], '/move_base/DWAPlannerROS') == {'max_vel_x': 0.55}
    assert dwa_values(left['dwa'], '/other') is None, 'another server: not ours to restore'
    assert cpu_snapshot(left['cpu'], 'cpufreq') == snapshot
    assert cpu_snapshot(left['cpu'], 'nvpmodel') is None
    on_disk = json.load(open(path))
    assert on_disk['dwa']['values'] == {'max_vel_x': 0.55}
    assert 'pickle' not in on_disk['cpu'], 'plain JSON, nothing unpickled at start'
    found = on_disk['cpu']['found']
    assert (found['format'], found['version']) == ('pecc-cpufreq-snapshot', 1)
    assert set(found['policies'][0]) == {'policy_dir', 'governor', 'min_freq_hz', 'max_freq_hz', 'setspeed_hz'}
    assert found['policies'][0]['max_freq_hz'] == 2265600000.0, 'Hz, not the kHz of sysfs'
    assert not os.path.exists(path + '.tmp')
    state.remove()
    assert not os.path.exists(path) and StateFile(path).load() == {}


def test_a_broken_file_is_set_aside(tmp_path):
    path = str(tmp_path / 'state.json')
    with open(path, 'w') as stream:
        stream.write('{"dwa": ')
    assert StateFile(path).load() == {}
    assert os.path.exists(path + '.bad') and not os.path.exists(path)


def test_the_frequency_actuator_restores_what_a_killed_node_found(tmp_path):
    cpu_root = fs.make_xavier_cpufreq_tree(str(tmp_path))
    found = make_frequency_backend('cpufreq', cpu_root).snapshot()
    kept = []
    first = FrequencyActuator(make_frequency_backend('cpufreq', cpu_root), 'cpufreq', before_first_write=kept.append)
    first.start()
    first.request(1574400000.0)
    assert first.wait_idle(2.0) and len(kept) == 1
    # killed here: the tree is left in userspace; a new node starts from the state file's snapshot
    restarted = FrequencyActuator(make_frequency_backend('cpufreq', cpu_root), 'cpufreq', found=kept[0])
    restarted.start()
    assert restarted.wait_idle(2.0)
    assert repr(make_frequency_backend('cpufreq', cpu_root).snapshot()) == repr(found)
    assert restarted.restore_outcome(restarted.shutdown(2.0)) == 'restored'


def test_nvpmodel_snapshots_round_trip_through_json():
    mode = NvpModeState(2, 'MODE_15W')
    policy = PolicyState('/sys/devices/system/cpu/cpufreq/policy0', 'userspace', 1.19e9, 2.2656e9, 1.4208e9)
    combined = CombinedSnapshot(NvpModeState(0, 'MAXN'), CpuFreqSnapshot([policy]))
    for kind, snapshot in (('nvpmodel', mode), ('nvpmodel_cpufreq', combined)):
        section = json.loads(json.dumps(cpu_section(kind, snapshot)))
        assert cpu_snapshot(section, kind) == snapshot


@pytest.mark.parametrize('change, field', [
    (lambda found: found['policies'][1].update(min_freq_hz='fast'), 'cpu.found.policies[1].min_freq_hz'),
    (lambda found: found['policies'][0].pop('governor'), 'cpu.found.policies[0].governor'),
    (lambda found: found.update(version=2), 'cpu.found.version'),
    (lambda found: found.update(policies={}), 'cpu.found.policies'),
])
def test_an_unreadable_cpu_field_is_said_and_the_node_starts_without_it(tmp_path, caplog, change, field):
    snapshot = make_frequency_backend('cpufreq', fs.make_xavier_cpufreq_tree(str(tmp_path))).snapshot()
    section = json.loads(json.dumps(cpu_section('cpufreq', snapshot)))
    change(section['found'])
    with caplog.at_level(logging.ERROR):
        assert cpu_snapshot(section, 'cpufreq', '/run/pecc/state.json') is None
    message = caplog.text
    assert '/run/pecc/state.json' in message and field in message
    assert "original CPU values are unknown" in message


def test_a_pickle_left_by_an_older_node_is_never_unpickled(tmp_path, caplog):
    class Boom(object):
        def __reduce__(self):
            return (os.mkdir, (str(tmp_path / 'unpickled'),))
    section = {'backend': 'cpufreq', 'found': 'CpuFreqSnapshot([...])',
               'pickle': base64.b64encode(pickle.dumps(Boom(), protocol=2)).decode('ascii')}
    with caplog.at_level(logging.ERROR):
        assert cpu_snapshot(section, 'cpufreq', 'state.json') is None
    assert not os.path.exists(str(tmp_path / 'unpickled'))
    assert 'cpu.found' in caplog.text


@pytest.mark.parametrize('value', ['NaN?', 10 ** 400], ids=['text', 'past_1e308'])
def test_unreadable_dwa_values_are_said(caplog, value):
    section = {'server': '/move_base/DWAPlannerROS', 'values': {'max_vel_x': value}}
    with caplog.at_level(logging.ERROR):
        assert dwa_values(section, '/move_base/DWAPlannerROS', 'state.json') is None
    assert 'dwa.values.max_vel_x' in caplog.text and 'original DWA values are unknown' in caplog.text


def test_a_snapshot_naming_another_tree_is_not_written(tmp_path):
    cpu_root = fs.make_xavier_cpufreq_tree(str(tmp_path))
    backend = CpuFreq(cpu_root)
    elsewhere = str(tmp_path / 'elsewhere')
    os.mkdir(elsewhere)
    with pytest.raises(CpuFreqError, match='not a cpufreq policy'):
        backend.restore(CpuFreqSnapshot([PolicyState(elsewhere, 'userspace', 1e9, 2e9)]))
    assert os.listdir(elsewhere) == []


def test_from_dict_rejects_what_is_not_a_snapshot():
    with pytest.raises(SnapshotFormatError) as raised:
        CpuFreqSnapshot.from_dict({'format': 'pecc-nvpmodel-snapshot', 'version': 1})
    assert raised.value.field == 'snapshot.format'
    with pytest.raises(SnapshotFormatError) as raised:
        NvpModeState.from_dict({'format': 'pecc-nvpmodel-snapshot', 'version': 1, 'mode_id': True, 'name': 'X'})
    assert raised.value.field == 'snapshot.mode_id'
