"""What the simulated AGR is under either move_base: the part of sim_agr both of its modes share.

SimRobotNode owns the clock (/clock, sim time speedup x faster than wall time; each step ~1/rail_rate_hz
of sim time; with ~wall_clock true no /clock: every node on wall time at speed-up 1, as on a robot, and
each stamp the wall time its step is due at), the rails (/ina_publisher/<rail>, /ina_publisher/total,
all in one /ina_publisher/rails), /odom and /tf (map->odom identity, odom->base_link), /scan, the
Xavier-like cpufreq tree the robot's frequency is read from, the battery, ~true_energy_j and
~last_task. A mode gives the session (the robot) and what it adds at each step:
ros.sim.sim_agr.SimAgrNode plays move_base too (the stand-in), ros.sim.real_stack.RealStackAgrNode is
driven by the real move_base.
"""
import json
import math
import os
import shutil
import sys
import tempfile
import threading
import time
from typing import List

import rospy
from geometry_msgs.msg import Quaternion, TransformStamped, Twist
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import LaserScan
from std_msgs.msg import Float64, String
from tf2_msgs.msg import TFMessage

from pecc_ros1.testing import fake_sysfs
from pecc_ros1.param_checks import (ConfigError, check_bool, check_choice, check_int, check_non_negative,
                                    check_positive, check_text)
from pecc_ros1.ros import params
from pecc_ros1.ros.robot.ina_publisher import RAILS_TOPIC, topic_name_for
from pecc_ros1.ros.robot.rail_topics import rail_powers, rail_powers_class
from pecc_ros1.sim import compute
from pecc_ros1.sim.lidar import beam_angles_rad
from pecc_ros1.sim.pacing import Pacer
from pecc_ros1.sim.routes import UnknownRouteError, get_route
from pecc_ros1.sim.session import GOAL_ROUTE, GOAL_STRAIGHT, UNMATCHED_GOAL_POLICIES

TREE_MARKER = 'pecc_sim_agr_tree'   # file at a sysfs root made by sim_agr: safe to reuse
LOG_THROTTLE_S = 10.0
SCAN_BEAMS = 72
SCAN_RANGE_MAX_M = 25.0             # RPLidar S1 (40 m white, ~10-25 m typical)
_EPS_S = 1e-9
DRIVEN_KINDS = (GOAL_ROUTE, GOAL_STRAIGHT, 'move_base')   # tasks whose true energy is published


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


class SimRobotNode(object):
    """What sim_agr is in either mode: the clock, the rails, odom and tf, the scan, the cpufreq tree, the
    battery and the task log. A mode (SimAgrNode, the stand-in; ros.sim.real_stack, under the real
    move_base) gives the session and what it adds each step (_publish_due)."""

    scan_beams = SCAN_BEAMS
    scan_range_max_m = SCAN_RANGE_MAX_M

    def __init__(self):
        self._lock = threading.RLock()
        self._read_parameters()
        self._made_temp_root = False
        self.cpu_root = self._prepare_cpufreq_tree()
        self.cpufreq_read_errors = 0
        self._scan_angles = beam_angles_rad(self.scan_beams)
        self.pacer = Pacer(self.speedup, self.max_lag_s)
        self._epoch_minus_monotonic_s = time.time() - time.monotonic()  # wall_clock: stamps in epoch time
        self._last_task_summary = None
        self.tasks_finished = 0

    def _start_clock_schedules(self):
        self._schedules = dict((name, _Schedule(rate)) for name, rate in (
            ('rails', self.rail_rate_hz), ('odom', self.odom_rate_hz), ('feedback', self.feedback_rate_hz),
            ('cpufreq', self.cpufreq_poll_hz)))
        rospy.set_param('~cpufreq_root', self.cpu_root)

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
        self.wall_clock = params.get('wall_clock', False, check_bool)
        if self.wall_clock and self.speedup != 1.0:
            raise ParameterError('~speedup: %g with ~wall_clock true (wall time runs at 1)' % self.speedup)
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
        self.clock_pub = None if self.wall_clock else rospy.Publisher('/clock', Clock, queue_size=10)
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
        self.rails_pub = rospy.Publisher(self.rail_namespace + '/' + RAILS_TOPIC, rail_powers_class(),
                                         queue_size=rail_queue)
        self.energy_pub = rospy.Publisher('~true_energy_j', Float64, queue_size=10)
        self.last_task_pub = rospy.Publisher('~last_task', String, queue_size=1, latch=True)

    # ------------------------------------------------------------------ main loop
    def stamp(self, session_s):
        # type: (float) -> rospy.Time
        """The ROS time of session time session_s: itself under sim time; with ~wall_clock, the wall
        time its step is due at (the pacer re-bases after a lag, so stamps stay on the wall clock)."""
        if not self.wall_clock:
            return rospy.Time.from_sec(session_s)
        return rospy.Time.from_sec(self._epoch_minus_monotonic_s + self.pacer.due_s(session_s))

    def spin(self):
        pacer = self.pacer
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
        stamp = self.stamp(now_s)
        if self._schedules['rails'].due(now_s):
            # Before /clock: receivers stamp a Float64 rail on arrival, and their clock then reliably
            # holds the previous step's time (published a whole step ago). After it, a busy receiver
            # would stamp some samples with the new time and some with the old one (equal stamps).
            with self._lock:
                self._publish_rails()
        if self.clock_pub is not None:
            self.clock_pub.publish(Clock(clock=stamp))
        with self._lock:
            self._publish_due(now_s, stamp, events)

    def _publish_scan(self, scan_s):
        self._published_scan_s = scan_s
        x_m, y_m, yaw_rad = self.session.pose
        scan = LaserScan()
        scan.header.stamp = self.stamp(scan_s)
        scan.header.frame_id = self.base_frame
        scan.angle_min = float(self._scan_angles[0])
        scan.angle_increment = 2.0 * math.pi / self.scan_beams
        scan.angle_max = float(self._scan_angles[-1])
        scan.range_min = 0.05
        scan.range_max = self.scan_range_max_m
        scan.ranges = [float(value) for value in self._scan_ranges_m(x_m, y_m, yaw_rad)]
        self.scan_pub.publish(scan)

    def _scan_ranges_m(self, x_m, y_m, yaw_rad):
        raise NotImplementedError

    def _publish_rails(self):
        readings = self.session.read_rails()
        for rail, power_w in readings.items():
            self.rail_pubs[rail].publish(Float64(power_w))
        self.total_pub.publish(Float64(sum(readings.values())))
        # Stamped with the step the readings end (ahead of the clock published next, by one step).
        self.rails_pub.publish(rail_powers(self.stamp(self.session.time_s), readings))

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

    def _task_finished(self, summary):
        if summary is None:
            return
        self.tasks_finished += 1
        safe = _json_safe(summary)
        rospy.loginfo('sim_agr: task %s %s: %s, %.1f s, %.1f m, true energy %.1f J%s', summary['task_id'],
                      summary['outcome'], summary['route'], summary['duration_s'], summary['distance_m'],
                      summary['true_energy_j'],
                      ', %d plan(s)' % summary['plan_version'] if 'plan_version' in summary else '')
        if summary['kind'] in DRIVEN_KINDS:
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
