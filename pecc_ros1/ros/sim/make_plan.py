"""sim_agr's /move_base/make_plan (nav_msgs/GetPlan), served the way move_base serves it.

move_base answers make_plan only while it has no goal: during a task its planService refuses, logging
"move_base must be in an inactive state to make a plan for an external user", and the caller's call
fails. Otherwise it plans from the request's start (the robot's pose when the start has no frame) to the
goal and answers the path, empty when there is none. Here the path is what a goal there would drive
(pecc_ros1.sim.session.plan_goal: a route whose goal it is, from that route's start; else a straight
leg, or none when ~unmatched_goal is reject), densified like a grid planner's.
"""
import rospy
from nav_msgs.srv import GetPlan, GetPlanResponse

from pecc_ros1.sim.session import GOAL_REJECTED, GOAL_ROUTE, GOAL_STRAIGHT, plan_goal

REFUSAL = 'move_base must be in an inactive state to make a plan for an external user'


class SimMakePlan(object):
    """The service of a SimAgrNode: its _lock and session are read, make_path(points) -> nav_msgs/Path."""

    def __init__(self, node, service_name, make_path):
        self.node = node
        self.make_path = make_path
        self.refused = 0
        self.answered = 0
        self.service = rospy.Service(service_name, GetPlan, self._on_make_plan)

    def _on_make_plan(self, request):
        node = self.node
        with node._lock:
            if node.session.active:
                self.refused += 1
                rospy.logerr(REFUSAL)
                raise rospy.ServiceException(REFUSAL)
            session = node.session
            robot_xy = session.pose[:2]
            start = request.start.pose.position
            start_xy = (start.x, start.y) if request.start.header.frame_id else robot_xy
            goal = request.goal.pose.position
            plan = plan_goal((goal.x, goal.y), start_xy, session.default_route, session.goal_tolerance_m,
                             session.unmatched_goal)
        self.answered += 1
        return GetPlanResponse(plan=self._path(plan, start_xy, (goal.x, goal.y)))

    def _path(self, plan, start_xy, goal_xy):
        if plan.kind == GOAL_REJECTED:
            path = self.make_path([])
        elif plan.kind in (GOAL_ROUTE, GOAL_STRAIGHT):
            path = self.make_path(plan.route.waypoints_xy_m.tolist())
        else:  # a route's start or where the robot stands: the leg there
            path = self.make_path([list(start_xy), list(goal_xy)])
        return path
