"""sim_agr: the simulated AGR (pecc_ros1.sim) behind the ROS interfaces of a robot running move_base.

The node owns the clock: it publishes /clock (sim time, speedup x faster than wall time) and every other
node of a simulation runs with /use_sim_time true. Each clock step is ~1/rail_rate_hz of sim time; a step
also ends wherever a planning cycle publishes its cmd_vel, so /cmd_vel goes out at its exact sim time.

The robot is pecc_ros1.sim.session.SimSession: a goal on the move_base action selects what to drive
(a named route whose goal matches, the start of a route, a straight leg: see that module), the DWA
stand-in's max_vel_x / max_vel_trans cap its speed, and the cpufreq tree it made (laid out like the
Xavier's) gives its CPU frequency, so pecc_node's real cpufreq backend drives it.

ROS API (docs/ros_api.md's "sim_agr" section has the same with every default)
  Action server  move_base (move_base_msgs/MoveBaseAction): goal, cancel, status, feedback
                 (base_position each control cycle, map frame), result (succeeded; aborted when stuck
                 or the goal is refused; preempted on cancel or a newer goal)
  Subscribed     /move_base_simple/goal (geometry_msgs/PoseStamped): turned into an action goal
  Published      /clock (rosgraph_msgs/Clock); /move_base/NavfnROS/plan (nav_msgs/Path, map frame,
                 each plan twice back to back, the second with the goal pose appended as NavfnROS's,
                 on a new goal and each replan); /move_base/current_goal
                 (geometry_msgs/PoseStamped); /odom (nav_msgs/Odometry); /tf map->odom (identity)
                 and odom->base_link; /scan (sensor_msgs/LaserScan, stamped with the scan time of each
                 planning cycle); /cmd_vel (geometry_msgs/Twist, at the cycle's command time);
                 /ina_publisher/<rail> and /ina_publisher/total (std_msgs/Float64, W);
                 /ina_publisher/rails (pecc_ros1/RailPowers: every rail of the cycle, stamped);
                 ~true_energy_j (std_msgs/Float64, J, the task's ground truth);
                 /battery_state (sensor_msgs/BatteryState, ~battery_topic: ros.sim.sim_battery);
                 ~last_task (std_msgs/String, latched: the finished task's summary as JSON)
  Services       /move_base/DWAPlannerROS/set_parameters (dynamic_reconfigure, DWA's names and limits);
                 /move_base/make_plan (nav_msgs/GetPlan, ~make_plan_service; refused during a task, as
                 move_base refuses: ros.sim.make_plan)
  Parameters     see _read_parameters(); ~cpufreq_root is set by the node (the tree's cpu root)
"""
import math
import sys
import threading
import time
from typing import Optional

import actionlib
import rospy
from actionlib_msgs.msg import GoalID
from geometry_msgs.msg import PoseStamped, Twist
from move_base_msgs.msg import MoveBaseAction, MoveBaseActionGoal, MoveBaseFeedback, MoveBaseResult
from nav_msgs.msg import Path
from std_msgs.msg import Float64

from pecc_ros1.testing import fake_sysfs
from pecc_ros1.param_checks import ConfigError, check_bool, check_choice, check_int, check_text
from pecc_ros1.ros import params
from pecc_ros1.ros.sim.dwa_standin import DwaStandin
from pecc_ros1.ros.sim.make_plan import SimMakePlan
from pecc_ros1.ros.sim.real_stack import RealStackAgrNode
from pecc_ros1.ros.sim.sim_battery import SimBattery
from pecc_ros1.ros.sim.sim_robot import (_EPS_S, LOG_THROTTLE_S, ParameterError, SimRobotNode, make_tree_main,
                                         yaw_quaternion)
from pecc_ros1.ros.rosconsole import route_core_logging
from pecc_ros1.sim.lidar import scan_ranges_m
from pecc_ros1.sim.session import GOAL_REJECTED, OUTCOME_PREEMPTED, OUTCOME_SUCCEEDED, SimSession

NODE_NAME = 'sim_agr'
CMD_GAP_S = 0.002                   # wall gap between /clock and a /cmd_vel of the same instant
PLAN_DELAY_S = 0.1                  # a new goal's first plan comes this long after its acceptance
MOVE_BASE_STANDIN = 'standin'       # ~move_base: sim_agr plays move_base too
MOVE_BASE_REAL = 'real'             # ~move_base: the real move_base drives the simulated robot
MOVE_BASE_MODES = (MOVE_BASE_STANDIN, MOVE_BASE_REAL)


# ---------------------------------------------------------------------------------------- messages
def densify_polyline(points_xy, resolution_m):
    """(x, y, yaw) every resolution_m along a polyline (its corners kept), like a grid planner's path."""
    poses = []
    for (x0, y0), (x1, y1) in zip(points_xy[:-1], points_xy[1:]):
        length = math.hypot(x1 - x0, y1 - y0)
        if length <= 0.0:
            continue
        yaw = math.atan2(y1 - y0, x1 - x0)
        steps = max(int(math.ceil(length / resolution_m)), 1)
        for step in range(steps):
            fraction = float(step) / steps
            poses.append((x0 + (x1 - x0) * fraction, y0 + (y1 - y0) * fraction, yaw))
    if len(points_xy):
        last_yaw = poses[-1][2] if poses else 0.0
        poses.append((float(points_xy[-1][0]), float(points_xy[-1][1]), last_yaw))
    return poses


def _quaternion_ok(q):
    values = (q.x, q.y, q.z, q.w)
    return all(math.isfinite(value) for value in values) and sum(value * value for value in values) > 1e-6


# ---------------------------------------------------------------------------------------- the node
class SimAgrNode(SimRobotNode):
    """sim_agr with the stand-in for move_base: the action server, the plans, DWA's server, make_plan."""

    def __init__(self):
        SimRobotNode.__init__(self)
        f_hz = fake_sysfs.effective_frequency_hz(self.cpu_root)
        self.session = SimSession(self.route, self.seed, self.seed_increment, f_hz=f_hz,
                                  obstacle_count=self.obstacle_count, goal_tolerance_m=self.goal_tolerance_m,
                                  unmatched_goal=self.unmatched_goal)
        # actionlib calls _on_goal holding its own lock, and the loop calls actionlib holding self._lock:
        # the goal slot has a lock of its own, never held while calling either.
        self._goal_lock = threading.Lock()
        self._pending_goal = None  # type: Optional[tuple]
        self._goal_frame_ok = (self.global_frame.lstrip('/'), self.odom_frame.lstrip('/'), '')
        self._make_publishers()
        # Two copies a plan, a plan per detour: a queue that outlasts a starved writer's second, as the others.
        self.plan_pub = rospy.Publisher(self.plan_topic, Path, queue_size=self._wall_second_of(4.0))
        action = '/' + self.action_name.strip('/')
        self.current_goal_pub = rospy.Publisher(action + '/current_goal', PoseStamped, queue_size=2)
        self.goal_pub = rospy.Publisher(action + '/goal', MoveBaseActionGoal, queue_size=2)
        # The stand-in calls _on_dwa with its initial values (DWA's defaults or the parameter server's).
        self.dwa = DwaStandin(self.dwa_namespace, on_update=self._on_dwa)
        self.server = actionlib.SimpleActionServer(self.action_name, MoveBaseAction, auto_start=False)
        self.server.register_goal_callback(self._on_goal)
        self.server.start()
        make_plan_service = params.get('make_plan_service', '/%s/make_plan' % self.action_name.strip('/'), check_text)
        self.make_plan = SimMakePlan(self, make_plan_service, self.path_message)
        self.battery = SimBattery(self.session)
        rospy.Subscriber(self.simple_goal_topic, PoseStamped, self._on_simple_goal, queue_size=2)
        self._start_clock_schedules()
        self._published_scan_s = None  # type: Optional[float]
        self._plan_due_s = None  # type: Optional[float]
        rospy.loginfo('sim_agr: route %s, seed %d, speed-up %.1f, clock step %.3f s, cpufreq tree %s (%.4g GHz), '
                      'DWA at %s (cap %.2f m/s)', self.route, self.seed, self.speedup, self.step_s,
                      self.cpu_root, f_hz / 1e9, self.dwa_namespace, self.session.s_max_mps)

    # ------------------------------------------------------------------ callbacks (other threads)
    def _on_dwa(self, config):
        cap_mps = min(float(config['max_vel_x']), float(config['max_vel_trans']))
        with self._lock:
            before = self.session.s_max_mps
            self.session.set_speed_cap(cap_mps)
        if abs(before - self.session.s_max_mps) > 1e-9:
            rospy.loginfo('sim_agr: DWA cap %.3f m/s', self.session.s_max_mps)

    def _on_goal(self):
        goal = self.server.accept_new_goal()
        if goal is None:
            return
        goal_id = self.server.current_goal.get_goal_id().id
        with self._goal_lock:
            self._pending_goal = (goal_id, goal)

    def _on_simple_goal(self, pose):
        # move_base wraps /move_base_simple/goal into an action goal sent to itself.
        message = MoveBaseActionGoal()
        now = rospy.Time.now()
        message.header.stamp = now
        message.goal_id = GoalID(stamp=now, id='%s-simple-%.3f' % (rospy.get_name(), now.to_sec()))
        message.goal.target_pose = pose
        self.goal_pub.publish(message)

    def _next_step_s(self):
        # type: () -> float
        """Up to the next rail tick, or to the next cmd_vel when that comes first."""
        now_s = self.session.time_s
        tick_s = self._schedules['rails'].next_s
        end_s = tick_s if tick_s > now_s + _EPS_S else now_s + self.step_s
        cmd_s = self.session.next_cmd_stamp_s
        if now_s + _EPS_S < cmd_s < end_s:
            end_s = cmd_s
        return end_s - now_s

    def _handle_requests(self):
        with self._goal_lock:
            pending, self._pending_goal = self._pending_goal, None
        if pending is not None:
            self._start_goal(*pending)
        if self.session.active and self.server.is_active() and self.server.is_preempt_requested() \
                and self.server.current_goal.get_goal_id().id == self.session.task_id:
            summary = self.session.cancel_task(OUTCOME_PREEMPTED)
            self.server.set_preempted(MoveBaseResult(), 'cancelled after %.1f s' % summary['duration_s'])
            self._task_finished(summary)

    def _start_goal(self, goal_id, goal):
        if self.session.active:  # a newer goal: actionlib already marked the old one preempted
            self._task_finished(self.session.cancel_task(OUTCOME_PREEMPTED))
        target = goal.target_pose
        frame = target.header.frame_id.lstrip('/')
        if frame not in self._goal_frame_ok:
            self.server.set_aborted(MoveBaseResult(), 'goal frame %r: sim_agr knows %s (and %s, identical)'
                                    % (frame, self.global_frame, self.odom_frame))
            rospy.logwarn('sim_agr: goal %s aborted: frame %r', goal_id, frame)
            return
        if not _quaternion_ok(target.pose.orientation):
            self.server.set_aborted(MoveBaseResult(), 'goal with an invalid quaternion')
            rospy.logwarn('sim_agr: goal %s aborted: invalid quaternion', goal_id)
            return
        self._reread_seed()
        plan = self.session.plan_goal(target.pose.position.x, target.pose.position.y)
        if plan.kind == GOAL_REJECTED:
            self.server.set_aborted(MoveBaseResult(), plan.message)
            rospy.logwarn('sim_agr: goal %s aborted: %s', goal_id, plan.message)
            return
        current_goal = PoseStamped()
        current_goal.header.stamp = self.stamp(self.session.time_s)
        current_goal.header.frame_id = self.global_frame
        current_goal.pose = target.pose
        self.current_goal_pub.publish(current_goal)
        immediate = self.session.start_task(goal_id, plan)
        # Where the robot now is (it may have been put at a route's start) goes out at once; the plan
        # follows PLAN_DELAY_S later, like a global planner's, so that nobody combines the new plan
        # with the pose from before.
        stamp = self.stamp(self.session.time_s)
        self._publish_odom(stamp)
        if immediate is not None:
            rospy.loginfo('sim_agr: goal %s: %s', goal_id, plan.message)
            self.server.set_succeeded(MoveBaseResult(), plan.message)
            self._task_finished(immediate)
            return
        self._publish_feedback(stamp)
        self._plan_due_s = self.session.time_s + PLAN_DELAY_S
        sim = self.session.sim
        rospy.loginfo('sim_agr: goal %s: %s, seed %d, %d unknown obstacle(s)%s', goal_id, plan.message, sim.seed,
                      len(sim.course.unknown), ', robot put at the route start' if self.session.task_teleported else '')

    def _reread_seed(self):
        """~seed is read again at each goal, so a driver (ros_eval) can change it between tasks."""
        try:
            seed = params.get('seed', self.session.seed, check_int)
        except ConfigError:
            rospy.logwarn_throttle(LOG_THROTTLE_S, 'sim_agr: ~seed is not an integer: keeping %d' % self.session.seed)
            return
        if seed != self.session.seed:
            rospy.loginfo('sim_agr: seed %d from now on (was %d)', seed, self.session.seed)
            self.session.seed = seed

    # ------------------------------------------------------------------ outputs
    def _publish_due(self, now_s, stamp, events):
        if events.cycles:
            time.sleep(CMD_GAP_S)  # let /clock reach the subscribers first: /cmd_vel's arrival is its time
            for cycle in events.cycles:
                if cycle.scan_stamp_s != self._published_scan_s:  # a cycle shorter than ~scan_delay_s
                    self._publish_scan(cycle.scan_stamp_s)
                self._publish_cmd(cycle)
        scan_s = self.session.cycle_scan_stamp_s
        if scan_s is not None and scan_s != self._published_scan_s and now_s >= scan_s + self.scan_delay_s - _EPS_S:
            self._publish_scan(scan_s)
        if self._plan_due_s is not None and now_s >= self._plan_due_s - _EPS_S:
            self._plan_due_s = None
            self._publish_plan()
        elif events.replanned:
            self._publish_plan()
        if self._schedules['odom'].due(now_s):
            self._publish_odom(stamp)
            if self.session.active:
                self.energy_pub.publish(Float64(self.session.true_energy_j))
        if self._schedules['feedback'].due(now_s) and self.session.active:
            self._publish_feedback(stamp)
        if self._schedules['cpufreq'].due(now_s):
            self._poll_cpufreq()
        self.battery.maybe_publish(now_s, stamp)
        if events.finished is not None:
            self._finish(events.finished)

    def _scan_ranges_m(self, x_m, y_m, yaw_rad):
        return scan_ranges_m(x_m, y_m, yaw_rad, self.session.obstacles_xyr, self._scan_angles, self.scan_range_max_m)

    def _publish_cmd(self, cycle):
        twist = Twist()
        twist.linear.x = cycle.cmd_speed_mps
        twist.angular.z = cycle.cmd_yaw_rate_radps
        self.cmd_pub.publish(twist)

    def _publish_plan(self):
        points = self.session.plan_xy_m
        if points is None:
            return
        path = self.path_message(points.tolist())
        # NavfnROS publishes each plan twice, back to back (navfn_ros.cpp: getPlanFromPotential, then
        # makePlan once it has appended the goal): the second copy ends with the goal pose once more.
        self.plan_pub.publish(path)
        with_goal = Path(header=path.header, poses=list(path.poses))
        with_goal.poses.append(PoseStamped(header=path.header, pose=path.poses[-1].pose))
        self.plan_pub.publish(with_goal)

    def path_message(self, points_xy):
        """A polyline as a grid planner's nav_msgs/Path (map frame, a pose every ~plan_resolution_m)."""
        path = Path()
        path.header.stamp = self.stamp(self.session.time_s)
        path.header.frame_id = self.global_frame
        for x_m, y_m, yaw_rad in densify_polyline(points_xy, self.plan_resolution_m):
            pose = PoseStamped()
            pose.header = path.header
            pose.pose.position.x = x_m
            pose.pose.position.y = y_m
            pose.pose.orientation = yaw_quaternion(yaw_rad)
            path.poses.append(pose)
        return path

    def _publish_feedback(self, stamp):
        x_m, y_m, yaw_rad = self.session.pose
        feedback = MoveBaseFeedback()
        feedback.base_position.header.stamp = stamp
        feedback.base_position.header.frame_id = self.global_frame
        feedback.base_position.pose.position.x = x_m
        feedback.base_position.pose.position.y = y_m
        feedback.base_position.pose.orientation = yaw_quaternion(yaw_rad)
        self.server.publish_feedback(feedback)

    def _finish(self, summary):
        if summary['outcome'] == OUTCOME_SUCCEEDED:
            self.server.set_succeeded(MoveBaseResult(), 'goal reached in %.1f s, %.1f m, true energy %.1f J'
                                      % (summary['duration_s'], summary['distance_m'], summary['true_energy_j']))
        else:
            self.server.set_aborted(MoveBaseResult(), 'failed (%s) after %.1f s' % (summary['failure_reason'],
                                                                                   summary['duration_s']))
        self._task_finished(summary)


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    if argv and argv[0] == '--make-cpufreq-tree':
        return make_tree_main(argv[1:])
    rospy.init_node(NODE_NAME)
    route_core_logging()
    try:
        wall_clock = params.get('wall_clock', False, check_bool)
    except ConfigError as error:
        rospy.logfatal('sim_agr cannot start: %s', error)
        return 1
    if bool(rospy.get_param('/use_sim_time', False)) == wall_clock:
        rospy.logfatal('sim_agr publishes the simulation clock on /clock: set /use_sim_time true before any '
                       'node starts (<param name="/use_sim_time" value="true"/> in the launch file)'
                       if not wall_clock else
                       'sim_agr ~wall_clock true publishes no /clock: /use_sim_time must be false')
        return 1
    try:
        mode = params.get('move_base', MOVE_BASE_STANDIN, check_choice, choices=MOVE_BASE_MODES)
        if mode == MOVE_BASE_REAL:
            node = RealStackAgrNode()  # type: SimRobotNode
        else:
            node = SimAgrNode()
    except (ParameterError, ValueError, OSError) as error:
        rospy.logfatal('sim_agr cannot start: %s', error)
        return 1
    # The clock runs in a thread of its own, so that while rospy shuts down (SIGINT from roslaunch, which
    # stops every node of a launch at once) sim_agr lingers with its clock and its DWA server up: a node
    # stopped with it (pecc_node) can still put back the caps it changed.
    # (rospy's client hooks run first: topics and services are still up while it sleeps.)
    rospy.on_shutdown(node.linger)
    clock = threading.Thread(target=node.spin, name='sim_agr_clock')
    clock.daemon = True
    clock.start()
    while clock.is_alive() and not rospy.is_shutdown():
        clock.join(0.1)
    clock.join(2.0)
    node.shutdown()
    return 0
