"""CmdVelSession: the simulated AGR under the real move_base across tasks, behind sim_agr (ROS-free).

The counterpart of pecc_ros1.sim.session.SimSession for `sim_agr ~move_base real`: here the navigation
stack is the real one, so the session holds no planner. It is one robot (CmdVelRobot) in one world
(World: the route's corridor, its map and the seed's unknown obstacles) on one clock. The robot stands
at the route's start until move_base commands it; reset() puts it back there for the next run (with a new
seed's obstacles when the seed changed). A task is what move_base is given: start_task() at its goal,
end_task() at its result, with the ground truth of the energy, time and distance in between.

Energy: every rail is integrated over the whole session, idle time included, by the robot's own drive
and rails; read_rails() reports them as an INA publisher would (pecc_ros1.sim.drive.RailReadout).
"""
import collections
from typing import Dict, Optional, Tuple, Union

from pecc_ros1.sim.cmd_vel_robot import CmdVelRobot
from pecc_ros1.sim.drive import RailReadout, SensorNoise
from pecc_ros1.sim.params import DEFAULT_PARAMS, SimParams
from pecc_ros1.sim.physics import DEFAULT_F_HZ, DEFAULT_S_MAX_MPS
from pecc_ros1.sim.routes import Route
from pecc_ros1.sim.session import route_start_pose
from pecc_ros1.sim.world import DEFAULT_CORRIDOR_HALF_WIDTH_M, DEFAULT_RESOLUTION_M, World

_Task = collections.namedtuple('_Task', 'task_id start_s start_j start_rail_j start_odometer_m bumps')


class CmdVelSession(object):
    def __init__(self, route='RS', seed=0, params=None, f_hz=DEFAULT_F_HZ, s_max_mps=DEFAULT_S_MAX_MPS,
                 obstacle_count=None, corridor_half_width_m=DEFAULT_CORRIDOR_HALF_WIDTH_M,
                 resolution_m=DEFAULT_RESOLUTION_M, blocked_at_m=None):
        # type: (str, int, Optional[SimParams], float, float, Optional[int], float, float, Optional[float]) -> None
        self.params = DEFAULT_PARAMS if params is None else params
        self._obstacle_count = obstacle_count
        self._corridor_half_width_m = corridor_half_width_m
        self._resolution_m = resolution_m
        self._blocked_at_m = blocked_at_m
        self.world = self._make_world(route, seed)
        self.robot = CmdVelRobot(route_start_pose(self.world.route), self.world, self.params, f_hz, s_max_mps)
        self._readout = RailReadout(SensorNoise('cmd_vel_session:%d' % int(seed), self.params), 0.0,
                                    self.robot.true_rail_energy_j())
        self._task = None  # type: Optional[_Task]
        self.tasks_finished = 0

    def _make_world(self, route, seed):
        # type: (Union[str, Route], int) -> World
        return World(route, seed, self.params, self._obstacle_count, self._corridor_half_width_m, self._resolution_m,
                     self._blocked_at_m)

    # ------------------------------------------------------------------ the robot
    @property
    def time_s(self):
        # type: () -> float
        return self.robot.time_s

    @property
    def seed(self):
        # type: () -> int
        return self.world.seed

    @property
    def route(self):
        # type: () -> str
        return self.world.route.name

    @property
    def pose(self):
        # type: () -> Tuple[float, float, float]
        return self.robot.pose

    @property
    def speed_mps(self):
        # type: () -> float
        return self.robot.speed_mps

    @property
    def yaw_rate_radps(self):
        # type: () -> float
        return self.robot.yaw_rate_radps

    @property
    def f_hz(self):
        # type: () -> float
        return self.robot.f_hz

    @property
    def s_max_mps(self):
        # type: () -> float
        return self.robot.s_max_mps

    def set_cpu_frequency(self, f_hz):
        # type: (float) -> None
        self.robot.set_cpu_frequency(f_hz)

    def set_speed_cap(self, s_max_mps):
        # type: (float) -> None
        self.robot.set_speed_cap(s_max_mps)

    def command(self, speed_mps, yaw_rate_radps):
        # type: (float, float) -> float
        return self.robot.command(speed_mps, yaw_rate_radps)

    def advance(self, dt_s):
        # type: (float) -> None
        self.robot.advance(dt_s)

    def reset(self, seed=None):
        # type: (Optional[int]) -> str
        """Put the robot standing at the route's start; a new seed brings its own unknown obstacles."""
        if seed is not None and int(seed) != self.world.seed:
            self.world = self._make_world(self.world.route, int(seed))
            self.robot.world = self.world
        self.robot.teleport(route_start_pose(self.world.route))
        return 'robot at the start of route %s, seed %d (%d unknown obstacle(s))' % (
            self.world.route.name, self.world.seed, len(self.world.course.unknown))

    # ------------------------------------------------------------------ energy
    def true_rail_energy_j(self):
        # type: () -> Dict[str, float]
        return self.robot.true_rail_energy_j()

    def true_rail_power_w(self):
        # type: () -> Dict[str, float]
        return self.robot.true_rail_power_w()

    @property
    def true_energy_j(self):
        # type: () -> float
        """Ground truth of the task in progress (0 when there is none)."""
        return 0.0 if self._task is None else self.robot.true_energy_j - self._task.start_j

    def read_rails(self):
        # type: () -> Dict[str, float]
        return self._readout.read(self.time_s, self.true_rail_energy_j(), self.true_rail_power_w())

    # ------------------------------------------------------------------ tasks
    @property
    def active(self):
        # type: () -> bool
        return self._task is not None

    @property
    def task_id(self):
        # type: () -> Optional[str]
        return None if self._task is None else self._task.task_id

    def start_task(self, task_id):
        # type: (str) -> Optional[Dict[str, object]]
        """move_base took a goal; returns the summary of a task it replaces (None when there was none)."""
        replaced = self.end_task('preempted') if self._task is not None else None
        robot = self.robot
        self._task = _Task(task_id, robot.time_s, robot.true_energy_j, robot.true_rail_energy_j(), robot.odometer_m,
                           robot.bumps)
        return replaced

    def end_task(self, outcome):
        # type: (str) -> Optional[Dict[str, object]]
        """move_base ended the task (outcome: succeeded, aborted, preempted...); its summary."""
        task, self._task = self._task, None
        if task is None:
            return None
        robot = self.robot
        self.tasks_finished += 1
        rail_j = robot.true_rail_energy_j()
        duration_s = robot.time_s - task.start_s
        distance_m = robot.odometer_m - task.start_odometer_m
        return collections.OrderedDict([
            ('task_id', task.task_id), ('kind', 'move_base'), ('route', self.world.route.name),
            ('seed', self.world.seed), ('outcome', outcome), ('start_stamp_s', task.start_s),
            ('end_stamp_s', robot.time_s), ('duration_s', duration_s), ('distance_m', distance_m),
            ('true_energy_j', robot.true_energy_j - task.start_j),
            ('rail_energy_j', dict((rail, rail_j[rail] - task.start_rail_j[rail]) for rail in rail_j)),
            ('avg_speed_mps', distance_m / duration_s if duration_s > 0.0 else 0.0),
            ('bumps', robot.bumps - task.bumps), ('f_hz', robot.f_hz), ('s_max_mps', robot.s_max_mps),
        ])
