"""SimSession: the simulated AGR across navigation tasks, the state behind the sim_agr ROS node (ROS-free).

A session is one robot on one clock (time_s, the sim time it publishes on /clock). It runs at a CPU
frequency and a DWA speed cap, and is either driving a task (an AgrSim on a route, started at the goal's
acceptance) or standing idle at a pose. The node turns goals, cancels, DWA updates and cpufreq writes
into calls here, and what advance() reports (planning cycles, replans, the end of a task) into messages.

Goals (plan_goal), in this order:
1. a named route's goal (within goal_tolerance_m): drive that route from its start. The robot is put at
   the route's start when the goal is accepted (a teleport when it stood elsewhere; the summary says so);
   the task's seed is seed + seed_increment x (tasks driven before), so runs of one route meet the same
   unknown obstacles unless an increment is set;
2. a named route's start: the robot is put there at once and the goal succeeds (a reset, not driven);
3. the robot's own position: succeeds at once;
4. anything else, by unmatched_goal: 'straight' drives a straight leg from the robot to the goal (no
   unknown obstacles on it), 'route' drives default_route from its start, 'reject' aborts the goal.
The goal's orientation is not simulated: the robot ends with the heading of the path's last segment.

Energy: every rail is integrated over the whole session, idle time included (idle: the computing and
sensor rails at the current pair, the motor boards on standby). read_rails() gives each rail's mean
power since the previous read plus the power sensors' noise, as an INA publisher would report it. A
task's ground truth (true_energy_j) is its AgrSim's, from acceptance to the end.
"""
import collections
import math
from typing import Dict, List, Optional, Tuple, Union

from pecc_ros1.sim import compute
from pecc_ros1.sim.drive import RailReadout, SensorNoise
from pecc_ros1.sim.params import DEFAULT_PARAMS, SimParams
from pecc_ros1.sim.physics import DEFAULT_F_HZ, DEFAULT_S_MAX_MPS, AgrSim
from pecc_ros1.sim.planning import PlanningCycle
from pecc_ros1.sim.routes import ROUTES, Route, get_route
from pecc_ros1.sim.run import summarize

GOAL_ROUTE = 'route'
GOAL_ROUTE_START = 'route_start'
GOAL_ALREADY_THERE = 'already_there'
GOAL_STRAIGHT = 'straight'
GOAL_REJECTED = 'rejected'
UNMATCHED_GOAL_POLICIES = ('straight', 'route', 'reject')

OUTCOME_SUCCEEDED = 'succeeded'
OUTCOME_ABORTED = 'aborted'
OUTCOME_PREEMPTED = 'preempted'

MIN_CAP_MPS = 1e-3       # a DWA cap of 0 m/s: the robot creeps, never makes progress, and is aborted as stuck
STRAIGHT_ROUTE_NAME = 'straight'

GoalPlan = collections.namedtuple('GoalPlan', 'kind route message')
GoalPlan.__doc__ = """What a goal means: kind (GOAL_*), the Route to drive (None for an immediate answer or
a rejection; for GOAL_ROUTE_START the route whose start the robot is put at) and a message for the log."""

SessionEvents = collections.namedtuple('SessionEvents', 'cycles replanned finished')
SessionEvents.__doc__ = """What one advance() brought: cycles, the PlanningCycles whose cmd_vel was published
(stamps in session time); replanned, True when the global plan changed; finished, the task's summary
dict when it ended (goal reached or failed), else None."""


def _distance_m(a_xy, b_xy):
    # type: (Tuple[float, float], Tuple[float, float]) -> float
    return math.hypot(a_xy[0] - b_xy[0], a_xy[1] - b_xy[1])


def route_start_pose(route):
    # type: (Route) -> Tuple[float, float, float]
    """(x, y, yaw) where a route starts, heading along its first segment."""
    (x0, y0), (x1, y1) = route.waypoints_xy_m[0], route.waypoints_xy_m[1]
    return float(x0), float(y0), math.atan2(y1 - y0, x1 - x0)


def route_goal_xy(route):
    # type: (Route) -> Tuple[float, float]
    x, y = route.waypoints_xy_m[-1]
    return float(x), float(y)


def plan_goal(goal_xy, robot_xy, default_route, tolerance_m=0.5, unmatched_goal='straight', routes=None):
    # type: (Tuple[float, float], Tuple[float, float], Route, float, str, Optional[Dict[str, Route]]) -> GoalPlan
    """What a goal at goal_xy [m, map frame] means for a robot at robot_xy (see the module docstring)."""
    routes = ROUTES if routes is None else routes
    if not all(math.isfinite(value) for value in goal_xy):
        return GoalPlan(GOAL_REJECTED, None, 'goal position %r is not finite' % (goal_xy,))
    for route in routes.values():
        if _distance_m(goal_xy, route_goal_xy(route)) <= tolerance_m:
            return GoalPlan(GOAL_ROUTE, route, 'route %s (%.1f m)' % (route.name, route.length_m))
    for route in routes.values():
        if _distance_m(goal_xy, route_start_pose(route)[:2]) <= tolerance_m:
            return GoalPlan(GOAL_ROUTE_START, route, 'the start of route %s: the robot is put there' % route.name)
    if _distance_m(goal_xy, robot_xy) <= tolerance_m:
        return GoalPlan(GOAL_ALREADY_THERE, None, 'the robot is already there')
    if unmatched_goal == 'route':
        return GoalPlan(GOAL_ROUTE, default_route, 'no route ends there: default route %s' % default_route.name)
    if unmatched_goal == 'straight':
        leg = Route(STRAIGHT_ROUTE_NAME, [robot_xy, goal_xy], max_unknown_obstacles=0,
                    description='straight leg to a goal that is no route\'s')
        return GoalPlan(GOAL_STRAIGHT, leg, 'a straight leg of %.1f m' % leg.length_m)
    return GoalPlan(GOAL_REJECTED, None, 'no route ends at (%.2f, %.2f) and ~unmatched_goal is reject' % goal_xy)


def _obstacles_of(route, unknown):
    return [tuple(obstacle) for obstacle in route.known_obstacles] + \
        [(obstacle.x_m, obstacle.y_m, obstacle.radius_m) for obstacle in unknown]


def idle_rail_power_w(f_hz, s_max_mps, params=DEFAULT_PARAMS):
    # type: (float, float, SimParams) -> Dict[str, float]
    """True power of each rail of a robot standing still: computing and sensors, motor boards on standby."""
    rails, _total = compute.static_rails_w(f_hz, s_max_mps, params)
    rails[compute.MOTOR_RAIL] = params.motor_standby_w
    return rails


class _Task(object):
    """The task in progress: its AgrSim and where its time starts on the session clock."""

    def __init__(self, task_id, kind, sim, start_s, teleported):
        self.task_id = task_id
        self.kind = kind
        self.sim = sim
        self.start_s = start_s
        self.teleported = teleported
        self.obstacles_xyr = _obstacles_of(sim.course.route, sim.course.unknown)


class SimSession(object):
    def __init__(self, default_route='PT', seed=0, seed_increment=0, params=None, f_hz=DEFAULT_F_HZ,
                 s_max_mps=DEFAULT_S_MAX_MPS, obstacle_count=None, goal_tolerance_m=0.5,
                 unmatched_goal='straight'):
        # type: (Union[str, Route], int, int, Optional[SimParams], float, float, Optional[int], float, str) -> None
        if unmatched_goal not in UNMATCHED_GOAL_POLICIES:
            raise ValueError('unmatched_goal %r: one of %s' % (unmatched_goal, ', '.join(UNMATCHED_GOAL_POLICIES)))
        if not (math.isfinite(goal_tolerance_m) and goal_tolerance_m > 0.0):
            raise ValueError('goal_tolerance_m must be > 0, got %r' % goal_tolerance_m)
        self.default_route = get_route(default_route)
        self.seed = int(seed)
        self.seed_increment = int(seed_increment)
        self.params = DEFAULT_PARAMS if params is None else params
        self.obstacle_count = obstacle_count
        self.goal_tolerance_m = float(goal_tolerance_m)
        self.unmatched_goal = unmatched_goal
        self._f_hz = float(f_hz)
        self._cap_mps = max(float(s_max_mps), MIN_CAP_MPS)
        self.time_s = 0.0
        self.tasks_driven = 0
        self._task = None  # type: Optional[_Task]
        self._idle_pose = route_start_pose(self.default_route)
        self._idle_obstacles = _obstacles_of(self.default_route, ())
        self._rail_j = dict((rail, 0.0) for rail in compute.RAILS)
        self._readout = RailReadout(SensorNoise('session:%d' % self.seed, self.params), 0.0, self._rail_j)
        self._cycles = []  # type: List[PlanningCycle]

    # ------------------------------------------------------------------ controls
    @property
    def f_hz(self):
        # type: () -> float
        return self._f_hz

    @property
    def s_max_mps(self):
        # type: () -> float
        return self._cap_mps

    def set_cpu_frequency(self, f_hz):
        # type: (float) -> None
        f_hz = float(f_hz)
        if not (math.isfinite(f_hz) and f_hz > 0.0):
            raise ValueError('f_hz must be a finite number > 0, got %r' % f_hz)
        self._f_hz = f_hz
        if self._task is not None:
            self._task.sim.set_cpu_frequency(f_hz)

    def set_speed_cap(self, s_max_mps):
        # type: (float) -> None
        """The DWA cap min(max_vel_x, max_vel_trans) [m/s]; 0 (or less) is taken as MIN_CAP_MPS."""
        s_max_mps = float(s_max_mps)
        if math.isnan(s_max_mps):
            raise ValueError('s_max_mps is nan')
        self._cap_mps = max(s_max_mps, MIN_CAP_MPS)
        if self._task is not None:
            self._task.sim.set_speed_cap(self._cap_mps)

    # ------------------------------------------------------------------ state
    @property
    def active(self):
        # type: () -> bool
        return self._task is not None

    @property
    def task_id(self):
        # type: () -> Optional[str]
        return None if self._task is None else self._task.task_id

    @property
    def task_teleported(self):
        # type: () -> bool
        """The task in progress began by putting the robot at its route's start (it stood elsewhere)."""
        return self._task is not None and self._task.teleported

    @property
    def sim(self):
        # type: () -> Optional[AgrSim]
        """The AgrSim of the task in progress (None when idle)."""
        return None if self._task is None else self._task.sim

    @property
    def pose(self):
        # type: () -> Tuple[float, float, float]
        """(x [m], y [m], yaw [rad]) in the map frame."""
        if self._task is None:
            return self._idle_pose
        sim = self._task.sim
        return sim.course.pose_at(sim.travelled_m, self.params.turn_length_m)

    @property
    def speed_mps(self):
        # type: () -> float
        return 0.0 if self._task is None else self._task.sim.speed_mps

    @property
    def yaw_rate_radps(self):
        # type: () -> float
        return 0.0 if self._task is None else self._task.sim.yaw_rate_radps

    @property
    def plan_xy_m(self):
        """The current global plan (N x 2 [m], map frame), None when idle."""
        return None if self._task is None else self._task.sim.plan_xy_m

    @property
    def plan_version(self):
        # type: () -> int
        return 0 if self._task is None else self._task.sim.plan_version

    @property
    def next_cmd_stamp_s(self):
        # type: () -> float
        """Session time of the next cmd_vel (inf when idle): the node ends a clock step there."""
        if self._task is None:
            return math.inf
        return self._task.start_s + self._task.sim.next_cmd_stamp_s

    @property
    def cycle_scan_stamp_s(self):
        # type: () -> Optional[float]
        """Session time of the scan the planning cycle in progress works on (None when idle)."""
        if self._task is None:
            return None
        return self._task.start_s + self._task.sim.cycle_scan_stamp_s

    @property
    def obstacles_xyr(self):
        # type: () -> List[Tuple[float, float, float]]
        """Obstacles physically there (the map's and the task's unknown ones): (x, y, radius) [m]."""
        if self._task is None:
            return self._idle_obstacles
        return self._task.obstacles_xyr

    @property
    def true_energy_j(self):
        # type: () -> float
        """Ground truth of the task in progress (0 when idle; a finished task's is in its summary)."""
        return 0.0 if self._task is None else self._task.sim.true_energy_j

    def true_rail_energy_j(self):
        # type: () -> Dict[str, float]
        """Energy of each rail since the session started, idle time included [J]."""
        return dict(self._rail_j)

    def true_rail_power_w(self):
        # type: () -> Dict[str, float]
        if self._task is None:
            return idle_rail_power_w(self._f_hz, self._cap_mps, self.params)
        return self._task.sim.true_rail_power_w()

    # ------------------------------------------------------------------ tasks
    def plan_goal(self, x_m, y_m):
        # type: (float, float) -> GoalPlan
        return plan_goal((float(x_m), float(y_m)), self.pose[:2], self.default_route, self.goal_tolerance_m,
                         self.unmatched_goal)

    def start_task(self, task_id, goal_plan):
        # type: (str, GoalPlan) -> Optional[Dict[str, object]]
        """Start driving goal_plan (a task in progress is preempted first: its summary is lost to the
        caller, so cancel it first to keep it). Returns the summary at once for goals that need no
        driving (already there, route start); None when a task started."""
        if self._task is not None:
            self.cancel_task()
        kind, route = goal_plan.kind, goal_plan.route
        if kind == GOAL_REJECTED:
            raise ValueError('start_task: a rejected goal (%s)' % goal_plan.message)
        if kind in (GOAL_ALREADY_THERE, GOAL_ROUTE_START):
            teleported = False
            if kind == GOAL_ROUTE_START:
                start = route_start_pose(route)
                teleported = _distance_m(start[:2], self._idle_pose[:2]) > self.goal_tolerance_m
                self._idle_pose = start
                self._idle_obstacles = _obstacles_of(route, ())
            return self._immediate_summary(task_id, kind, route, teleported)
        seed = self.seed + self.seed_increment * self.tasks_driven
        sim = AgrSim(route, seed, params=self.params, f_hz=self._f_hz, s_max_mps=self._cap_mps,
                     obstacle_count=None if kind == GOAL_STRAIGHT else self.obstacle_count, record_cycles=False)
        start_xy = (sim.x_m, sim.y_m)
        teleported = _distance_m(start_xy, self._idle_pose[:2]) > self.goal_tolerance_m
        sim.add_cycle_listener(self._cycles.append)
        self._task = _Task(task_id, kind, sim, self.time_s, teleported)
        self.tasks_driven += 1
        return None

    def cancel_task(self, outcome=OUTCOME_PREEMPTED):
        # type: (str) -> Optional[Dict[str, object]]
        """Stop the task in progress where the robot is (at once: no braking is simulated); its summary."""
        if self._task is None:
            return None
        return self._end_task(outcome)

    # ------------------------------------------------------------------ time
    def advance(self, dt_s):
        # type: (float) -> SessionEvents
        """Advance the session clock by dt_s [s] (the task, and every rail's energy)."""
        dt_s = float(dt_s)
        if not (math.isfinite(dt_s) and dt_s >= 0.0):
            raise ValueError('advance: dt_s must be finite and >= 0, got %r' % dt_s)
        finished = None
        replanned = False
        task = self._task
        if task is None:
            self._add_idle_energy(dt_s)
        else:
            sim = task.sim
            version, before_s, before_j = sim.plan_version, sim.time_s, sim.true_rail_energy_j()
            sim.step(dt_s)
            for rail, energy_j in sim.true_rail_energy_j().items():
                self._rail_j[rail] += energy_j - before_j[rail]
            replanned = sim.plan_version != version
            if sim.done:
                finished = self._end_task(OUTCOME_SUCCEEDED if sim.succeeded else OUTCOME_ABORTED)
                self._add_idle_energy(dt_s - (sim.time_s - before_s))
        self.time_s += dt_s
        start_s = 0.0 if task is None else task.start_s   # idle: no cycles
        cycles = [cycle._replace(scan_stamp_s=cycle.scan_stamp_s + start_s,
                                 cmd_stamp_s=cycle.cmd_stamp_s + start_s) for cycle in self._cycles]
        del self._cycles[:]
        return SessionEvents(cycles, replanned, finished)

    def read_rails(self):
        # type: () -> Dict[str, float]
        """Each rail's mean power since the previous read [W], with the power sensors' noise (the
        instantaneous power when no time passed)."""
        return self._readout.read(self.time_s, self._rail_j, self.true_rail_power_w())

    # ------------------------------------------------------------------ internals
    def _add_idle_energy(self, dt_s):
        if dt_s <= 0.0:
            return
        for rail, power_w in idle_rail_power_w(self._f_hz, self._cap_mps, self.params).items():
            self._rail_j[rail] += power_w * dt_s

    def _end_task(self, outcome):
        # type: (str) -> Dict[str, object]
        task = self._task
        if task is None:
            raise RuntimeError('no task in progress')
        sim = task.sim
        self._idle_pose = self.pose
        self._idle_obstacles = self.obstacles_xyr
        self._task = None
        summary = summarize(sim)
        record = collections.OrderedDict([
            ('task_id', task.task_id), ('kind', task.kind), ('route', sim.route.name), ('seed', sim.seed),
            ('outcome', outcome), ('failure_reason', sim.failure_reason), ('teleported', task.teleported),
            ('start_stamp_s', task.start_s), ('end_stamp_s', task.start_s + sim.time_s),
            ('duration_s', sim.time_s), ('distance_m', sim.travelled_m), ('true_energy_j', sim.true_energy_j),
            ('rail_energy_j', sim.true_rail_energy_j()), ('plan_version', sim.plan_version),
            ('latency_mean_s', summary.latency_mean_s), ('latency_p95_s', summary.latency_p95_s),
            ('avg_speed_mps', summary.avg_speed_mps), ('rd_m', summary.rd_m),
            ('watchdog_releases', sim.watchdog_releases), ('f_hz', sim.f_hz), ('s_max_mps', sim.s_max_mps),
        ])
        return record

    def _immediate_summary(self, task_id, kind, route, teleported):
        return collections.OrderedDict([
            ('task_id', task_id), ('kind', kind), ('route', route.name if route is not None else None),
            ('seed', None), ('outcome', OUTCOME_SUCCEEDED), ('failure_reason', None), ('teleported', teleported),
            ('start_stamp_s', self.time_s), ('end_stamp_s', self.time_s), ('duration_s', 0.0),
            ('distance_m', 0.0), ('true_energy_j', 0.0), ('rail_energy_j', {}), ('plan_version', 0),
            ('latency_mean_s', math.nan), ('latency_p95_s', math.nan), ('avg_speed_mps', 0.0),
            ('rd_m', math.nan), ('watchdog_releases', 0), ('f_hz', self._f_hz), ('s_max_mps', self._cap_mps),
        ])
