"""The ledger file at pecc_node's start: checked, and what is not a task record set aside first.

ROS-free. TaskLedger appends one JSON line per task and fsyncs it, so a kill (SIGKILL, power loss) can
cut only the line being written. read_ledger skips a cut *last* line, but a restarted node appending
after it would glue its first record to the fragment and break the file in its middle; and a line that
is not a record (an editor's leftover, a disk error) anywhere would make every reader refuse the file.
ledger_path_problem() says at start why a path cannot be a ledger (a directory, a FIFO, no write access).
"""
import os
import stat
from typing import Optional

from pecc_ros1.ledger import _record


def set_aside_cut_ledger_line(path):
    # type: (str) -> int
    """A kill (SIGKILL, power loss) during a ledger write leaves its last line cut; appending after it
    would glue the next record to it and break the file in its middle. Move the cut tail to path.cut
    (kept, not lost) so the ledger stays valid JSON lines; returns the number of bytes moved."""
    try:
        with open(path, 'rb+') as stream:
            stream.seek(0, os.SEEK_END)
            size = stream.tell()
            if size == 0:
                return 0
            stream.seek(size - 1)
            if stream.read(1) == b'\n':
                return 0
            stream.seek(0)
            data = stream.read()
            keep = data.rfind(b'\n') + 1
            with open(path + '.cut', 'ab') as cut:
                cut.write(data[keep:] + b'\n')
                cut.flush()
                os.fsync(cut.fileno())
            stream.truncate(keep)
            stream.flush()
            os.fsync(stream.fileno())
            return size - keep
    except (IOError, OSError):  # absent (the first run) or unreadable: TaskLedger reports write errors
        return 0


def ledger_path_problem(path):
    # type: (str) -> Optional[str]
    """Why path cannot be the ledger (None: it can): a directory, not a regular file (a FIFO would block
    every write), a file or a parent directory this process cannot write."""
    path = os.path.abspath(path)
    if os.path.isdir(path):
        return 'is a directory (give the path of a file in it)'
    if os.path.lexists(path):
        mode = os.stat(path).st_mode if os.path.exists(path) else 0
        if not stat.S_ISREG(mode):
            return 'is not a regular file (a FIFO, a device or a broken link)'
        if not os.access(path, os.W_OK):
            return 'cannot be written by this process'
        return None
    parent = os.path.dirname(path)
    while not os.path.isdir(parent):  # the first existing ancestor must let the rest be made
        if os.path.lexists(parent):
            return 'its parent %s is not a directory' % parent
        parent = os.path.dirname(parent)
    if not os.access(parent, os.W_OK | os.X_OK):
        return 'cannot be created: %s is not writable by this process' % parent
    return None


def set_aside_bad_ledger_lines(path):
    # type: (str) -> int
    """Move every line of path that is not a task record (broken JSON, not an object) to path.bad and
    rewrite path with the others, atomically; returns the number of lines moved (a cut last line is
    set_aside_cut_ledger_line's)."""
    try:
        with open(path, 'rb') as stream:
            data = stream.read()
    except (IOError, OSError):
        return 0
    lines = data.split(b'\n')
    complete, tail = lines[:-1], lines[-1]
    good, bad = [], []
    for line in complete:
        if not line.strip():
            continue
        try:
            _record(line)
        except ValueError:
            bad.append(line)
            continue
        good.append(line)
    if not bad:
        return 0
    with open(path + '.bad', 'ab') as stream:
        stream.write(b''.join(line + b'\n' for line in bad))
        stream.flush()
        os.fsync(stream.fileno())
    temporary = path + '.tmp'
    with open(temporary, 'wb') as stream:
        stream.write(b''.join(line + b'\n' for line in good) + tail)
        stream.flush()
        os.fsync(stream.fileno())
    os.rename(temporary, path)
    return len(bad)
