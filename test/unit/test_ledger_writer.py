"""The ledger behind a writer thread (issue 11, item 5): a disk that fails or blocks never holds the
caller, the failure is visible in state(), and close() saves what is left to a fallback file; the start
checks (ledger_path_problem) and the garbage lines set aside (set_aside_bad_ledger_lines)."""
import json
import logging
import os
import threading
import time

import pytest

from pecc_ros1.ledger import LedgerWriter, TaskLedger, read_ledger
from pecc_ros1.ledger_file import ledger_path_problem, set_aside_bad_ledger_lines


def wait_until(predicate, timeout_s=3.0):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.01)
    raise AssertionError('condition not met within %.1f s' % timeout_s)


def test_records_reach_the_ledger_through_the_thread(tmp_path):
    path = str(tmp_path / 'ledger.jsonl')
    writer = LedgerWriter(path)
    assert writer.append({'task_id': 'a', 'energy_j': float('nan')})
    wait_until(lambda: writer.state()['written'] == 1)
    assert writer.close(1.0, str(tmp_path / 'fallback.jsonl')) is None
    assert read_ledger(path) == [{'task_id': 'a', 'energy_j': None}]
    assert not (tmp_path / 'fallback.jsonl').exists()


def test_a_blocking_ledger_never_holds_the_caller_and_close_saves_the_tasks(tmp_path):
    path = str(tmp_path / 'ledger.jsonl')
    os.mkfifo(path)  # open() for append blocks until a reader comes: a hung disk
    writer = LedgerWriter(path, stuck_after_s=0.2)
    started = time.monotonic()
    for k in range(3):
        assert writer.append({'task_id': 't%d' % k})
    assert time.monotonic() - started < 1.0, 'append only queues (the FIFO blocks for ever)'
    wait_until(lambda: writer.state()['failing'])
    state = writer.state()
    assert state['pending'] == 3 and 'has not returned' in state['error']
    fallback = str(tmp_path / 'log' / 'unwritten.jsonl')
    started = time.monotonic()
    assert writer.close(0.3, fallback) == fallback
    assert time.monotonic() - started < 2.0  # not held by the blocked writer
    assert [r['task_id'] for r in read_ledger(fallback)] == ['t0', 't1', 't2']
    reader = threading.Thread(target=lambda: open(path, 'rb').read())  # unblock the abandoned writer
    reader.daemon = True
    reader.start()


def test_a_failing_ledger_says_why_and_retries(tmp_path):
    path = str(tmp_path / 'ledger.jsonl')
    os.mkdir(path)  # every open() fails: a directory where the file was
    writer = LedgerWriter(path, retry_s=0.05)
    writer.append({'task_id': 'a'})
    wait_until(lambda: writer.state()['failing'])
    assert writer.state()['pending'] == 1 and writer.state()['error']
    os.rmdir(path)  # the disk is back: the retry writes it
    wait_until(lambda: writer.state()['written'] == 1 and not writer.state()['failing'])
    assert writer.close(1.0, str(tmp_path / 'fallback.jsonl')) is None
    assert [r['task_id'] for r in read_ledger(path)] == ['a']


def test_the_next_record_writes_what_was_kept_at_once(tmp_path, caplog):
    path = str(tmp_path / 'ledger.jsonl')
    os.mkdir(path)  # every open() fails
    writer = LedgerWriter(path, retry_s=60.0)  # no retry within the test: only the next record can write
    writer.append({'task_id': 'a'})
    writer.append({'task_id': 'b'})
    wait_until(lambda: writer.state()['failing'] and writer.state()['pending'] == 2)
    os.rmdir(path)  # the disk is back
    with caplog.at_level(logging.INFO, logger='pecc_ros1.ledger'):
        assert writer.append({'task_id': 'c'})
        wait_until(lambda: writer.state()['written'] == 3 and not writer.state()['failing'], timeout_s=1.0)
    assert [r['task_id'] for r in read_ledger(path)] == ['a', 'b', 'c']
    assert any('written again after' in r.getMessage() and '3 record(s)' in r.getMessage() for r in caplog.records)
    assert writer.close(1.0, str(tmp_path / 'fallback.jsonl')) is None


def test_a_write_the_disk_fails_midway_is_taken_back_not_kept_twice(tmp_path, monkeypatch):
    path = str(tmp_path / 'ledger.jsonl')
    ledger = TaskLedger(path)
    assert ledger.append({'task_id': 'a'})
    real_fsync = os.fsync
    monkeypatch.setattr(os, 'fsync', lambda fd: (_ for _ in ()).throw(OSError(5, 'Input/output error')))
    assert not ledger.append({'task_id': 'b'})  # b's line was written, its fsync failed: cut off again
    assert [r['task_id'] for r in read_ledger(path)] == ['a'] and len(ledger.pending) == 1
    monkeypatch.setattr(os, 'fsync', real_fsync)
    assert ledger.append({'task_id': 'c'})
    assert [r['task_id'] for r in read_ledger(path)] == ['a', 'b', 'c']


def test_a_full_queue_refuses_and_counts(tmp_path):
    path = str(tmp_path / 'ledger.jsonl')
    os.mkfifo(path)
    writer = LedgerWriter(path, max_queued=2)
    results = [writer.append({'task_id': 't%d' % k}) for k in range(5)]
    # Whether or not the thread has taken t0 (and t1) to write, they still wait for the disk.
    assert results == [True, True, False, False, False] and writer.state()['refused'] == 3
    writer.close(0.1, str(tmp_path / 'fallback.jsonl'))
    threading.Thread(target=lambda: open(path, 'rb').read(), daemon=True).start()


def test_retries_do_not_let_more_than_max_queued_records_wait(tmp_path, caplog):
    path = str(tmp_path / 'ledger.jsonl')
    os.mkdir(path)  # every write fails: the thread retries every 0.05 s
    writer = LedgerWriter(path, max_queued=2, retry_s=0.05)
    assert writer.append({'task_id': 'a'}) and writer.append({'task_id': 'b'})

    def failed_writes():
        return sum(1 for record in caplog.records if 'cannot write' in record.getMessage())
    for attempts in (1, 2, 3):  # a record refused after each failed try: the queue never refills
        wait_until(lambda: failed_writes() >= attempts)
        assert not writer.append({'task_id': 'late%d' % attempts})
    assert writer.state()['pending'] == 2 and writer.state()['refused'] == 3
    os.rmdir(path)
    wait_until(lambda: writer.state()['written'] == 2)
    assert writer.append({'task_id': 'c'})
    wait_until(lambda: writer.state()['written'] == 3)
    writer.close(1.0, str(tmp_path / 'fallback.jsonl'))
    assert [r['task_id'] for r in read_ledger(path)] == ['a', 'b', 'c']


def test_the_fallback_failing_too_logs_every_record(tmp_path, caplog):
    path = str(tmp_path / 'ledger.jsonl')
    os.mkdir(path)
    writer = LedgerWriter(path, retry_s=10.0)
    writer.append({'task_id': 'kept'})
    wait_until(lambda: writer.state()['failing'])
    blocked = tmp_path / 'fallback_dir'
    blocked.mkdir()
    assert writer.close(0.5, str(blocked)) is None  # the fallback is a directory: cannot be written either
    assert any('"task_id": "kept"' in record.getMessage() for record in caplog.records)


@pytest.mark.parametrize('make, why', [
    (lambda p: os.mkdir(p), 'is a directory'),
    (lambda p: os.mkfifo(p), 'not a regular file'),
])
def test_paths_that_cannot_be_a_ledger(tmp_path, make, why):
    path = str(tmp_path / 'ledger.jsonl')
    make(path)
    assert why in ledger_path_problem(path)


def test_paths_that_can(tmp_path):
    assert ledger_path_problem(str(tmp_path / 'new' / 'deeper' / 'ledger.jsonl')) is None
    TaskLedger(str(tmp_path / 'ledger.jsonl')).append({'task_id': 'a'})
    assert ledger_path_problem(str(tmp_path / 'ledger.jsonl')) is None
    (tmp_path / 'file').write_text('x')
    assert 'not a directory' in ledger_path_problem(str(tmp_path / 'file' / 'ledger.jsonl'))


def test_garbage_lines_are_set_aside_and_the_ledger_reads_again(tmp_path):
    path = str(tmp_path / 'ledger.jsonl')
    with open(path, 'w') as stream:
        stream.write('{"task_id": "a"}\nnot json at all\n[1, 2]\n{"task_id": "b"}\n')
    assert set_aside_bad_ledger_lines(path) == 2
    assert [r['task_id'] for r in read_ledger(path)] == ['a', 'b']
    with open(path + '.bad') as stream:
        assert stream.read() == 'not json at all\n[1, 2]\n'
    assert set_aside_bad_ledger_lines(path) == 0
    assert json.loads(open(path).read().splitlines()[0]) == {'task_id': 'a'}
