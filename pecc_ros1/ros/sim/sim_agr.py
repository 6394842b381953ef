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
                 each plan twice back to back, on a new goal and each replan); /move_base/current_goal
                 (geometry_msgs/PoseStamped); /odom (nav_msgs/Odometry); /tf map->odom (identity)
                 and odom->base_link; /scan (sensor_msgs/LaserScan, stamped with the scan time of each
                 planning cycle); /cmd_vel (geometry_msgs/Twist, at the cycle's command time);
                 /ina_publisher/<rail> and /ina_publisher/total (std_msgs/Float64, W);
                 ~true_energy_j (std_msgs/Float64, J, the task's ground truth);
                 /battery_state (sensor_msgs/BatteryState, ~battery_topic: ros.sim.sim_battery);
                 ~last_task (std_msgs/String, latched: the finished task's summary as JSON)
  Services       /move_base/DWAPlannerROS/set_parameters (dynamic_reconfigure, DWA's names and limits);
                 /move_base/make_plan (nav_msgs/GetPlan, ~make_plan_service; refused during a task, as
                 move_base refuses: ros.sim.make_plan)
  Parameters     see _read_parameters(); ~cpufreq_root is set by the node (the tree's cpu root)
"""
import json
import math
import os
import shutil
import sys
import tempfile
import threading
import time
from typing import List, Optional

import actionlib
import rospy
from actionlib_msgs.msg import GoalID
from geometry_msgs.msg import PoseStamped, Quaternion, TransformStamped, Twist
from move_base_msgs.msg import MoveBaseAction, MoveBaseActionGoal, MoveBaseFeedback, MoveBaseResult
from nav_msgs.msg import Odometry, Path
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import LaserScan
from std_msgs.msg import Float64, String
from tf2_msgs.msg import TFMessage

from pecc_ros1.testing import fake_sysfs
from pecc_ros1.param_checks import (ConfigError, check_choice, check_int, check_non_negative, check_positive,
                                    check_text)
from pecc_ros1.ros import params
from pecc_ros1.ros.sim.dwa_standin import DwaStandin
from pecc_ros1.ros.sim.make_plan import SimMakePlan
from pecc_ros1.ros.sim.sim_battery import SimBattery
from pecc_ros1.ros.robot.ina_publisher import topic_name_for
from pecc_ros1.ros.rosconsole import route_core_logging
from pecc_ros1.sim import compute
from pecc_ros1.sim.lidar import beam_angles_rad, scan_ranges_m
from pecc_ros1.sim.pacing import Pacer
from pecc_ros1.sim.routes import UnknownRouteError, get_route
from pecc_ros1.sim.session import (GOAL_REJECTED, GOAL_ROUTE, GOAL_STRAIGHT, OUTCOME_PREEMPTED, OUTCOME_SUCCEEDED,
                                   UNMATCHED_GOAL_POLICIES, SimSession)

NODE_NAME = 'sim_agr'
TREE_MARKER = 'pecc_sim_agr_tree'   # file at a sysfs root made by sim_agr: safe to reuse
LOG_THROTTLE_S = 10.0
CMD_GAP_S = 0.002                   # wall gap between /clock and a /cmd_vel of the same instant
SCAN_BEAMS = 72
PLAN_DELAY_S = 0.1                  # a new goal's first plan comes this long after its acceptance
SCAN_RANGE_MAX_M = 25.0             # RPLidar S1 (40 m white, ~10-25 m typical)
_EPS_S = 1e-9


class ParameterError(ConfigError):
    """A private parameter sim_agr cannot use; the message names it."""


# ---------------------------------------------------------------------------------------- cpufreq tree
def make_cpufreq_tree(sysfs_root):
    # type: (str) -> str
    """A Xavier-like cpufreq tree under sysfs_root, made once (a tree sim_agr made is reused as it is, so
    what pecc_node wrote survives a restart of the node); returns its cpu root."""
    marker = os.path.join(sysfs_root, TREE_MARKER)
    cpu_root = os.path.join(sysfs_root, 'devices', 'system', 'cpu')
    if os.path.exists(marker):
        return cpu_root
    if os.path.exists(cpu_root):
        raise ParameterError('~sysfs_root %s: holds a cpu tree sim_agr did not make (no %s); give an empty '
                             'or new folder' % (sysfs_root, TREE_MARKER))
    cpu_root = fake_sysfs.make_xavier_cpufreq_tree(sysfs_root)
    with open(marker, 'w') as handle:
        handle.write('made by pecc_ros1 sim_agr\n')
    return cpu_root


def make_tree_main(argv):
    # type: (List[str]) -> int
    """`sim_agr --make-cpufreq-tree DIR`: make the tree (if needed) and print its cpu root. Launch files
    run it as a <param command=...> so that the tree exists before any node (pecc_node) starts."""
    if len(argv) != 1:
        sys.stderr.write('usage: sim_agr --make-cpufreq-tree SYSFS_ROOT\n')
        return 2
    try:
        sys.stdout.write(make_cpufreq_tree(os.path.abspath(argv[0])))
    except (ParameterError, OSError) as error:
        sys.stderr.write('sim_agr --make-cpufreq-tree: %s\n' % error)
        return 1
    return 0


# ---------------------------------------------------------------------------------------- messages
def yaw_quaternion(yaw_rad):
    # type: (float) -> Quaternion
    return Quaternion(0.0, 0.0, math.sin(yaw_rad / 2.0), math.cos(yaw_rad / 2.0))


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


def _json_safe(value):
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return dict((key, _json_safe(item)) for key, item in value.items())
    if isinstance(value, (list, tuple)):
        return [_json_safe(item) for item in value]
    return value


class _Schedule(object):
    """Something due every period_s of sim time (checked at clock steps)."""

    def __init__(self, rate_hz):
        self.period_s = 1.0 / rate_hz
        self.next_s = self.period_s

    def due(self, now_s):
        # type: (float) -> bool
        if now_s + _EPS_S < self.next_s:
            return False
        self.next_s += self.period_s
        if self.next_s <= now_s + _EPS_S:  # fell behind (a long step): no burst to catch up
            self.next_s = now_s + self.period_s
        return True


# ---------------------------------------------------------------------------------------- the node
class SimAgrNode(object):
    def __init__(self):
        self._lock = threading.RLock()
        self._read_parameters()
        self._made_temp_root = False
        self.cpu_root = self._prepare_cpufreq_tree()
        f_hz = fake_sysfs.effective_frequency_hz(self.cpu_root)
        self.session = SimSession(self.route, self.seed, self.seed_increment, f_hz=f_hz,
                                  obstacle_count=self.obstacle_count, goal_tolerance_m=self.goal_tolerance_m,
                                  unmatched_goal=self.unmatched_goal)
        self.cpufreq_read_errors = 0
        # actionlib calls _on_goal holding its own lock, and the loop calls actionlib holding self._lock:
        # the goal slot has a lock of its own, never held while calling either.
        self._goal_lock = threading.Lock()
        self._pending_goal = None  # type: Optional[tuple]
        self._goal_frame_ok = (self.global_frame.lstrip('/'), self.odom_frame.lstrip('/'), '')
        self._make_publishers()
        # The stand-in calls _on_dwa with its initial values (DWA's defaults or the parameter server's).
        self.dwa = DwaStandin(self.dwa_namespace, on_update=self._on_dwa)
        self.server = actionlib.SimpleActionServer(self.action_name, MoveBaseAction, auto_start=False)
        self.server.register_goal_callback(self._on_goal)
        self.server.start()
        make_plan_service = params.get('make_plan_service', '/%s/make_plan' % self.action_name.strip('/'), check_text)
        self.make_plan = SimMakePlan(self, make_plan_service, self.path_message)
        self.battery = SimBattery(self.session)
        rospy.Subscriber(self.simple_goal_topic, PoseStamped, self._on_simple_goal, queue_size=2)
        self._scan_angles = beam_angles_rad(SCAN_BEAMS)
        self._schedules = dict((name, _Schedule(rate)) for name, rate in (
            ('rails', self.rail_rate_hz), ('odom', self.odom_rate_hz), ('feedback', self.feedback_rate_hz),
            ('cpufreq', self.cpufreq_poll_hz)))
        self._published_scan_s = None  # type: Optional[float]
        self._plan_due_s = None  # type: Optional[float]
        self._last_task_summary = None
        self.tasks_finished = 0
        rospy.set_param('~cpufreq_root', self.cpu_root)
        rospy.loginfo('sim_agr: route %s, seed %d, speed-up %.1f, clock step %.3f s, cpufreq tree %s (%.4g GHz), '
                      'DWA at %s (cap %.2f m/s)', self.route, self.seed, self.speedup, self.step_s,
                      self.cpu_root, f_hz / 1e9, self.dwa_namespace, self.session.s_max_mps)

    # ------------------------------------------------------------------ set-up
    def _read_parameters(self):
        def positive(name, default):
            return params.get(name, default, check_positive)

        self.route = params.get('route', 'PT', check_text)
        try:
            get_route(self.route)
        except UnknownRouteError as error:
            raise ParameterError('~route: %s' % error)
        self.seed = params.get('seed', 0, check_int)
        self.seed_increment = params.get('seed_increment', 0, check_int)
        obstacle_count = params.get('obstacle_count', -1, check_int)
        self.obstacle_count = None if obstacle_count < 0 else obstacle_count
        self.speedup = positive('speedup', 4.0)
        self.rail_rate_hz = positive('rail_rate_hz', 50.0)
        self.step_s = 1.0 / self.rail_rate_hz
        self.odom_rate_hz = positive('odom_rate_hz', 20.0)
        self.feedback_rate_hz = positive('feedback_rate_hz', 20.0)
        self.cpufreq_poll_hz = positive('cpufreq_poll_hz', 10.0)
        self.max_lag_s = positive('max_lag_s', 0.25)
        # A lidar driver stamps a scan at the start of its rotation and publishes it at the end (RPLidar S1:
        # 10 Hz). Publishing it this late also keeps it well clear of the previous cycle's /cmd_vel, so a
        # busy subscriber cannot take the two in the wrong order.
        self.scan_delay_s = params.get('scan_delay_s', 0.1, check_non_negative)
        self.goal_tolerance_m = positive('goal_tolerance_m', 0.5)
        self.plan_resolution_m = positive('plan_resolution_m', 0.05)
        self.unmatched_goal = params.get('unmatched_goal', 'straight', check_choice, choices=UNMATCHED_GOAL_POLICIES)
        self.sysfs_root = params.get('sysfs_root', '', check_text)
        self.global_frame = params.get('global_frame', 'map')
        self.odom_frame = params.get('odom_frame', 'odom')
        self.base_frame = params.get('base_frame', 'base_link')
        self.action_name = params.get('action_name', 'move_base')
        self.dwa_namespace = params.get('dwa_namespace', '/move_base/DWAPlannerROS')
        self.plan_topic = params.get('plan_topic', '/move_base/NavfnROS/plan')
        self.simple_goal_topic = params.get('simple_goal_topic', '/move_base_simple/goal')
        self.rail_namespace = params.get('rail_namespace', '/ina_publisher').rstrip('/')
        self.task_log = params.get('task_log', '', check_text)
        self.shutdown_linger_s = params.get('shutdown_linger_s', 1.5, check_non_negative)

    def _prepare_cpufreq_tree(self):
        if not self.sysfs_root:
            self.sysfs_root = tempfile.mkdtemp(prefix='pecc_sim_agr_sysfs_')
            self._made_temp_root = True
        return make_cpufreq_tree(self.sysfs_root)

    def _wall_second_of(self, rate_hz):
        # type: (float) -> int
        """A publisher queue holding one wall-clock second of a topic at the speed-up: rospy drops a
        connection's oldest message once its queue is full, and a writer thread starved for a tenth of a
        second would otherwise lose rail samples at speed-up 10."""
        return max(10, int(math.ceil(rate_hz * self.speedup)))

    def _make_publishers(self):
        action = '/' + self.action_name.strip('/')
        self.clock_pub = rospy.Publisher('/clock', Clock, queue_size=10)
        self.plan_pub = rospy.Publisher(self.plan_topic, Path, queue_size=4)
        self.current_goal_pub = rospy.Publisher(action + '/current_goal', PoseStamped, queue_size=2)
        self.goal_pub = rospy.Publisher(action + '/goal', MoveBaseActionGoal, queue_size=2)
        self.odom_pub = rospy.Publisher('/odom', Odometry, queue_size=self._wall_second_of(self.odom_rate_hz))
        # What tf2_ros.TransformBroadcaster does, without tf2_py (broken on Melodic + Python 3).
        self.tf_pub = rospy.Publisher('/tf', TFMessage, queue_size=20)
        # A scan and a command per planning cycle (at most ~20 Hz of sim time).
        self.scan_pub = rospy.Publisher('/scan', LaserScan, queue_size=self._wall_second_of(20.0))
        self.cmd_pub = rospy.Publisher('/cmd_vel', Twist, queue_size=self._wall_second_of(20.0))
        rail_queue = self._wall_second_of(self.rail_rate_hz)
        self.rail_pubs = dict((rail, rospy.Publisher('%s/%s' % (self.rail_namespace, topic_name_for(rail)),
                                                     Float64, queue_size=rail_queue)) for rail in compute.RAILS)
        self.total_pub = rospy.Publisher(self.rail_namespace + '/total', Float64, queue_size=rail_queue)
        self.energy_pub = rospy.Publisher('~true_energy_j', Float64, queue_size=10)
        self.last_task_pub = rospy.Publisher('~last_task', String, queue_size=1, latch=True)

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

    # ------------------------------------------------------------------ main loop
    def spin(self):
        pacer = Pacer(self.speedup, self.max_lag_s)
        pacer.start(self.session.time_s)
        wall0, sim0 = time.monotonic(), self.session.time_s
        while not rospy.is_shutdown():
            with self._lock:
                self._handle_requests()
                dt_s = self._next_step_s()
                events = self.session.advance(dt_s)
            now_s = self.session.time_s
            pacer.wait_until(now_s)
            try:
                self._publish_step(now_s, events)
            except rospy.ROSException:
                # rospy closes the topics while it shuts down, possibly before is_shutdown() turns
                # true: once a shutdown is under way, a closed topic ends the loop quietly.
                if rospy.core.is_shutdown_requested():
                    break
                raise
            if now_s - sim0 >= 10.0:
                rospy.logdebug('sim_agr: real-time factor %.2f', (now_s - sim0) / (time.monotonic() - wall0))
                wall0, sim0 = time.monotonic(), now_s
        if pacer.lag_events:
            rospy.logwarn('sim_agr: fell behind the speed-up %d times (lower ~speedup on this machine)',
                          pacer.lag_events)

    def _publish_step(self, now_s, events):
        stamp = rospy.Time.from_sec(now_s)
        if self._schedules['rails'].due(now_s):
            # Before /clock: receivers stamp a Float64 rail on arrival, and their clock then reliably
            # holds the previous step's time (published a whole step ago). After it, a busy receiver
            # would stamp some samples with the new time and some with the old one (equal stamps).
            with self._lock:
                self._publish_rails()
        self.clock_pub.publish(Clock(clock=stamp))
        with self._lock:
            self._publish_due(now_s, stamp, events)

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
        current_goal.header.stamp = rospy.Time.from_sec(self.session.time_s)
        current_goal.header.frame_id = self.global_frame
        current_goal.pose = target.pose
        self.current_goal_pub.publish(current_goal)
        immediate = self.session.start_task(goal_id, plan)
        # Where the robot now is (it may have been put at a route's start) goes out at once; the plan
        # follows PLAN_DELAY_S later, like a global planner's, so that nobody combines the new plan
        # with the pose from before.
        stamp = rospy.Time.from_sec(self.session.time_s)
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

    def _publish_cmd(self, cycle):
        twist = Twist()
        twist.linear.x = cycle.cmd_speed_mps
        twist.angular.z = cycle.cmd_yaw_rate_radps
        self.cmd_pub.publish(twist)

    def _publish_scan(self, scan_s):
        self._published_scan_s = scan_s
        x_m, y_m, yaw_rad = self.session.pose
        scan = LaserScan()
        scan.header.stamp = rospy.Time.from_sec(scan_s)
        scan.header.frame_id = self.base_frame
        scan.angle_min = float(self._scan_angles[0])
        scan.angle_increment = 2.0 * math.pi / SCAN_BEAMS
        scan.angle_max = float(self._scan_angles[-1])
        scan.range_min = 0.05
        scan.range_max = SCAN_RANGE_MAX_M
        scan.ranges = [float(value) for value in scan_ranges_m(x_m, y_m, yaw_rad, self.session.obstacles_xyr,
                                                                self._scan_angles, SCAN_RANGE_MAX_M)]
        self.scan_pub.publish(scan)

    def _publish_plan(self):
        points = self.session.plan_xy_m
        if points is None:
            return
        path = self.path_message(points.tolist())
        # NavfnROS publishes each plan twice, back to back: subscribers must take repeats in their stride.
        self.plan_pub.publish(path)
        self.plan_pub.publish(path)

    def path_message(self, points_xy):
        """A polyline as a grid planner's nav_msgs/Path (map frame, a pose every ~plan_resolution_m)."""
        path = Path()
        path.header.stamp = rospy.Time.from_sec(self.session.time_s)
        path.header.frame_id = self.global_frame
        for x_m, y_m, yaw_rad in densify_polyline(points_xy, self.plan_resolution_m):
            pose = PoseStamped()
            pose.header = path.header
            pose.pose.position.x = x_m
            pose.pose.position.y = y_m
            pose.pose.orientation = yaw_quaternion(yaw_rad)
            path.poses.append(pose)
        return path

    def _publish_rails(self):
        readings = self.session.read_rails()
        for rail, power_w in readings.items():
            self.rail_pubs[rail].publish(Float64(power_w))
        self.total_pub.publish(Float64(sum(readings.values())))

    def _publish_odom(self, stamp):
        x_m, y_m, yaw_rad = self.session.pose
        orientation = yaw_quaternion(yaw_rad)
        odom = Odometry()
        odom.header.stamp = stamp
        odom.header.frame_id = self.odom_frame
        odom.child_frame_id = self.base_frame
        odom.pose.pose.position.x = x_m
        odom.pose.pose.position.y = y_m
        odom.pose.pose.orientation = orientation
        odom.twist.twist.linear.x = self.session.speed_mps
        odom.twist.twist.angular.z = self.session.yaw_rate_radps
        self.odom_pub.publish(odom)
        map_odom = TransformStamped()
        map_odom.header.stamp = stamp
        map_odom.header.frame_id = self.global_frame
        map_odom.child_frame_id = self.odom_frame
        map_odom.transform.rotation.w = 1.0   # perfect localisation: map and odom coincide
        odom_base = TransformStamped()
        odom_base.header.stamp = stamp
        odom_base.header.frame_id = self.odom_frame
        odom_base.child_frame_id = self.base_frame
        odom_base.transform.translation.x = x_m
        odom_base.transform.translation.y = y_m
        odom_base.transform.rotation = orientation
        self.tf_pub.publish(TFMessage([map_odom, odom_base]))

    def _publish_feedback(self, stamp):
        x_m, y_m, yaw_rad = self.session.pose
        feedback = MoveBaseFeedback()
        feedback.base_position.header.stamp = stamp
        feedback.base_position.header.frame_id = self.global_frame
        feedback.base_position.pose.position.x = x_m
        feedback.base_position.pose.position.y = y_m
        feedback.base_position.pose.orientation = yaw_quaternion(yaw_rad)
        self.server.publish_feedback(feedback)

    def _poll_cpufreq(self):
        try:
            f_hz = fake_sysfs.effective_frequency_hz(self.cpu_root)
        except (OSError, ValueError) as error:  # a file caught half-written: keep the last frequency
            self.cpufreq_read_errors += 1
            rospy.logwarn_throttle(LOG_THROTTLE_S, 'sim_agr: cannot read the cpufreq tree (%s); %d read error(s) '
                                   'so far, the frequency stays %.4g GHz' % (error, self.cpufreq_read_errors,
                                                                            self.session.f_hz / 1e9))
            return
        if abs(f_hz - self.session.f_hz) < 1.0:
            return
        self.session.set_cpu_frequency(f_hz)
        try:
            fake_sysfs.sync_cur_freq(self.cpu_root)  # what the kernel does: scaling_cur_freq follows
        except (OSError, ValueError):
            self.cpufreq_read_errors += 1
        rospy.loginfo('sim_agr: CPU frequency %.4g GHz (from the cpufreq tree)', f_hz / 1e9)

    def _finish(self, summary):
        if summary['outcome'] == OUTCOME_SUCCEEDED:
            self.server.set_succeeded(MoveBaseResult(), 'goal reached in %.1f s, %.1f m, true energy %.1f J'
                                      % (summary['duration_s'], summary['distance_m'], summary['true_energy_j']))
        else:
            self.server.set_aborted(MoveBaseResult(), 'failed (%s) after %.1f s' % (summary['failure_reason'],
                                                                                   summary['duration_s']))
        self._task_finished(summary)

    def _task_finished(self, summary):
        if summary is None:
            return
        self.tasks_finished += 1
        safe = _json_safe(summary)
        rospy.loginfo('sim_agr: task %s %s: %s, %.1f s, %.1f m, true energy %.1f J, %d plan(s)', summary['task_id'],
                      summary['outcome'], summary['route'], summary['duration_s'], summary['distance_m'],
                      summary['true_energy_j'], summary['plan_version'])
        if summary['kind'] in (GOAL_ROUTE, GOAL_STRAIGHT):
            self.energy_pub.publish(Float64(summary['true_energy_j']))
        text = json.dumps(safe, sort_keys=True)
        self.last_task_pub.publish(String(text))
        if self.task_log:
            try:
                with open(self.task_log, 'a') as handle:
                    handle.write(text + '\n')
            except (IOError, OSError) as error:
                rospy.logerr('sim_agr: ~task_log %s: cannot write (%s)', self.task_log, error)

    # ------------------------------------------------------------------ shutdown
    def linger(self):
        time.sleep(self.shutdown_linger_s)

    def shutdown(self):
        if self._made_temp_root:
            shutil.rmtree(self.sysfs_root, ignore_errors=True)


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    if argv and argv[0] == '--make-cpufreq-tree':
        return make_tree_main(argv[1:])
    rospy.init_node(NODE_NAME)
    route_core_logging()
    if not rospy.get_param('/use_sim_time', False):
        rospy.logfatal('sim_agr publishes the simulation clock on /clock: set /use_sim_time true before any '
                       'node starts (<param name="/use_sim_time" value="true"/> in the launch file)')
        return 1
    try:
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
