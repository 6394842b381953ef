"""The state file of what the actuators found (issue 11, item 8): written before the first write,
atomically; a start that finds it restores from it; a broken file is set aside. (The speed actuator's
side is in test_actuator_speed.py, beside its fake DWA.)"""
import json
import os

from pecc_ros1.actuators.frequency import FrequencyActuator, make_frequency_backend
from pecc_ros1.actuators.state import StateFile, cpu_section, cpu_snapshot, dwa_section, dwa_values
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
