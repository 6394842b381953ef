"""One navigation task in process: the simulated robot driven by the same TaskController as pecc_node.

The runner plays the part of the ROS graph around pecc_node, without a master:
- the INA publisher: every rail's reading (sim.measured_rail_power_w(), noisy) at rail_rate_hz;
- the global planner: the plan (sim.plan_xy_m) whenever sim.plan_version changes (move_base replans);
- the node's control timer: at control_rate_hz the pose goes in, the controller ticks, and a Decision it
  returns is applied to the robot (speed cap and CPU frequency) and reported back with mark_applied.

So metering, remaining distance, the policies and the decision code are the node's own. The only
liberty taken: the robot is built at the task's first pair (the one decided at t = 0 from the initial
plan), so a constant-pair controller drives exactly the run the oracle simulates for that pair, rather
than its first planning cycle running at whatever the robot was left at.

The energy a run is judged by is the simulator's true energy (sim.true_energy_j); the controller's own
metered energy is recorded next to it.
"""
import collections
import logging
import math
from typing import TYPE_CHECKING, Dict, Optional

from pecc_ros1.controller import TaskController
from pecc_ros1.evaluation.backend import SimBackend
from pecc_ros1.policy import Settings
from pecc_ros1.profile import Profile

if TYPE_CHECKING:  # a backend makes the robot: the runner needs only its interface
    from pecc_ros1.sim.physics import AgrSim

LOG = logging.getLogger(__name__)

DEFAULT_RAIL_RATE_HZ = 20.0
DEFAULT_CONTROL_RATE_HZ = 5.0     # pecc_node's ~control_rate_hz default
MAX_TASK_S = 4000.0               # a runaway guard above the simulator's own timeout

TaskRun = collections.namedtuple('TaskRun', (
    'route seed mode rd_des_m budget_j duration_s energy_j metered_energy_j distance_m succeeded '
    'decisions first_f_hz first_s_max_mps last_f_hz last_s_max_mps plans decision_log'))
TaskRun.__doc__ = """What one task did: travel time [s], true energy [J] (the metric), the controller's
metered energy [J], distance [m], goal reached, the number of decisions applied, the first and last pair,
the number of plans seen, and (when asked for) the controller's decision log."""


class _RobotLink(object):
    """Actuates decisions on the simulated robot, as pecc_node's speed and frequency actuators do."""

    def __init__(self, sim, controller):
        self.sim = sim
        self.controller = controller
        self.plan_version = None  # type: Optional[int]

    def feed_rails(self):
        now_s = self.sim.time_s
        for rail, power_w in self.sim.measured_rail_power_w().items():
            self.controller.on_rail_sample(rail, now_s, power_w)

    def feed_plan(self):
        version = self.sim.plan_version
        if version != self.plan_version:
            self.plan_version = version
            self.controller.on_plan(self.sim.plan_xy_m)

    def control_tick(self):
        self.controller.on_pose(self.sim.x_m, self.sim.y_m)
        decision = self.controller.tick(self.sim.time_s)
        if decision is not None:
            self.apply(decision)
        return decision

    def apply(self, decision):
        self.sim.set_cpu_frequency(decision.f_hz)
        self.sim.set_speed_cap(decision.s_max_mps)
        self.controller.mark_applied(decision)


def run_task(backend, route, seed, profile, settings, budget_j, rail_rate_hz=DEFAULT_RAIL_RATE_HZ,
             control_rate_hz=DEFAULT_CONTROL_RATE_HZ, keep_decisions=False, power_ratio_prior=1.0):
    # type: (SimBackend, str, int, Profile, Settings, float, float, float, bool, float) -> TaskRun
    """Drive route on seed from start to goal under settings with the budget budget_j [J], as the first
    task after pecc_node starts (power_ratio_prior 1) or after one that measured power_ratio_prior."""
    _controller, sim, record = _drive(backend, route, seed, profile, settings, budget_j, rail_rate_hz,
                                      control_rate_hz, power_ratio_prior)
    return _task_run(route, seed, settings, budget_j, sim, record, keep_decisions)


def carried_power_ratio(backend, route, seed, profile, settings, budget_j, rail_rate_hz=DEFAULT_RAIL_RATE_HZ,
                        control_rate_hz=DEFAULT_CONTROL_RATE_HZ, power_ratio_prior=1.0):
    # type: (SimBackend, str, int, Profile, Settings, float, float, float, float) -> float
    """The power ratio pecc_node would carry to its next task after driving this one (run_task's)."""
    controller, _sim, _record = _drive(backend, route, seed, profile, settings, budget_j, rail_rate_hz,
                                       control_rate_hz, power_ratio_prior)
    return controller.power_ratio_prior


def _drive(backend, route, seed, profile, settings, budget_j, rail_rate_hz, control_rate_hz, power_ratio_prior):
    rail_period_s = 1.0 / float(rail_rate_hz)
    control_period_s = 1.0 / float(control_rate_hz)
    controller, link = _start(backend, route, seed, profile, settings, budget_j, power_ratio_prior)
    sim = link.sim
    next_control_s = control_period_s
    while not sim.done and sim.time_s < MAX_TASK_S:
        before_s = sim.time_s
        sim.step(rail_period_s)
        if sim.time_s <= before_s:
            break  # nothing moves any more (the robot is done)
        link.feed_rails()
        link.feed_plan()
        if sim.time_s >= next_control_s - 1e-9 or sim.done:
            next_control_s += control_period_s
            link.control_tick()
    outcome = 'succeeded' if sim.succeeded else 'aborted'
    record = controller.end_task(sim.time_s, outcome)
    return controller, sim, record


def _start(backend, route, seed, profile, settings, budget_j, power_ratio_prior=1.0):
    """The controller and the robot at t = 0, the first decision applied.

    A probe robot gives the rail names, the initial plan and the start pose; the first decision is
    taken from them, and the robot that drives is built at that pair (nothing has happened at t = 0).
    """
    probe = backend.make_sim(route, seed, profile.f_max_hz, profile.s_max_limit_mps)
    rails = sorted(probe.measured_rail_power_w())
    controller = TaskController(profile, settings, rails, default_budget_j=budget_j)
    controller.power_ratio_prior = float(power_ratio_prior)
    link = _RobotLink(probe, controller)
    controller.start_task('%s/%d' % (route, seed), probe.time_s, budget_j)
    link.feed_plan()
    controller.on_pose(probe.x_m, probe.y_m)
    first = controller.tick(probe.time_s)
    if first is not None:
        link.sim = backend.make_sim(route, seed, first.f_hz, first.s_max_mps)
        link.apply(first)
    link.feed_rails()
    return controller, link


def _task_run(route, seed, settings, budget_j, sim, record, keep_decisions):
    # type: (str, int, Settings, float, AgrSim, Dict, bool) -> TaskRun
    decisions = record['decisions']
    first = decisions[0] if decisions else {}
    last = decisions[-1] if decisions else {}
    nan = math.nan
    return TaskRun(
        route=route, seed=int(seed), mode=settings.mode, rd_des_m=settings.rd_des_m, budget_j=float(budget_j),
        duration_s=float(sim.time_s), energy_j=float(sim.true_energy_j),
        metered_energy_j=float(record['energy_j']), distance_m=float(sim.travelled_m),
        succeeded=bool(sim.succeeded), decisions=len(decisions),
        first_f_hz=first.get('f_hz', nan), first_s_max_mps=first.get('s_max_mps', nan),
        last_f_hz=last.get('f_hz', nan), last_s_max_mps=last.get('s_max_mps', nan),
        plans=int(record['plans']), decision_log=list(decisions) if keep_decisions else [])
