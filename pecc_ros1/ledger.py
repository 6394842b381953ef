"""The task ledger: one JSON object per line per finished task, appended and flushed at once.

A crash can cut at most the line being written; readers skip a truncated last line with a warning. A
write that fails (disk full, permission) keeps the record in memory and is retried with the next one,
so nothing measured is lost while the process lives.
"""
import io
import json
import logging
import math
import os
from typing import Dict, List

LOG = logging.getLogger(__name__)


class LedgerError(ValueError):
    """A ledger that cannot be read, or a broken line before its last one: FILE:LINE: what."""


class TaskLedger(object):
    def __init__(self, path):
        # type: (str) -> None
        self.path = path
        self.pending = []  # type: List[Dict]
        self.written = 0

    def append(self, record):
        # type: (Dict) -> bool
        """Write record (and any earlier record whose write failed); True when all are on disk."""
        self.pending.append(json_safe(record))
        try:
            directory = os.path.dirname(os.path.abspath(self.path))
            if not os.path.isdir(directory):
                os.makedirs(directory)
            with io.open(self.path, 'a', encoding='utf-8') as stream:
                while self.pending:
                    stream.write(json.dumps(self.pending[0], sort_keys=True, allow_nan=False) + u'\n')
                    stream.flush()
                    os.fsync(stream.fileno())
                    self.pending.pop(0)
                    self.written += 1
        except (IOError, OSError) as error:
            LOG.error('ledger %s: cannot write (%s); %d record(s) kept in memory for the next try',
                      self.path, error, len(self.pending))
            return False
        return True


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
