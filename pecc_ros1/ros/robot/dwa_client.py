"""The link of the speed actuator to DWA: dynamic_reconfigure's Client with every wait bounded.

pecc_ros1.actuators.speed.SpeedActuator is ROS-free and takes a client factory; this is the one pecc_node
(and profile_sweep's ROS backend) gives it. dynamic_reconfigure's Client waits for the server without a
timeout unless given one, and for the parameter descriptions without any: here each wait has a deadline,
and every failure is a SpeedServerUnavailable.
"""
import logging
from typing import Callable, Dict, Optional

import rospy
from dynamic_reconfigure import DynamicReconfigureCallbackException, DynamicReconfigureParameterException
from dynamic_reconfigure.client import Client

from pecc_ros1.actuators.speed import SpeedServerUnavailable

LOG = logging.getLogger(__name__)


class DynamicReconfigureSpeedClient(object):
    """dynamic_reconfigure.client.Client with every wait bounded; raises SpeedServerUnavailable."""

    def __init__(self, server_name, timeout_s, config_callback):
        # type: (str, float, Callable[[Dict], None]) -> None
        self.server_name = server_name
        try:
            self._client = Client(server_name, timeout=timeout_s, config_callback=config_callback)
        except rospy.ROSException as error:
            raise SpeedServerUnavailable('%s/set_parameters: %s' % (server_name, error))
        # update_configuration() would wait for the descriptions without a timeout: wait here, bounded.
        descriptions = self._client.get_parameter_descriptions(timeout=timeout_s)
        config = self._client.get_configuration(timeout=timeout_s)
        if descriptions is None or config is None:
            self.close()
            raise SpeedServerUnavailable('%s: no parameter_descriptions / parameter_updates within %.1f s'
                                         % (server_name, timeout_s))

    def configuration(self):
        # type: () -> Optional[Dict]
        return self._client.config

    def update(self, changes):
        # type: (Dict[str, float]) -> Dict
        try:
            return self._client.update_configuration(dict(changes))
        except (DynamicReconfigureCallbackException, DynamicReconfigureParameterException,
                rospy.ServiceException, rospy.ROSException) as error:
            raise SpeedServerUnavailable('%s/set_parameters %s: %s' % (self.server_name, changes, error))

    def alive(self, timeout_s):
        # type: (float) -> bool
        """The set_parameters service is registered and answers a connection probe."""
        try:
            rospy.wait_for_service(self.server_name + '/set_parameters', timeout_s)
        except Exception:  # ROSException (timeout) or ROSInterruptException (shutting down)
            return False
        return True

    def close(self):
        # type: () -> None
        try:
            self._client.close()
        except Exception as error:  # unregistering from a dying master must not stop a reconnection
            LOG.debug('closing the client of %s: %s', self.server_name, error)
