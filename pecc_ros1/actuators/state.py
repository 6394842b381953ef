"""What the actuators found before PECC's first write, kept on disk until PECC has put it back.

ROS-free. A node killed with SIGKILL (or a power cut) cannot restore what it changed, and a restarted
node would take the leftover DWA caps and CPU settings for the robot's own. So the values found at the
first start are written here, atomically (a temporary file, fsync, rename), before PECC's first write;
a start that finds the file restores from it; a complete restore at shutdown removes it.

Sections: 'dwa' {'server', 'values'} (readable JSON) and 'cpu' {'backend', 'found' (readable), 'pickle'
(the backend's own snapshot, base64: cpufreq and nvpmodel snapshots are objects)}.
"""
import base64
import json
import logging
import os
import pickle
import threading
from typing import Any, Dict, Optional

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
                LOG.error('state file %s cannot be read (%s): the values found at the first start are lost',
                          self.path, error)
            return {}
        except ValueError as error:
            LOG.error('state file %s is broken (%s): moved to %s.bad', self.path, error, self.path)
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


def dwa_section(server_name, values):
    # type: (str, Dict[str, float]) -> Dict[str, Any]
    return {'server': server_name, 'values': dict(values)}


def dwa_values(section, server_name):
    # type: (Optional[Dict[str, Any]], str) -> Optional[Dict[str, float]]
    """The DWA values a section holds for server_name (None: none, or another server's)."""
    if not isinstance(section, dict) or section.get('server') != server_name:
        return None
    values = section.get('values')
    if not isinstance(values, dict):
        return None
    return {str(key): float(value) for key, value in values.items()}


def cpu_section(kind, snapshot):
    # type: (str, Any) -> Dict[str, Any]
    return {'backend': kind, 'found': repr(snapshot),
            'pickle': base64.b64encode(pickle.dumps(snapshot, protocol=2)).decode('ascii')}


def cpu_snapshot(section, kind):
    # type: (Optional[Dict[str, Any]], str) -> Any
    """The backend snapshot a section holds for backend kind (None: none, another backend's, or broken)."""
    if not isinstance(section, dict) or section.get('backend') != kind:
        return None
    try:
        return pickle.loads(base64.b64decode(section['pickle'].encode('ascii')))
    except Exception as error:  # a broken section: nothing to restore from, said
        LOG.error('state file: the CPU settings found at the first start cannot be read back: %s', error)
        return None
