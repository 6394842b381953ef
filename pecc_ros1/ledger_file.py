"""The ledger file at pecc_node's start: a line cut by a kill is set aside before anything is appended.

ROS-free. TaskLedger appends one JSON line per task and fsyncs it, so a kill (SIGKILL, power loss) can
cut only the line being written. read_ledger skips a cut *last* line, but a restarted node appending
after it would glue its first record to the fragment and break the file in its middle.
"""
import os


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
