"""Fuzz the task ledger reader: any bytes give records (JSON objects) or LedgerError naming the file."""
import json
import re

import pytest
from hypothesis import given

from fuzz_mutations import FUZZ_SETTINGS, assert_reader_error, files_for
from pecc_ros1.ledger import LedgerError, read_ledger

VALID = b''.join(json.dumps(record, sort_keys=True).encode('utf-8') + b'\n' for record in [
    {'task_id': 'a', 'energy_j': 2232.5, 'budget_j': 2400.0, 'ebu': 0.93, 'outcome': 'succeeded',
     'decisions': [{'f_hz': 1113600000.0, 's_max_mps': 0.8, 'stamp_s': 12.5}]},
    {'task_id': 'b', 'energy_j': 3051.0, 'budget_j': None, 'ebu': None, 'outcome': 'aborted', 'decisions': []},
    {'task_id': 'c', 'energy_j': 10.0, 'budget_j': 20.0, 'ebu': 0.5, 'outcome': 'shutdown', 'decisions': []}])


def test_the_seed_file_is_valid(tmp_path):
    path = tmp_path / 'ledger.jsonl'
    path.write_bytes(VALID)
    assert [record['task_id'] for record in read_ledger(str(path))] == ['a', 'b', 'c']


@FUZZ_SETTINGS
@given(data=files_for(VALID))
def test_any_file_reads_or_is_a_ledger_error(tmp_path_factory, data):
    path = str(tmp_path_factory.mktemp('fuzz') / 'ledger.jsonl')
    with open(path, 'wb') as stream:
        stream.write(data)
    try:
        records = read_ledger(path)
    except LedgerError as error:
        assert_reader_error(error, path, needs_line=True)
    else:
        assert all(isinstance(record, dict) for record in records)


def test_a_deeply_nested_line_is_a_ledger_error(tmp_path):
    path = tmp_path / 'ledger.jsonl'
    path.write_bytes(b'[' * 100000 + b'\n{"task_id": "a"}\n')
    with pytest.raises(LedgerError, match='^%s:1: JSON nested too deep$' % re.escape(str(path))):
        read_ledger(str(path))


def test_an_unreadable_ledger_is_a_ledger_error(tmp_path):
    with pytest.raises(LedgerError, match='^%s: cannot read the ledger: Is a directory$' % re.escape(str(tmp_path))):
        read_ledger(str(tmp_path))


def test_a_line_that_is_not_an_object_is_named(tmp_path):
    path = tmp_path / 'ledger.jsonl'
    path.write_bytes(b'{"task_id": "a"}\n[1, 2]\n{"task_id": "b"}\n')
    with pytest.raises(LedgerError, match=r':2: not a JSON object \(a task record\), got list$'):
        read_ledger(str(path))
