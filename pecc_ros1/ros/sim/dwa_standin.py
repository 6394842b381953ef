"""A stand-in for move_base's DWAPlannerROS dynamic_reconfigure server (tests and the simulator).

It serves cfg/DWAPlanner.cfg (DWA's real parameter names, defaults and limits) at
/move_base/DWAPlannerROS (~namespace), so pecc_node talks to it exactly as to move_base. Like the C++
server it merges partial updates, clamps out-of-range values, mirrors the values on the parameter server
(a restarted server starts from them), and honours restore_defaults (back to the values it started with).
The effective speed cap of a differential-drive robot, min(max_vel_x, max_vel_trans), is in cap_mps.

    rosrun pecc_ros1 dwa_standin _namespace:=/move_base/DWAPlannerROS
"""
import threading
from typing import Callable, Dict, Optional

import rospy
from dynamic_reconfigure.server import Server

from pecc_ros1.cfg import DWAPlannerConfig
from pecc_ros1.param_checks import check_text
from pecc_ros1.ros import params

DEFAULT_NAMESPACE = '/move_base/DWAPlannerROS'


class DwaStandin(object):
    def __init__(self, namespace=DEFAULT_NAMESPACE, on_update=None):
        # type: (str, Optional[Callable[[Dict], None]]) -> None
        self._lock = threading.Lock()
        self._on_update = on_update
        self._startup_config = None  # type: Optional[Dict]
        self.config = None  # type: Optional[Dict]
        self.updates = 0
        self.server = Server(DWAPlannerConfig, self._reconfigure, namespace=namespace)

    def _reconfigure(self, config, level):
        with self._lock:
            if self._startup_config is None:
                self._startup_config = dict(config)
            if config.get('restore_defaults'):
                # dwa_local_planner: restore_defaults puts back the configuration it started with.
                config.update(self._startup_config)
                config['restore_defaults'] = False
            self.config = dict(config)
            self.updates += 1
        if self._on_update is not None:
            self._on_update(dict(config))
        return config

    @property
    def cap_mps(self):
        # type: () -> float
        """The speed DWA lets a differential-drive robot reach: min(max_vel_x, max_vel_trans)."""
        with self._lock:
            config = self.config
        assert config is not None, 'the server calls back with its first configuration as it starts'
        return min(config['max_vel_x'], config['max_vel_trans'])


def main():
    rospy.init_node('dwa_standin')
    namespace = params.get('namespace', DEFAULT_NAMESPACE, check_text)
    standin = DwaStandin(namespace)
    rospy.loginfo('DWA stand-in serving %s (cap %.3f m/s)', namespace, standin.cap_mps)
    rospy.spin()
    return 0
