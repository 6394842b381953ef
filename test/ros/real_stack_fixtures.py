"""Fixtures of the rostests on the real move_base (real_*.test, test/ros/real_stack_world.launch).

- RealStackObserver: what the tests read of the running graph, stamped in sim time: /odom, /cmd_vel,
  pecc_node's ~status, the global planner's plan, sim_agr's finished tasks, /rosout lines of move_base;
- drive(): one goal to move_base through actionlib, after sim_agr's ~reset when asked;
- controller_rate(): how many of move_base's control cycles reached /cmd_vel over a stretch of sim time;
- path_length_m(), remaining_m() and driven_m(): lengths of a plan, of what is left of it from a pose,
  and of the odometry track; d_r_errors_m(): pecc_node's d_r against the plan in force and odom.
"""
import json
import math
import threading
import time

import actionlib
import rospy
from actionlib_msgs.msg import GoalStatus
from dynamic_reconfigure.client import Client
from geometry_msgs.msg import Twist
from move_base_msgs.msg import MoveBaseAction, MoveBaseActionFeedback, MoveBaseGoal
from nav_msgs.msg import Odometry, Path
from rosgraph_msgs.msg import Log
from std_msgs.msg import String
from std_srvs.srv import Trigger

from pecc_ros1.msg import PeccStatus
from pecc_ros1.ros.sim.demo_client import wait_until_metering
from pecc_ros1.srv import SetBudget
import waiting

CONTROLLER_FREQUENCY_HZ = 10.0     # config/move_base/move_base.yaml
OUTCOMES = {GoalStatus.SUCCEEDED: 'succeeded', GoalStatus.ABORTED: 'aborted', GoalStatus.PREEMPTED: 'preempted'}


def wait_for(predicate, timeout_s, what):
    return waiting.wait_for(predicate, timeout_s, what, period_s=0.05)


def path_length_m(points_xy):
    return sum(math.hypot(x1 - x0, y1 - y0) for (x0, y0), (x1, y1) in zip(points_xy[:-1], points_xy[1:]))


def remaining_m(points_xy, pose_xy):
    """The plan's length from its point nearest to pose_xy to its end."""
    nearest = min(range(len(points_xy)), key=lambda i: math.hypot(points_xy[i][0] - pose_xy[0],
                                                                  points_xy[i][1] - pose_xy[1]))
    return path_length_m(points_xy[nearest:])


class RealStackObserver(object):
    def __init__(self, plan_topic='/move_base/NavfnROS/plan', planner_server='/move_base/DWAPlannerROS'):
        self.lock = threading.Lock()
        self.odom = []        # (stamp, x, y, speed)
        self.cmd_vel = []     # (arrival sim time, speed, yaw rate)
        self.statuses = []    # PeccStatus, with their arrival time
        self.plans = []       # (arrival sim time, stamp, [(x, y)])
        self.tasks = {}       # sim_agr's ~last_task by task id
        self.move_base_log = []   # (sim time, level, text)
        self.feedback = []    # (arrival sim time, x, y): move_base's base_position, a pose pecc_node may use
        self.planner_server = planner_server
        rospy.Subscriber('/odom', Odometry, self._on_odom)
        rospy.Subscriber('/cmd_vel', Twist, self._on_cmd_vel)
        rospy.Subscriber('/pecc/status', PeccStatus, self._on_status)
        rospy.Subscriber(plan_topic, Path, self._on_plan)
        rospy.Subscriber('/sim_agr/last_task', String, self._on_task)
        rospy.Subscriber('/rosout', Log, self._on_log)
        rospy.Subscriber('/move_base/feedback', MoveBaseActionFeedback, self._on_feedback)
        wait_for(lambda: rospy.get_time() > 0.0, 60.0, 'the sim clock')
        self.move_base = actionlib.SimpleActionClient('move_base', MoveBaseAction)
        if not self.move_base.wait_for_server(rospy.Duration(120.0)):
            raise AssertionError('the real move_base never came up (is the navigation workspace sourced?)')
        rospy.wait_for_service('/sim_agr/reset', timeout=60.0)
        self._reset = rospy.ServiceProxy('/sim_agr/reset', Trigger)

    # ------------------------------------------------------------------ callbacks
    def _on_odom(self, message):
        with self.lock:
            self.odom.append((message.header.stamp.to_sec(), message.pose.pose.position.x,
                              message.pose.pose.position.y, message.twist.twist.linear.x))

    def _on_feedback(self, message):
        position = message.feedback.base_position.pose.position
        with self.lock:
            self.feedback.append((rospy.get_time(), position.x, position.y))

    def _on_cmd_vel(self, message):
        with self.lock:
            self.cmd_vel.append((rospy.get_time(), message.linear.x, message.angular.z))

    def _on_status(self, message):
        with self.lock:
            self.statuses.append((rospy.get_time(), message))

    def _on_plan(self, message):
        points = [(pose.pose.position.x, pose.pose.position.y) for pose in message.poses]
        with self.lock:
            self.plans.append((rospy.get_time(), message.header.stamp.to_sec(), points))

    def _on_task(self, message):
        task = json.loads(message.data)
        with self.lock:
            self.tasks[task['task_id']] = task

    def _on_log(self, message):
        if message.name.lstrip('/').startswith('move_base'):
            with self.lock:
                self.move_base_log.append((message.header.stamp.to_sec(), message.level, message.msg))

    # ------------------------------------------------------------------ actions
    def reset(self):
        response = self._reset()
        if not response.success:
            raise AssertionError('sim_agr ~reset: %s' % response.message)
        return response.message

    def planner(self):
        return Client(self.planner_server, timeout=30.0)

    def send(self, goal_xy):
        goal = MoveBaseGoal()
        goal.target_pose.header.frame_id = 'map'
        goal.target_pose.header.stamp = rospy.Time.now()
        goal.target_pose.pose.position.x, goal.target_pose.pose.position.y = goal_xy
        goal.target_pose.pose.orientation.w = 1.0
        start_s = rospy.get_time()
        self.move_base.send_goal(goal)
        return start_s

    def wait_result(self, timeout_s):
        """(outcome, sim time at the end) once move_base ends the goal sent last."""
        if not self.move_base.wait_for_result(rospy.Duration(timeout_s)):
            raise AssertionError('move_base did not end the goal within %.0f s of sim time' % timeout_s)
        return OUTCOMES.get(self.move_base.get_state(), 'state %d' % self.move_base.get_state()), rospy.get_time()

    def drive(self, goal_xy, timeout_s=400.0, reset=True):
        """Reset (optional), send goal_xy, wait for the end: (outcome, start sim time, end sim time)."""
        if reset:
            self.reset()
        start_s = self.send(goal_xy)
        outcome, end_s = self.wait_result(timeout_s)
        if outcome == 'succeeded' and self.driven_m(start_s, end_s) < 1.0:
            raise AssertionError('move_base said it reached (%.1f, %.1f) after %.1f m' % (
                goal_xy[0], goal_xy[1], self.driven_m(start_s, end_s)))
        return outcome, start_s, end_s

    def sim_task(self, start_s, timeout_s=30.0):
        """sim_agr's summary of the task that started at or after start_s."""
        def found():
            with self.lock:
                return [task for task in self.tasks.values() if task['start_stamp_s'] >= start_s - 0.5]
        wait_for(lambda: found(), timeout_s, 'sim_agr\'s summary of the task')
        return sorted(found(), key=lambda task: task['start_stamp_s'])[0]

    # ------------------------------------------------------------------ readings
    def odom_between(self, start_s, end_s):
        with self.lock:
            return [item for item in self.odom if start_s <= item[0] <= end_s]

    def statuses_between(self, start_s, end_s):
        with self.lock:
            return [status for stamp, status in self.statuses if start_s <= stamp <= end_s]

    def driven_m(self, start_s, end_s):
        track = self.odom_between(start_s, end_s)
        return path_length_m([(x, y) for _stamp, x, y, _speed in track])

    def plan_lengths_before_m(self, stamp_s, start_s):
        """The lengths of the plans that arrived between start_s and stamp_s."""
        with self.lock:
            return [path_length_m(points) for arrival, _stamp, points in self.plans if start_s <= arrival <= stamp_s]

    def pose_at(self, stamp_s):
        """Odom's (x, y) at stamp_s, interpolated between the two odom messages around it (None outside)."""
        with self.lock:
            track = list(self.odom)
        for (t0, x0, y0, _v0), (t1, x1, y1, _v1) in zip(track[:-1], track[1:]):
            if t0 <= stamp_s <= t1:
                weight = 0.0 if t1 == t0 else (stamp_s - t0) / (t1 - t0)
                return x0 + weight * (x1 - x0), y0 + weight * (y1 - y0)
        return None

    def poses_pecc_may_use(self, stamp_s, age_s):
        """The poses pecc_node may have computed a status's d_r from: odom's at stamp_s (tf's truth), and
        move_base's feedback base_positions that arrived up to age_s before it, with the last one before
        those (on Python 3 without tf2, pecc_node's pose is the feedback's, as old as move_base's last
        control cycle, which a slow replan can hold up)."""
        truth = self.pose_at(stamp_s)
        poses = [] if truth is None else [truth]
        with self.lock:
            feedback = [(arrival, x, y) for arrival, x, y in self.feedback if arrival <= stamp_s]
        recent = [(x, y) for arrival, x, y in feedback if arrival >= stamp_s - age_s]
        older = [(x, y) for arrival, x, y in feedback if arrival < stamp_s - age_s][-1:]
        return poses + older + recent

    def d_r_errors_m(self, start_s, end_s, age_s, margin_s=0.5):
        """Per active status of pecc_node: (its stamp - start_s, |its d_r - the d_r this test computes| [m],
        its d_r), the test's d_r the length of the plan in force from its point nearest to a pose pecc_node
        may have used (poses_pecc_may_use; plans are points 0.05 m apart). Any plan that arrived within
        margin_s of the stamp may be in force, besides the last one before: pecc_node reads a plan's raw
        bytes, while this test's subscriber deserialises hundreds of poses first, and stamps the arrival
        after."""
        with self.lock:
            plans = [(arrival, points) for arrival, _stamp, points in self.plans if start_s <= arrival <= end_s]
        errors = []
        for status in self.statuses_between(start_s, end_s):
            stamp = status.header.stamp.to_sec()
            poses = self.poses_pecc_may_use(stamp, age_s)
            if not (status.task_active and math.isfinite(status.remaining_distance_m)) or not poses:
                continue
            candidates = [points for arrival, points in plans if arrival <= stamp - margin_s][-1:] + [
                points for arrival, points in plans if abs(arrival - stamp) < margin_s]
            if candidates:
                errors.append((stamp - start_s, min(abs(status.remaining_distance_m - remaining_m(points, pose))
                                                    for points in candidates for pose in poses),
                               status.remaining_distance_m))
        return errors

    def controller_rate(self, start_s, end_s):
        """Commands move_base published per second of sim time between start_s and end_s."""
        with self.lock:
            count = sum(1 for stamp, _v, _w in self.cmd_vel if start_s <= stamp <= end_s)
        return count / (end_s - start_s)

    def move_base_lines(self, text, start_s=0.0):
        with self.lock:
            return [line for stamp, _level, line in self.move_base_log if text in line and stamp >= start_s]


def set_budget(budget_j):
    response = rospy.ServiceProxy('/pecc/set_budget', SetBudget)(budget_j)
    if not response.success:
        raise AssertionError('set_budget: %s' % response.message)


def wait_for_pecc():
    rospy.wait_for_service('/pecc/set_budget', timeout=60.0)
    wait_until_metering('/pecc', 60.0)
    return Client('/pecc', timeout=30.0)


def wall_clock_s():
    return time.monotonic()
