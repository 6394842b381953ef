"""The state file of what the actuators found (issue 11, item 8): written before the first write,
atomically; a start that finds it restores from it; a broken file is set aside."""
import json
import os

from pecc_ros1.actuators.frequency import FrequencyActuator, make_frequency_backend
from pecc_ros1.actuators.state import StateFile, cpu_section, cpu_snapshot, dwa_section, dwa_values
from pecc_ros1.testing import fake_sysfs as fs

from test_actuator_speed import FakeDwa, make, speeds, wait_until  # noqa: F401  (the speed tests' fakes, fixture)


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
    assert repr(cpu_snapshot(left['cpu'], 'cpufreq')) == repr(snapshot)
    assert cpu_snapshot(left['cpu'], 'nvpmodel') is None
    assert json.load(open(path))['dwa']['values'] == {'max_vel_x': 0.55}
    assert not os.path.exists(path + '.tmp')
    state.remove()
    assert not os.path.exists(path) and StateFile(path).load() == {}


def test_a_broken_file_is_set_aside(tmp_path):
    path = str(tmp_path / 'state.json')
    with open(path, 'w') as stream:
        stream.write('{"dwa": ')
    assert StateFile(path).load() == {}
    assert os.path.exists(path + '.bad') and not os.path.exists(path)


def test_the_speed_actuator_keeps_what_it_found_before_its_first_write(make):
    kept = []
    server = FakeDwa()
    actuator = make(server, before_first_write=kept.append)
    wait_until(lambda: actuator.state()['connected'])
    assert kept == [], 'nothing written, nothing kept'
    actuator.request_cap(0.3)
    assert actuator.wait_synced(2.0)
    actuator.request_cap(0.4)
    assert actuator.wait_synced(2.0)
    assert kept == [{'max_vel_x': 0.55, 'max_vel_trans': 0.55, 'min_vel_x': 0.0, 'min_vel_trans': 0.1}]


def test_values_found_by_a_killed_node_are_restored_at_once_and_at_shutdown(make):
    server = FakeDwa(dict(max_vel_x=0.3, max_vel_trans=0.3, min_vel_x=0.0, min_vel_trans=0.1))  # its leftover
    found = {'max_vel_x': 0.55, 'max_vel_trans': 0.55, 'min_vel_x': 0.0, 'min_vel_trans': 0.1}
    actuator = make(server, found=found)
    assert actuator.wait_synced(2.0)
    assert speeds(server.config) == (0.55, 0.55, 0.0, 0.1), 'restored as soon as the server was reached'
    actuator.request_cap(0.2)
    assert actuator.wait_synced(2.0)
    done = actuator.shutdown(1.0)
    assert actuator.restore_outcome(done) == 'restored' and speeds(server.config)[:2] == (0.55, 0.55)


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
