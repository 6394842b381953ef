"""pecc_node's start-up repair of a ledger whose last line a kill cut."""
import json

from pecc_ros1.ledger import TaskLedger, read_ledger
from pecc_ros1.ledger_file import set_aside_cut_ledger_line


def test_a_cut_last_line_is_moved_aside_and_appends_stay_valid(tmp_path):
    path = str(tmp_path / 'ledger.jsonl')
    TaskLedger(path).append({'task_id': 'a', 'energy_j': 1.0})
    with open(path, 'a') as stream:
        stream.write('{"task_id": "cut", "energy_j": 12')  # a write the kill interrupted
    assert set_aside_cut_ledger_line(path) == len('{"task_id": "cut", "energy_j": 12')
    TaskLedger(path).append({'task_id': 'b', 'energy_j': 2.0})
    assert [r['task_id'] for r in read_ledger(path)] == ['a', 'b']
    with open(path + '.cut') as stream:
        assert stream.read() == '{"task_id": "cut", "energy_j": 12\n'


def test_a_whole_ledger_is_left_alone(tmp_path):
    path = str(tmp_path / 'ledger.jsonl')
    TaskLedger(path).append({'task_id': 'a'})
    before = open(path).read()
    assert set_aside_cut_ledger_line(path) == 0
    assert open(path).read() == before and json.loads(before)['task_id'] == 'a'
    assert not (tmp_path / 'ledger.jsonl.cut').exists()


def test_absent_empty_and_one_cut_line_only(tmp_path):
    path = str(tmp_path / 'ledger.jsonl')
    assert set_aside_cut_ledger_line(path) == 0, 'the first run: no file yet'
    open(path, 'w').close()
    assert set_aside_cut_ledger_line(path) == 0
    with open(path, 'w') as stream:
        stream.write('{"task')
    assert set_aside_cut_ledger_line(path) == 6
    assert open(path).read() == ''
