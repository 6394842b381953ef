"""The task ledger: one JSON object per line per finished task, appended and flushed at once.

A crash can cut at most the line being written; readers skip a truncated last line with a warning. A
write that fails (disk full, permission) keeps the record in memory and is retried with the next one,
so nothing measured is lost while the process lives. LedgerWriter puts the writing in a thread of its
own behind a bounded queue, so a disk that fails or blocks (a hung mount, a FIFO) never holds the
caller; at close, what could not be written goes to a fallback file.

A record's energy_j is what the task drew; with a regeneration rail (MOTORS_REGEN) the energy returned
while braking is its own figure, regen_energy_j (and regen_rails, its counters), never netted into energy_j.
"""
import collections
import io
import json
import logging
import math
import os
import threading
import time
from typing import Dict, List, Optional

LOG = logging.getLogger(__name__)


class LedgerError(ValueError):
    """A ledger that cannot be read, or a broken line before its last one: FILE:LINE: what."""


class TaskLedger(object):
    def __init__(self, path):
        # type: (str) -> None
        self.path = path
        self.pending = []  # type: List[Dict]
        self.written = 0
        self.last_error = None  # type: Optional[str]

    def append(self, record):
        # type: (Dict) -> bool
        """Write record (and any earlier record whose write failed); True when all are on disk."""
        self.pending.append(json_safe(record))
        return self.write_pending()

    def write_pending(self):
        # type: () -> bool
        """Write the records kept from failed writes, in order; True when all are on disk."""
        try:
            directory = os.path.dirname(os.path.abspath(self.path))
            if not os.path.isdir(directory):
                os.makedirs(directory)
            fd = os.open(self.path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o666)
            try:
                while self.pending:
                    _append_line(fd, json.dumps(self.pending[0], sort_keys=True, allow_nan=False))
                    self.pending.pop(0)
                    self.written += 1
            finally:
                os.close(fd)
        except (IOError, OSError) as error:
            self.last_error = '%s' % (error.strerror or error)
            LOG.error('ledger %s: cannot write (%s); %d record(s) kept in memory for the next try',
                      self.path, error, len(self.pending))
            return False
        self.last_error = None
        return True


def _append_line(fd, text):
    # type: (int, str) -> None
    """One record's line, fsynced; a write or fsync that fails is cut off again (as far as the disk lets),
    so the record kept for the next try is neither in the file twice nor a fragment glued to the next."""
    data = (text + u'\n').encode('utf-8')
    size = os.fstat(fd).st_size
    try:
        done = 0
        while done < len(data):
            done += os.write(fd, data[done:])
        os.fsync(fd)
    except OSError:
        try:
            os.ftruncate(fd, size)
        except OSError:
            pass  # the disk refuses even that: read_ledger sets a cut last line aside
        raise


class LedgerWriter(object):
    """A TaskLedger written by a thread of its own: append() only queues (at most max_queued records
    not yet on disk, those the thread is writing or retrying included; beyond, the record is refused and
    counted), the thread writes, and after a failure tries again at the next record or after retry_s,
    whichever comes first (a disk that came back takes what was kept at once). state() says what is
    pending and why; close() hands what is left to a fallback file."""

    def __init__(self, path, max_queued=1000, retry_s=5.0, stuck_after_s=2.0):
        # type: (str, int, float, float) -> None
        self.ledger = TaskLedger(path)
        self.path = path
        self.max_queued = int(max_queued)
        self.retry_s = float(retry_s)
        self.stuck_after_s = float(stuck_after_s)
        self._cv = threading.Condition()
        self._queue = collections.deque()  # type: collections.deque
        self._writing_since_s = None  # type: Optional[float]  # monotonic: a write in flight since then
        self._stopping = False
        self.refused = 0
        self.last_error = None  # type: Optional[str]
        self._failing_since_s = None  # type: Optional[float]  # monotonic: the first failed write of a fault
        self._thread = threading.Thread(target=self._run, name='pecc-ledger')
        self._thread.daemon = True
        self._thread.start()

    def append(self, record):
        # type: (Dict) -> bool
        """Queue record for the writer; False (logged, counted) when the queue is full or closed."""
        with self._cv:
            # The thread moves the queue into ledger.pending before it writes: both wait for the disk.
            waiting = len(self._queue) + len(self.ledger.pending)
            if self._stopping or waiting >= self.max_queued:
                self.refused += 1
                LOG.error('ledger %s: %d record(s) already wait for the disk; task %s not queued',
                          self.path, waiting, record.get('task_id'))
                return False
            self._queue.append(json_safe(record))
            self._cv.notify_all()
        return True

    def state(self):
        # type: () -> Dict
        """pending (records not on disk yet), failing (a write failed, or one has been in flight for over
        stuck_after_s), error (why), written, refused."""
        with self._cv:
            pending = len(self._queue) + len(self.ledger.pending)
            since_s = self._writing_since_s
            in_flight_s = 0.0 if since_s is None else time.monotonic() - since_s
            stuck = since_s is not None and in_flight_s > self.stuck_after_s
            error = self.last_error
            if stuck and error is None:
                error = 'a write has not returned for %.0f s' % in_flight_s
            return {'pending': pending, 'failing': pending > 0 and (stuck or self.last_error is not None),
                    'error': error, 'written': self.ledger.written, 'refused': self.refused}

    def close(self, timeout_s, fallback_path):
        # type: (float, str) -> Optional[str]
        """Let the thread write what it can within timeout_s, then write what is left to fallback_path;
        returns the fallback's path when it was used (None: everything went to the ledger). A fallback
        that cannot be written either is logged record by record, so no task is lost."""
        with self._cv:
            self._stopping = True
            self._cv.notify_all()
        self._thread.join(timeout_s)
        with self._cv:
            left = list(self.ledger.pending) + list(self._queue)
            self._queue.clear()
        if not left:
            return None
        try:
            directory = os.path.dirname(os.path.abspath(fallback_path))
            if not os.path.isdir(directory):
                os.makedirs(directory)
            with io.open(fallback_path, 'a', encoding='utf-8') as stream:
                for record in left:
                    stream.write(json.dumps(record, sort_keys=True, allow_nan=False) + u'\n')
                stream.flush()
                os.fsync(stream.fileno())
        except (IOError, OSError) as error:
            for record in left:
                LOG.error('ledger %s and its fallback %s not written (%s): %s', self.path, fallback_path, error,
                          json.dumps(record, sort_keys=True, allow_nan=False))
            return None
        LOG.error('ledger %s not written (%s): %d task(s) saved to %s instead', self.path,
                  self.last_error or 'the disk did not answer in time', len(left), fallback_path)
        return fallback_path

    def _run(self):
        while True:
            with self._cv:
                self._cv.wait_for(lambda: self._queue or self._stopping or self.ledger.pending)
                if self._stopping and not self._queue and not self.ledger.pending:
                    return
                self.ledger.pending.extend(self._queue)
                self._queue.clear()
                self._writing_since_s = time.monotonic()
            ok = self._write()
            with self._cv:
                self._writing_since_s = None
                if self._stopping and not ok:
                    return  # close() takes over what is left
            if not ok:
                with self._cv:  # a new record tries at once: the disk may be back
                    self._cv.wait_for(lambda: self._stopping or self._queue, self.retry_s)

    def _write(self):
        # type: () -> bool
        written = self.ledger.written
        ok = self.ledger.write_pending()
        with self._cv:
            error = self.last_error  # the fault this write may end
            self.last_error = None if ok else self.ledger.last_error
            if not ok and error is None:
                self._failing_since_s = time.monotonic()
            failed_s = time.monotonic() - (self._failing_since_s or time.monotonic())
        if ok and error is not None:
            LOG.info('ledger %s: written again after %.1f s of failed writes (%s): %d record(s) kept in memory '
                     'are on disk now, in task order', self.path, failed_s, error, self.ledger.written - written)
        return ok


def json_safe(value):
    """A copy of value with NaN and infinities replaced by None (JSON has neither)."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {key: json_safe(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(item) for item in value]
    return value


def read_ledger(path):
    # type: (str) -> List[Dict]
    """All records of a ledger (JSON objects, one a line); a cut last line (a crash mid-write) is skipped
    with a warning. LedgerError (FILE:LINE: what) for a file that cannot be read or a bad line before
    the last."""
    try:
        with io.open(path, 'rb') as stream:
            lines = stream.read().split(b'\n')
    except (IOError, OSError) as error:
        raise LedgerError('%s: cannot read the ledger: %s' % (path, error.strerror or error))
    records = []
    for number, line in enumerate(lines, start=1):
        if not line.strip():
            continue
        try:
            records.append(_record(line))
        except ValueError as error:
            if all(not rest.strip() for rest in lines[number:]):
                LOG.warning('ledger %s: line %d is cut or broken (a crash mid-write?), skipped: %s',
                            path, number, error)
                continue
            raise LedgerError('%s:%d: %s' % (path, number, error))
    return records


def _record(line):
    # type: (bytes) -> Dict
    """One ledger line as its JSON object; ValueError saying what is wrong with it."""
    try:
        record = json.loads(line.decode('utf-8'))
    except UnicodeDecodeError as error:
        raise ValueError('not UTF-8 text (byte 0x%02x at column %d)' % (line[error.start], error.start + 1))
    except RecursionError:
        raise ValueError('JSON nested too deep')
    except ValueError as error:
        raise ValueError('not valid JSON: %s' % error)
    if not isinstance(record, dict):
        raise ValueError('not a JSON object (a task record), got %s' % type(record).__name__)
    return record
