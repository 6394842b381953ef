"""pecc_node's ~estimate (pecc_ros1/EstimateTask): what a task to a goal would cost, before it is sent.

The path comes from move_base's planner (nav_msgs/GetPlan on ~make_plan_service); the price from
pecc_ros1.estimate, the model PECC-cal decides with. move_base plans for someone else only while it has
no goal ("move_base must be in an inactive state to make a plan for an external user"), so during a
task the task's own goal (within ~estimate_goal_tolerance_m of move_base's current_goal) is priced on
the plan in force from the robot's pose, with what is left of the task's budget, and another goal is
answered "cannot plan now" (point ~make_plan_service at a planner of your own to have it planned).

The service runs in rospy's service thread; the planner call has a deadline (~make_plan_timeout_s), and
the node's lock is held only to read the controller, never across the call.
"""
import math
import threading
from typing import Optional, Tuple

import rospy
from geometry_msgs.msg import PoseStamped
from nav_msgs.srv import GetPlan, GetPlanRequest

from pecc_ros1.estimate import TaskEstimate, estimate_task
from pecc_ros1.route import polyline_length_m
from pecc_ros1.srv import EstimateTask, EstimateTaskRequest, EstimateTaskResponse

REFUSAL_HINT = ('move_base plans for others only while it has no goal; the goal of the task in progress '
                'is priced on its plan, another goal after the task (or with ~make_plan_service on a '
                'planner of your own)')


class PlanUnavailable(Exception):
    """No path to price: the message says why."""


def call_with_deadline(function, timeout_s):
    """function() in a helper thread; its result, its exception, or PlanUnavailable after timeout_s."""
    outcome = {}

    def run():
        try:
            outcome['value'] = function()
        except Exception as error:  # noqa: BLE001  re-raised in the caller's thread
            outcome['error'] = error
    worker = threading.Thread(target=run, name='pecc_make_plan')
    worker.daemon = True
    worker.start()
    worker.join(timeout_s)
    if worker.is_alive():
        raise PlanUnavailable('the planner did not answer within %.1f s' % timeout_s)
    if 'error' in outcome:
        raise outcome['error']
    return outcome['value']


class EstimateService(object):
    """~estimate of a PeccNode: node.lock, node.controller and node.config.global_frame are read."""

    def __init__(self, node, make_plan_service, timeout_s, goal_tolerance_m, current_goal_topic,
                 battery_budget=None):
        self.node = node
        self.make_plan_service = make_plan_service
        self.timeout_s = float(timeout_s)
        self.goal_tolerance_m = float(goal_tolerance_m)
        self.battery_budget = battery_budget  # ros.robot.battery_source.BatterySource, or None
        self.current_goal = None  # type: Optional[Tuple[float, float]]
        self.answered = 0
        self.failed = 0
        rospy.Subscriber(current_goal_topic, PoseStamped, self._on_current_goal, queue_size=2)
        self.service = rospy.Service('~estimate', EstimateTask, self._on_estimate)

    def _on_current_goal(self, msg):
        self.current_goal = (msg.pose.position.x, msg.pose.position.y)

    # ------------------------------------------------------------------ the service
    def _on_estimate(self, request):
        try:
            response = self._estimate(request)
        except (PlanUnavailable, ValueError) as error:
            self.failed += 1
            return EstimateTaskResponse(success=False, message=str(error), budget_j=math.nan,
                                        battery_available_j=math.nan)
        self.answered += 1
        return response

    def _estimate(self, request):
        goal_xy = (request.goal.pose.position.x, request.goal.pose.position.y)
        if not all(math.isfinite(value) for value in goal_xy):
            raise ValueError('goal (%r, %r) is not a finite position' % goal_xy)
        own, length_m, task_budget_j, start_xy = self._task_view(goal_xy)
        if own and not request.start.header.frame_id:
            message = 'the task in progress: priced on the plan in force from the robot\'s pose'
        else:
            length_m = self._plan_length_m(request, start_xy)
            message = 'path from %s' % self.make_plan_service
        with self.node.lock:
            controller = self.node.controller
            settings = controller.settings
            if request.rd_des_m > 0.0:
                settings = settings.copy(rd_des_m=float(request.rd_des_m))
            policy = controller.policy if own else None
            budget_j = self._budget_j(request.budget_j, own, task_budget_j)
            estimate = estimate_task(controller.profile, settings, length_m, budget_j, policy,
                                     controller.power_ratio_prior)
        return self._response(estimate, own, message)

    def _task_view(self, goal_xy):
        # type: (Tuple[float, float]) -> Tuple[bool, Optional[float], Optional[float], Optional[Tuple[float, float]]]
        """(the goal is the task's own, d_r of the plan in force, E_avail of the task, robot's pose)."""
        with self.node.lock:
            controller = self.node.controller
            pose = controller.last_pose
            remaining_m = controller.remaining_distance_m
            available_j = controller.control_state(rospy.get_time()).energy_available_j
            active = controller.task_active
        current = self.current_goal
        own = (active and current is not None and remaining_m is not None
               and math.hypot(goal_xy[0] - current[0], goal_xy[1] - current[1]) <= self.goal_tolerance_m)
        return own, remaining_m, (available_j if own else None), pose

    def _budget_j(self, requested_j, own, task_available_j):
        # type: (float, bool, Optional[float]) -> Optional[float]
        """The request's budget; 0: the task's E_avail for its own goal, else what the next task gets."""
        if requested_j > 0.0:
            return float(requested_j)
        if requested_j < 0.0 or math.isnan(requested_j):
            raise ValueError('budget %r J: 0 (the node\'s) or a positive number of joules' % requested_j)
        if own:
            return task_available_j if task_available_j and task_available_j > 0.0 else None
        controller = self.node.controller
        if controller.pending_budget_j is not None:
            return controller.pending_budget_j
        battery = self.battery_budget.budget_j() if self.battery_budget is not None else None
        return battery if battery is not None else (controller.default_budget_j or None)

    def _plan_length_m(self, request, start_xy):
        # type: (EstimateTaskRequest, Optional[Tuple[float, float]]) -> float
        plan_request = GetPlanRequest()
        plan_request.goal = request.goal
        if request.start.header.frame_id:
            plan_request.start = request.start
        else:
            if start_xy is None:
                raise PlanUnavailable('no pose of the robot yet: give the start')
            plan_request.start.header.frame_id = self.node.config.global_frame
            plan_request.start.header.stamp = rospy.Time.now()
            plan_request.start.pose.position.x, plan_request.start.pose.position.y = start_xy
            plan_request.start.pose.orientation.w = 1.0
        if not plan_request.goal.header.frame_id:
            plan_request.goal.header.frame_id = self.node.config.global_frame
        try:
            rospy.wait_for_service(self.make_plan_service, timeout=self.timeout_s)
            proxy = rospy.ServiceProxy(self.make_plan_service, GetPlan)
            plan = call_with_deadline(lambda: proxy(plan_request).plan, self.timeout_s)
        except rospy.ROSException as error:
            raise PlanUnavailable('%s: not available (%s)' % (self.make_plan_service, error))
        except rospy.ServiceException as error:
            raise PlanUnavailable('cannot plan now: %s: %s (%s)' % (self.make_plan_service, error, REFUSAL_HINT))
        points = [(pose.pose.position.x, pose.pose.position.y) for pose in plan.poses]
        if len(points) < 2:
            raise PlanUnavailable('%s found no path to (%.2f, %.2f)' % (
                self.make_plan_service, request.goal.pose.position.x, request.goal.pose.position.y))
        return polyline_length_m(points)

    def _response(self, estimate, own, message):
        # type: (TaskEstimate, bool, str) -> EstimateTaskResponse
        response = EstimateTaskResponse(success=True, message=message)
        response.plan_length_m = estimate.plan_length_m
        response.expected_extra_m = estimate.expected_extra_m
        response.model = estimate.source
        response.used_plan_in_force = own
        response.rd_infeasible = not estimate.rd_feasible
        for prefix, pair in (('ee_', estimate.ee), ('fastest_', estimate.fastest)):
            for name in ('f_hz', 's_max_mps', 'time_s', 'energy_j'):
                setattr(response, prefix + name, getattr(pair, name))
        response.pareto_time_s = [time_s for time_s, _ in estimate.pareto]
        response.pareto_energy_j = [energy_j for _, energy_j in estimate.pareto]
        response.budget_j = math.nan if estimate.budget_j is None else estimate.budget_j
        response.cal_time_s = estimate.cal_time_s
        response.cal_ebu = estimate.cal_ebu
        response.budget_insufficient = estimate.budget_insufficient
        response.least_budget_j = estimate.least_budget_j if estimate.budget_j is not None else estimate.least_energy_j
        available_j = self.battery_budget.available_j() if self.battery_budget is not None else None
        response.battery_available_j = math.nan if available_j is None else available_j
        response.battery_insufficient = False
        if available_j is not None and estimate.least_energy_j > available_j:
            response.battery_insufficient = True
            response.message += '; the battery has %.0f J left, the task needs at least %.0f J' % (
                available_j, estimate.least_energy_j)
        return response

