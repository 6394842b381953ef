"""What the actuators found before PECC's first write, kept on disk until PECC has put it back.

ROS-free. A node killed with SIGKILL (or a power cut) cannot restore what it changed, and a restarted
node would take the leftover DWA caps and CPU settings for the robot's own. So the values found at the
first start are written here, atomically (a temporary file, fsync, rename), before PECC's first write;
a start that finds the file restores from it; a complete restore at shutdown removes it.

Sections: 'dwa' {'server', 'values'} and 'cpu' {'backend', 'found': the backend's snapshot as its
to_dict() gives it (JSON types, Hz, a format and version)}. Nothing in it is executed or unpickled: a
section that cannot be read is said (file and field), and the node starts without it, the robot's
original values then unknown.
"""
import json
import logging
import os
import threading
from typing import Any, Dict, Optional

from pecc_ros1.hardware.cpufreq import CpuFreqSnapshot, SnapshotFormatError, is_finite_number
from pecc_ros1.hardware.nvpmodel import CombinedSnapshot, NvpModeState

LOG = logging.getLogger(__name__)


class StateFile(object):
    def __init__(self, path):
        # type: (str) -> None
        self.path = path
        self._lock = threading.Lock()
        self._data = {}  # type: Dict[str, Any]

    def load(self):
        # type: () -> Dict[str, Any]
        """The sections a node that did not finish left (empty: none); a file that cannot be read is
        moved aside to .bad and said."""
        try:
            with open(self.path) as stream:
                data = json.load(stream)
            if not isinstance(data, dict):
                raise ValueError('not a JSON object')
        except (IOError, OSError) as error:
            if os.path.exists(self.path):
                LOG.error('state file %s cannot be read (%s): starting without it; the robot\'s original DWA '
                          'and CPU values are unknown', self.path, error)
            return {}
        except ValueError as error:
            LOG.error('state file %s is broken (%s): moved to %s.bad; starting without it, the robot\'s '
                      'original DWA and CPU values are unknown', self.path, error, self.path)
            os.rename(self.path, self.path + '.bad')
            return {}
        with self._lock:
            self._data = dict(data)
        return dict(data)

    def save(self, section, value):
        # type: (str, Any) -> None
        """Set one section and write the file atomically; OSError when the disk refuses."""
        with self._lock:
            self._data[section] = value
            text = json.dumps(self._data, sort_keys=True, indent=1)
            directory = os.path.dirname(os.path.abspath(self.path))
            if not os.path.isdir(directory):
                os.makedirs(directory)
            temporary = self.path + '.tmp'
            with open(temporary, 'w') as stream:
                stream.write(text + '\n')
                stream.flush()
                os.fsync(stream.fileno())
            os.rename(temporary, self.path)

    def remove(self):
        # type: () -> None
        with self._lock:
            self._data = {}
            try:
                os.remove(self.path)
            except OSError as error:
                if os.path.exists(self.path):
                    LOG.error('state file %s not removed (%s): the next start will restore from it',
                              self.path, error)


# The snapshot class of each frequency backend kind (actuators.frequency.make_frequency_backend).
SNAPSHOT_CLASSES = {'cpufreq': CpuFreqSnapshot, 'nvpmodel': NvpModeState,
                    'nvpmodel_cpufreq': CombinedSnapshot}  # type: Dict[str, Any]


def dwa_section(server_name, values):
    # type: (str, Dict[str, float]) -> Dict[str, Any]
    return {'server': server_name, 'values': dict(values)}


def dwa_values(section, server_name, source='state file'):
    # type: (Optional[Dict[str, Any]], str, str) -> Optional[Dict[str, float]]
    """The DWA values a section holds for server_name (None: none, another server's, or unreadable:
    said, naming source and the field)."""
    if not isinstance(section, dict) or section.get('server') != server_name:
        return None
    values = section.get('values')
    if not isinstance(values, dict):
        _unreadable(source, 'dwa.values', 'expected an object, read %r' % (values,), 'DWA')
        return None
    result = {}
    for key, value in values.items():
        if not is_finite_number(value):  # an integer past 1e308 too (math.isfinite: OverflowError)
            _unreadable(source, 'dwa.values.%s' % key, 'expected a finite number, read %r' % (value,), 'DWA')
            return None
        result[str(key)] = float(value)
    return result


def cpu_section(kind, snapshot):
    # type: (str, Any) -> Dict[str, Any]
    """The 'cpu' section for a backend kind's snapshot (any object with to_dict())."""
    return {'backend': kind, 'found': snapshot.to_dict()}


def cpu_snapshot(section, kind, source='state file'):
    # type: (Optional[Dict[str, Any]], str, str) -> Any
    """The backend snapshot a section holds for backend kind (None: none, another backend's, or
    unreadable: said, naming source and the field)."""
    if not isinstance(section, dict) or section.get('backend') != kind or kind not in SNAPSHOT_CLASSES:
        return None
    try:
        return SNAPSHOT_CLASSES[kind].from_dict(section.get('found'), 'cpu.found')
    except SnapshotFormatError as error:
        _unreadable(source, error.field, error.reason, 'CPU')
        return None


def _unreadable(source, field, reason, what):
    # type: (str, str, str, str) -> None
    LOG.error('state file %s: field %s cannot be read (%s): starting without it; the robot\'s original %s '
              'values are unknown (the values set now are taken as found)', source, field, reason, what)
