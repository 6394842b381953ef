"""The one reader of a node's private parameters: `~name` with a default, checked, or ConfigError.

Every node of the package (pecc_node, sim_agr, latency_monitor, ina_publisher) reads its parameters
through get(); the rules themselves are the ROS-free checks of pecc_ros1.param_checks, so they are
unit-tested without a master and a bad value is refused at start with a message naming the parameter.
"""
from typing import Callable, Optional, TypeVar, overload

import rospy

from pecc_ros1.param_checks import ConfigError

__all__ = ['ConfigError', 'get']

Checked = TypeVar('Checked')


@overload
def get(name, default):
    # type: (str, object) -> object
    pass


@overload
def get(name, default, check, **check_args):
    # type: (str, object, Callable[..., Checked], **object) -> Checked
    pass


def get(name, default, check=None, **check_args):
    # type: (str, object, Optional[Callable[..., object]], **object) -> object
    """The private parameter ~name (default when it is not set), passed through
    check(value, param='~name', **check_args) when a check is given; ConfigError names the parameter."""
    param = '~' + name
    value = rospy.get_param(param, default)
    if check is None:
        return value
    try:
        return check(value, param=param, **check_args)
    except ConfigError:
        raise
    except (TypeError, ValueError) as error:
        raise ConfigError('%s: %s (got %r)' % (param, error, value))
