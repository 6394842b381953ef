"""A route for move_base: the goals one profiling run drives in order, read from a YAML file (ROS-free).

The ros backend (pecc_ros1.ros.tools.sweep_backend) drives them; this module only parses and checks them.
"""
import os
from typing import Any, List, Optional

import yaml

from pecc_ros1.hardware.cpufreq import is_finite_number
from pecc_ros1.profile import read_text
from pecc_ros1.profiling.sweep import SweepError

MAX_ROUTE_FILE_BYTES = 1024 * 1024  # a route of 10 000 goals is ~400 kB


class Pose2D(object):
    """A goal pose in the route's frame: x_m, y_m [m], yaw_rad [rad]."""

    __slots__ = ('x_m', 'y_m', 'yaw_rad')

    def __init__(self, x_m, y_m, yaw_rad=0.0):
        # type: (float, float, float) -> None
        self.x_m = float(x_m)
        self.y_m = float(y_m)
        self.yaw_rad = float(yaw_rad)

    def __eq__(self, other):
        return isinstance(other, Pose2D) and (self.x_m, self.y_m, self.yaw_rad) == (other.x_m, other.y_m, other.yaw_rad)

    def __repr__(self):
        return 'Pose2D(%g, %g, %g)' % (self.x_m, self.y_m, self.yaw_rad)


class RouteGoals(object):
    """A route for move_base: its name, frame, the goals driven in order, and an optional start pose
    the robot is driven back to (not metered) before each run."""

    def __init__(self, name, goals, frame_id='map', start=None, source='<route>'):
        # type: (str, List[Pose2D], str, Optional[Pose2D], str) -> None
        self.name = name
        self.goals = list(goals)
        self.frame_id = frame_id
        self.start = start
        self.source = source

    def __repr__(self):
        return 'RouteGoals(%r, %d goals, frame %r, start %r)' % (self.name, len(self.goals), self.frame_id, self.start)


def load_route_goals(path):
    # type: (str) -> RouteGoals
    """A route file (YAML)::

        name: AB                 # recorded in the sweep log's route column (default: the file name)
        frame_id: map            # frame of the poses (default map)
        start: {x: 0.0, y: 0.0, yaw: 0.0}   # optional: driven to, unmetered, before each run
        goals:                   # driven in order; one run = all of them
          - {x: 12.5, y: 0.0, yaw: 0.0}
          - {x: 12.5, y: 8.0, yaw: 1.5708}

    SweepError names the file and the field on bad input.
    """
    text = read_text(path, MAX_ROUTE_FILE_BYTES, 'route file', SweepError)
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as error:
        raise SweepError('%s: not valid YAML: %s' % (yaml_error_where(path, error), yaml_error_text(error)))
    except RecursionError:
        raise SweepError('%s: not valid YAML: nested too deep' % path)
    if not isinstance(data, dict):
        raise SweepError('%s: expected a mapping with goals (and name, frame_id, start)' % path)
    unknown = sorted(set(data) - {'name', 'frame_id', 'start', 'goals'}, key=str)
    if unknown:
        raise SweepError('%s: unknown field(s) %s' % (path, ', '.join(str(k) for k in unknown)))
    goals = data.get('goals')
    if not isinstance(goals, list) or not goals:
        raise SweepError('%s: goals must be a non-empty list of {x, y, yaw} poses' % path)
    name = str(data.get('name') or os.path.splitext(os.path.basename(path))[0])
    frame_id = str(data.get('frame_id') or 'map')
    start = _pose(data['start'], '%s: start' % path) if data.get('start') is not None else None
    return RouteGoals(name, [_pose(goal, '%s: goals[%d]' % (path, index)) for index, goal in enumerate(goals)],
                      frame_id=frame_id, start=start, source=path)


def _pose(value, where):
    # type: (Any, str) -> Pose2D
    if not isinstance(value, dict) or 'x' not in value or 'y' not in value:
        raise SweepError('%s: expected {x: .., y: .., yaw: ..} [m, m, rad], got %r' % (where, value))
    unknown = sorted(set(value) - {'x', 'y', 'yaw'}, key=str)
    if unknown:
        raise SweepError('%s: unknown field(s) %s (a pose has x, y, yaw)' % (where, ', '.join(str(k) for k in unknown)))
    numbers = []
    for key in ('x', 'y', 'yaw'):
        number = value.get(key, 0.0)
        if not is_finite_number(number):  # an integer past 1e308 too (math.isfinite: OverflowError)
            raise SweepError('%s: %s must be a finite number, got %r' % (where, key, number))
        numbers.append(float(number))
    return Pose2D(*numbers)


def yaml_error_where(path, error):
    # type: (str, yaml.YAMLError) -> str
    """path:LINE of a YAML error that has a position, else path."""
    mark = getattr(error, 'problem_mark', None) or getattr(error, 'context_mark', None)
    return '%s:%d' % (path, mark.line + 1) if mark is not None else path


def yaml_error_text(error):
    # type: (yaml.YAMLError) -> str
    """A YAML error in one line, without the file excerpt PyYAML adds on the lines after."""
    parts = [getattr(error, name, None) for name in ('context', 'problem')]
    text = ' '.join(str(part) for part in parts if part) or str(error)
    return ' '.join(text.split())
