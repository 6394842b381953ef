import json
import os

import pytest

from pecc_ros1.ledger import LedgerError, TaskLedger, read_ledger


def test_appends_json_lines_and_sanitises_nan(tmp_path):
    path = str(tmp_path / 'sub' / 'ledger.jsonl')
    ledger = TaskLedger(path)
    assert ledger.append({'task_id': 'a', 'ebu': float('nan')})
    assert ledger.append({'task_id': 'b', 'values': [1.0, float('inf')]})
    records = read_ledger(path)
    assert records == [{'task_id': 'a', 'ebu': None}, {'task_id': 'b', 'values': [1.0, None]}]


def test_truncated_last_line_is_skipped(tmp_path):
    path = str(tmp_path / 'ledger.jsonl')
    with open(path, 'w') as stream:
        stream.write(json.dumps({'task_id': 'a'}) + '\n' + '{"task_id": "b", "ene')
    assert read_ledger(path) == [{'task_id': 'a'}]


def test_broken_line_in_the_middle_is_an_error_naming_file_and_line(tmp_path):
    path = str(tmp_path / 'ledger.jsonl')
    with open(path, 'w') as stream:
        stream.write('{"a": 1}\nnot json\n{"b": 2}\n')
    with pytest.raises(LedgerError) as caught:
        read_ledger(path)
    assert str(caught.value).startswith('%s:2: not valid JSON' % path)


def test_failed_write_keeps_the_record_for_the_next_try(tmp_path):
    blocked = tmp_path / 'blocked'
    blocked.mkdir()
    path = str(blocked)  # a directory: opening it for append fails
    ledger = TaskLedger(path)
    assert not ledger.append({'task_id': 'a'})
    assert len(ledger.pending) == 1
    ledger.path = str(tmp_path / 'ok.jsonl')
    assert ledger.append({'task_id': 'b'})
    assert [r['task_id'] for r in read_ledger(ledger.path)] == ['a', 'b']
    assert ledger.pending == [] and ledger.written == 2
    assert os.path.isdir(path)
