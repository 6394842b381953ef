"""profile_sweep's ros backend: a robot (or the simulated AGR's ROS node) driven through move_base.

    rosrun pecc_ros1 profile_sweep --backend ros --goals ROUTE.yaml --out SWEEP.csv [common options]
        [--rails NAME=TOPIC,... | --rails-ns /ina_publisher] [--frequency-backend cpufreq|nvpmodel]
        [--cpufreq-root /sys/devices/system/cpu] [--cpufreq-method userspace|minmax]
        [--nvpmodel-conf /etc/nvpmodel.conf] [--dwa-server /move_base/DWAPlannerROS]
        [--move-base move_base] [--scan-topic /scan] [--cmd-vel-topic /cmd_vel] [--odom-topic /odom]
        [--goal-timeout-s 600] [--settle-s 1.0] [--connect-timeout-s 30]

Each run: set the pair through pecc_node's own actuators (SpeedActuator: DWA's max_vel_x and
max_vel_trans by dynamic_reconfigure; FrequencyActuator: cpufreq or nvpmodel) and wait until both are
applied; drive to the route's start pose if it has one (not metered); wait settle_s; then meter while
move_base drives the route's goals in order (actionlib, move_base_msgs/MoveBaseAction): the rails
(std_msgs/Float64 [W], as ina_publisher publishes them) through the core EnergyMeter, the e2e latency
from /scan stamps to /cmd_vel arrivals through the core LatencyTracker (latency_monitor's
ScanCommandLatency: the same pairing and clock-reset rules as that node), distance and speed from /odom;
the record's percentiles and RD by pecc_ros1.run_stats (pecc_ros1.profiling.recorder.RunRecorder). A goal
that move_base does not reach (aborted, rejected, or over --goal-timeout-s: cancelled) ends the run as failed;
not getting back to the start pose, an actuator that cannot be set, or move_base missing stops the sweep
(BackendError; the log keeps every finished run). At the end (also on Ctrl-C) the active goal is
cancelled and the DWA speeds and CPU frequency settings found at start are restored.

Do not run pecc_node during a sweep: it sets the same caps.
"""
import argparse
import math
import sys
import threading
import time
from typing import Dict, List, Optional, Tuple

import actionlib
import rosgraph
import rospy
from actionlib_msgs.msg import GoalStatus
from geometry_msgs.msg import Twist
from move_base_msgs.msg import MoveBaseAction, MoveBaseGoal
from nav_msgs.msg import Odometry
from sensor_msgs.msg import LaserScan
from std_msgs.msg import Float64
from std_srvs.srv import Trigger

from pecc_ros1.hardware import rail_sets
from pecc_ros1.pair_grid import F_MATCH_TOLERANCE_HZ
from pecc_ros1.profiling import cli as profiling_cli
from pecc_ros1.profiling.goals import RouteGoals, load_route_goals
from pecc_ros1.profiling.grid import parse_frequencies, parse_speeds
from pecc_ros1.profiling.recorder import RunRecorder
from pecc_ros1.profiling.sweep import BackendError, SweepError
from pecc_ros1.actuators.frequency import FrequencyActuator, FrequencyBackendError, make_frequency_backend
from pecc_ros1.ros.robot.latency_monitor import ScanCommandLatency, speed_of
from pecc_ros1.param_checks import ConfigError
from pecc_ros1.ros.robot import ina_publisher
from pecc_ros1.ros.rosconsole import route_core_logging
from pecc_ros1.ros.tools.processes import master_is_up
from pecc_ros1.sweep_log import SweepLog, SweepLogError, rail_column
from pecc_ros1.actuators.speed import SpeedActuator
from pecc_ros1.ros.robot.dwa_client import DynamicReconfigureSpeedClient

NODE_NAME = 'profile_sweep'
STATE_NAMES = dict((getattr(GoalStatus, name), name) for name in (
    'PENDING', 'ACTIVE', 'PREEMPTED', 'SUCCEEDED', 'ABORTED', 'REJECTED', 'PREEMPTING', 'RECALLING', 'RECALLED',
    'LOST'))
CAP_APPLIED_TOLERANCE_MPS = 1e-3
TOTAL_RAIL = 'total'  # ina_publisher's sum of the rails: not a rail of its own
RAILS_STABLE_S = 2.0  # the rail topics must stay the same this long: a publisher advertises them one by one


def parse_rails_option(text):
    # type: (str) -> Dict[str, str]
    """--rails NAME=TOPIC,NAME=TOPIC -> {name: topic}."""
    rails = {}  # type: Dict[str, str]
    for item in [cell.strip() for cell in text.split(',') if cell.strip()]:
        name, sep, topic = item.partition('=')
        if not sep or not name.strip() or not topic.strip():
            raise SweepError('--rails %r: expected NAME=TOPIC[,NAME=TOPIC...]' % text)
        if name.strip() in rails:
            raise SweepError('--rails: rail %s given twice' % name.strip())
        rails[name.strip()] = topic.strip()
    if not rails:
        raise SweepError('--rails: no rail given')
    return rails


def expected_rail_topics(namespace):
    # type: (str) -> Optional[List[str]]
    """The rail topics ina_publisher's ~rails parameter (namespace + 'rails', on the master) says it will
    publish, names as in namespace; None when it lists none (it publishes every rail it finds)."""
    value = rospy.get_param(namespace + 'rails', None)
    try:
        names = ina_publisher.parse_rails(value)
    except ConfigError:
        return None  # ina_publisher refuses it itself
    return sorted(ina_publisher.topic_name_for(name) for name in names) or None


def _rail_topics_in(namespace):
    # type: (str) -> Dict[str, str]
    return dict((topic[len(namespace):], topic) for topic, kind in rospy.get_published_topics(namespace)
                if kind == 'std_msgs/Float64' and topic.startswith(namespace)
                and '/' not in topic[len(namespace):] and topic[len(namespace):] != TOTAL_RAIL)


def _summed(rails):
    # type: (Dict[str, str]) -> Dict[str, str]
    """The rails whose sum is the power: with VDD_IN (POM_5V_IN) there, not its sub-rails (rail_sets)."""
    kept = rail_sets.summed_rails(sorted(rails))
    left_out = sorted(set(rails) - set(kept))
    if left_out:
        rospy.loginfo('profile_sweep: %s left out: inside %s, which is metered', ', '.join(left_out),
                      rail_sets.module_input_rail(rails))
    return {name: rails[name] for name in kept}


def discover_rails(namespace, timeout_s, stable_s=RAILS_STABLE_S):
    # type: (str, float, float) -> Dict[str, str]
    """Every std_msgs/Float64 topic in namespace except its total (ina_publisher's layout), once the set
    has not changed for stable_s and holds every rail ina_publisher's ~rails names (when it names any):
    a rail advertised a moment after the first would otherwise be left out of the whole sweep."""
    namespace = rospy.resolve_name(namespace).rstrip('/') + '/'
    expected = expected_rail_topics(namespace)
    deadline = time.monotonic() + timeout_s
    rails, changed_s = {}, time.monotonic()  # type: Dict[str, str], float
    while True:
        found = _rail_topics_in(namespace)
        now_s = time.monotonic()
        if found != rails:
            rails, changed_s = found, now_s
        missing = sorted(set(expected or []) - set(rails))
        if rails and not missing and now_s - changed_s >= stable_s:
            return _summed(rails)
        if now_s > deadline or rospy.is_shutdown():
            break
        time.sleep(0.2)
    if not rails:
        raise BackendError('no std_msgs/Float64 rail topic in %s after %g s (is ina_publisher running? '
                           'or give --rails NAME=TOPIC,...)' % (namespace, timeout_s))
    if missing:
        raise BackendError('%srails names %s, but %s is not advertised after %g s (found: %s)' % (
            namespace, ', '.join(expected or []), ', '.join(namespace + name for name in missing), timeout_s,
            ', '.join(sorted(rails))))
    rospy.logwarn('%s: the rail topics in %s still changed %.1f s ago; taking %s' % (
        rospy.get_name(), namespace, time.monotonic() - changed_s, ', '.join(sorted(rails))))
    return rails


class RosSweepBackend(object):
    """run_pair() drives the route once at a pair and returns its record; close() restores the robot.

    The node must be initialised (rospy.init_node) before; subscribers run from construction on and only
    record while a run is metered.
    """

    def __init__(self, route, rails, speed_actuator, frequency_actuator, move_base_ns='move_base',
                 scan_topic='/scan', cmd_vel_topic='/cmd_vel', odom_topic='/odom', goal_timeout_s=600.0,
                 settle_s=1.0, connect_timeout_s=30.0, actuator_timeout_s=10.0, reset_service=''):
        # type: (RouteGoals, Dict[str, str], SpeedActuator, FrequencyActuator, str, str, str, str, float, float, float, float, str) -> None
        """reset_service: a std_srvs/Trigger that puts the robot back at the start (sim_agr's ~reset under the
        real move_base), called before each run instead of driving to the route's start pose."""
        self.route = route
        self.reset_service = reset_service
        self.route_name = route.name
        self.rails = dict(rails)
        self.speed_actuator = speed_actuator
        self.frequency_actuator = frequency_actuator
        self.goal_timeout_s = float(goal_timeout_s)
        self.settle_s = float(settle_s)
        self.connect_timeout_s = float(connect_timeout_s)
        self.actuator_timeout_s = float(actuator_timeout_s)
        self._lock = threading.Lock()
        self._recorder = None  # type: Optional[RunRecorder]
        self._latency = self._new_latency_tracker()
        self._last_rail_w = {}  # type: Dict[str, float]
        self._last_pose = None  # type: Optional[Tuple[float, float, float]]  # x, y, speed
        self._last_pose_s = -math.inf  # the stamp of _last_pose
        self._goal_active = False
        self._closed = False
        self.client = actionlib.SimpleActionClient(move_base_ns, MoveBaseAction)
        self._subscribers = [rospy.Subscriber(topic, Float64, self._on_rail, callback_args=name, queue_size=50)
                             for name, topic in sorted(self.rails.items())]
        self._subscribers += [rospy.Subscriber(scan_topic, LaserScan, self._on_scan, queue_size=10),
                              rospy.Subscriber(cmd_vel_topic, Twist, self._on_command, queue_size=10),
                              rospy.Subscriber(odom_topic, Odometry, self._on_odom, queue_size=50)]
        self._started = False

    # ------------------------------------------------------------------ the sweep's face
    def rail_names(self):
        # type: () -> List[str]
        return sorted(self.rails)

    def available_frequencies_hz(self):
        # type: () -> Optional[List[float]]
        backend = self.frequency_actuator.backend
        if backend is None:
            return None
        if hasattr(backend, 'has_frequency_table') and not backend.has_frequency_table():
            return None  # a bounds-only driver: any value goes, the grid must be given
        return list(backend.available_frequencies_hz())

    def start(self):
        # type: () -> None
        """Connect to move_base, the actuators and the rails; BackendError if any is missing."""
        self.frequency_actuator.start()
        if not self.frequency_actuator.enabled:
            raise BackendError('CPU frequency control is unavailable: %s' % self.frequency_actuator.disabled_reason)
        self.speed_actuator.start()
        if not self.client.wait_for_server(rospy.Duration(self.connect_timeout_s)):
            raise BackendError('move_base action server %s not available after %.0f s'
                               % (self.client.action_client.ns, self.connect_timeout_s))
        self._wait_for_rails()
        self._started = True

    def run_pair(self, f_hz, s_max_mps, run_index):
        # type: (float, float, int) -> Dict
        if not self._started:
            self.start()
        self._set_pair(f_hz, s_max_mps)
        if self.reset_service:
            self._reset()
        elif self.route.start is not None and not self._drive(self.route.start):
            raise BackendError('could not drive back to the start pose %r (move_base: %s): the next runs would '
                               'not start from the same place' % (self.route.start, self._state_name()))
        at_start_s = self._now_s()
        self._sleep(self.settle_s)
        # The pose that starts the run's path must be from after the drive to the start: a pose from
        # before (its odometry still queued; a simulator that puts the robot at the start in one step)
        # would add the whole jump to the run's distance.
        self._wait_for_pose_after(at_start_s)
        start_s = self._now_s()
        with self._lock:
            # A scan still waiting for its command belongs to before the run (the last planning cycle of
            # the previous goal): paired with the run's first command it would count the idle time as
            # an e2e latency.
            self._latency = self._new_latency_tracker()
            self._recorder = RunRecorder(self.rail_names(), start_s, dict(self._last_rail_w))
            if self._last_pose is not None:
                # The robot's pose at the start (it moves before the next odometry message arrives).
                self._recorder.add_odometry(start_s, *self._last_pose)
        succeeded = True
        try:
            for goal in self.route.goals:
                if not self._drive(goal):
                    rospy.logwarn('%s: goal %r at f %.3f GHz, s_max %.2f m/s, run %d: %s' % (
                        rospy.get_name(), goal, f_hz / 1e9, s_max_mps, run_index, self._state_name()))
                    succeeded = False
                    break
        finally:
            end_s = self._now_s()
            with self._lock:
                self._recorder.stop(end_s)
            self._wait_for_odometry_after(end_s)
            with self._lock:
                recorder, self._recorder = self._recorder, None
        return recorder.record(succeeded, self.route_name)

    def close(self):
        # type: () -> None
        """Cancel a goal in progress; put back the DWA speeds and CPU settings found at start."""
        if self._closed:
            return
        self._closed = True
        if self._goal_active:
            self.client.cancel_all_goals()
        for subscriber in self._subscribers:
            subscriber.unregister()
        speed_ok = self.speed_actuator.shutdown(self.actuator_timeout_s)
        frequency_ok = self.frequency_actuator.shutdown(self.actuator_timeout_s)
        if speed_ok and frequency_ok:
            rospy.loginfo('%s: DWA speeds and CPU frequency settings restored' % rospy.get_name())

    # ------------------------------------------------------------------ steps
    def _set_pair(self, f_hz, s_max_mps):
        # type: (float, float) -> None
        self.frequency_actuator.request(f_hz)
        self.speed_actuator.request_cap(s_max_mps)
        if not self.frequency_actuator.wait_idle(self.actuator_timeout_s) or self.frequency_actuator.failed:
            reason = self.frequency_actuator.error or 'no answer within %.0f s' % self.actuator_timeout_s
            raise BackendError('cannot set the CPU frequency %.4g GHz: %s' % (f_hz / 1e9, reason))
        applied_f_hz = self.frequency_actuator.applied_f_hz
        if applied_f_hz is None or abs(applied_f_hz - f_hz) > F_MATCH_TOLERANCE_HZ:
            raise BackendError('asked for %.0f Hz, the CPU runs at %r Hz: not an available frequency?'
                               % (f_hz, applied_f_hz))
        if not self.speed_actuator.wait_synced(self.actuator_timeout_s):
            raise BackendError('cannot set the DWA speed cap %.2f m/s on %s: %s' % (
                s_max_mps, self.speed_actuator.server_name, self.speed_actuator.error or 'no answer'))
        applied_mps = self.speed_actuator.applied_cap_mps
        if applied_mps is None or abs(applied_mps - s_max_mps) > CAP_APPLIED_TOLERANCE_MPS:
            raise BackendError('asked DWA for a %.3f m/s cap, it holds %r m/s (clamped by its limits?)'
                               % (s_max_mps, applied_mps))

    def _reset(self):
        try:
            rospy.wait_for_service(self.reset_service, self.connect_timeout_s)
            response = rospy.ServiceProxy(self.reset_service, Trigger)()
        except (rospy.ROSException, rospy.ServiceException) as error:
            raise BackendError('--reset-service %s: %s' % (self.reset_service, error))
        if not response.success:
            raise BackendError('--reset-service %s refused: %s' % (self.reset_service, response.message))

    def _drive(self, pose):
        """Send one goal and wait for its end; True when move_base reached it."""
        goal = MoveBaseGoal()
        goal.target_pose.header.frame_id = self.route.frame_id
        goal.target_pose.header.stamp = rospy.Time.now()
        goal.target_pose.pose.position.x = pose.x_m
        goal.target_pose.pose.position.y = pose.y_m
        goal.target_pose.pose.orientation.z = math.sin(0.5 * pose.yaw_rad)
        goal.target_pose.pose.orientation.w = math.cos(0.5 * pose.yaw_rad)
        self._goal_active = True
        try:
            self.client.send_goal(goal)
            finished = self.client.wait_for_result(rospy.Duration(self.goal_timeout_s))
            if rospy.is_shutdown():
                raise BackendError('ROS is shutting down')
            if not finished:
                rospy.logwarn('%s: goal %r not reached within %.0f s: cancelled' % (
                    rospy.get_name(), pose, self.goal_timeout_s))
                self.client.cancel_goal()
                self.client.wait_for_result(rospy.Duration(5.0))
                return False
        except BaseException:
            self.client.cancel_all_goals()  # Ctrl-C or an error: the robot must not drive on alone
            raise
        finally:
            self._goal_active = False
        return self.client.get_state() == GoalStatus.SUCCEEDED

    def _wait_for_odometry_after(self, end_s, timeout_s=1.0):
        # type: (float, float) -> None
        """The pose at the goal comes with the first odometry after the result: wait for it (bounded),
        or the distance would miss the last odometry step."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline and not rospy.is_shutdown():
            with self._lock:
                if self._recorder is None or self._recorder.last_odometry_s >= end_s:
                    return
            time.sleep(0.005)

    @staticmethod
    def _new_latency_tracker():
        # type: () -> ScanCommandLatency
        return ScanCommandLatency(window=1, max_latency_s=5.0)

    def _wait_for_pose_after(self, since_s, timeout_s=1.0):
        # type: (float, float) -> None
        """Wait (bounded) for an odometry message stamped at or after since_s."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline and not rospy.is_shutdown():
            with self._lock:
                if self._last_pose_s >= since_s:
                    return
            time.sleep(0.005)
        rospy.logwarn('%s: no odometry since the robot reached the start pose: the run starts from the pose '
                      'last heard of' % rospy.get_name())

    def _state_name(self):
        # type: () -> str
        state = self.client.get_state()
        return '%s%s' % (STATE_NAMES.get(state, str(state)),
                         (' (%s)' % self.client.get_goal_status_text()) if self.client.get_goal_status_text() else '')

    def _wait_for_rails(self):
        deadline = time.monotonic() + self.connect_timeout_s
        while time.monotonic() < deadline and not rospy.is_shutdown():
            with self._lock:
                missing = sorted(set(self.rails) - set(self._last_rail_w))
            if not missing:
                return
            time.sleep(0.1)
        raise BackendError('no sample within %.0f s from rail(s) %s' % (
            self.connect_timeout_s, ', '.join('%s (%s)' % (name, self.rails[name]) for name in missing)))

    @staticmethod
    def _now_s():
        # type: () -> float
        return rospy.get_rostime().to_sec()

    @staticmethod
    def _sleep(seconds):
        # type: (float) -> None
        if seconds > 0:
            rospy.sleep(seconds)

    # ------------------------------------------------------------------ callbacks
    def _on_rail(self, message, rail):
        now_s = self._now_s()
        power_w = float(message.data)
        with self._lock:
            if math.isfinite(power_w):
                self._last_rail_w[rail] = power_w
            if self._recorder is not None:
                self._recorder.add_rail_sample(rail, now_s, power_w)

    def _on_scan(self, message):
        with self._lock:
            self._latency.on_scan(message.header.stamp.to_sec())

    def _on_command(self, _message):
        now_s = self._now_s()
        with self._lock:
            latency_s = self._latency.on_command(now_s)
            if latency_s is not None and self._recorder is not None:
                self._recorder.add_latency(now_s, latency_s)

    def _on_odom(self, message):
        stamp_s = message.header.stamp.to_sec() or self._now_s()
        position = message.pose.pose.position
        speed_mps = speed_of(message.twist.twist)
        with self._lock:
            self._last_pose = (position.x, position.y, speed_mps)
            self._last_pose_s = stamp_s
            if self._recorder is not None:
                self._recorder.add_odometry(stamp_s, position.x, position.y, speed_mps)


# ---------------------------------------------------------------------- command line
def add_ros_arguments(parser):
    # type: (argparse.ArgumentParser) -> None
    group = parser.add_argument_group('ros backend')
    group.add_argument('--goals', help='the route file (YAML: name, frame_id, start, goals; see config/routes/)')
    rails = group.add_mutually_exclusive_group()
    rails.add_argument('--rails', help='power rails NAME=TOPIC,... (std_msgs/Float64 [W])')
    rails.add_argument('--rails-ns', default='/ina_publisher',
                       help='take every std_msgs/Float64 topic in this namespace but total (default /ina_publisher)')
    group.add_argument('--frequency-backend', choices=('cpufreq', 'nvpmodel', 'nvpmodel_cpufreq'),
                       default='cpufreq',
                       help='how the CPU frequency is set, as pecc_node (default cpufreq)')
    group.add_argument('--cpufreq-root', default='/sys/devices/system/cpu', help='(default %(default)s)')
    group.add_argument('--cpufreq-method', choices=('userspace', 'minmax'), default='userspace',
                       help='userspace governor + scaling_setspeed, or scaling_min = max_freq (default userspace)')
    group.add_argument('--nvpmodel-conf', default='/etc/nvpmodel.conf', help='(default %(default)s)')
    group.add_argument('--dwa-server', default='/move_base/DWAPlannerROS',
                       help='DWA\'s dynamic_reconfigure server (default %(default)s)')
    group.add_argument('--move-base', default='move_base', help='the MoveBaseAction namespace (default move_base)')
    group.add_argument('--scan-topic', default='/scan', help='sensor_msgs/LaserScan (default /scan)')
    group.add_argument('--cmd-vel-topic', default='/cmd_vel', help='geometry_msgs/Twist (default /cmd_vel)')
    group.add_argument('--odom-topic', default='/odom', help='nav_msgs/Odometry (default /odom)')
    group.add_argument('--goal-timeout-s', type=float, default=600.0, help='per goal, then cancelled (default 600)')
    group.add_argument('--settle-s', type=float, default=1.0, help='wait after setting the pair (default 1 s)')
    group.add_argument('--reset-service', default='',
                       help='std_srvs/Trigger called before each run instead of driving to the start pose '
                            '(sim_agr\'s /sim_agr/reset under the real move_base)')
    group.add_argument('--connect-timeout-s', type=float, default=30.0,
                       help='for move_base, the DWA server and the rails (default 30 s)')


def check_inputs(args):
    # type: (argparse.Namespace) -> RouteGoals
    """Everything that needs no ROS, checked before waiting for the master: the route file, --rails,
    the sweep log (a device or a broken log), --f-hz and --s-max-list. Returns the route."""
    if not args.goals:
        raise SweepError('--backend ros needs --goals ROUTE.yaml (the goals move_base drives)')
    route = load_route_goals(args.goals)
    if args.rails:
        parse_rails_option(args.rails)
    SweepLog(args.out)
    if args.f_hz:
        parse_frequencies(args.f_hz)
    if args.s_max_list:
        parse_speeds(args.s_max_list)
    return route


def wait_for_master(timeout_s, master_uri=None):
    # type: (float, Optional[str]) -> None
    """Until the ROS master answers (rospy.init_node would wait for ever); BackendError after timeout_s."""
    uri = master_uri or rosgraph.get_master_uri()
    deadline = time.monotonic() + timeout_s
    while not master_is_up(uri, '/' + NODE_NAME):
        if time.monotonic() > deadline:
            raise BackendError('no ROS master at %s after %g s (is roscore running? ROS_MASTER_URI?; '
                               '--connect-timeout-s waits longer)' % (uri, timeout_s))
        time.sleep(0.2)


def dwa_cap_range(server_name, timeout_s):
    # type: (str, float) -> Tuple[float, float]
    """The speed caps the DWA server takes without clamping: the intersection of its max_vel_x and
    max_vel_trans ranges (parameter_descriptions); (0, inf) when it does not describe them."""
    from dynamic_reconfigure.client import Client  # only for the check
    try:
        client = Client(server_name, timeout=timeout_s)
    except rospy.ROSException as error:
        raise BackendError('DWA server %s: %s' % (server_name, error))
    try:
        descriptions = client.get_parameter_descriptions(timeout=timeout_s) or []
    finally:
        client.close()
    low, high = 0.0, math.inf
    for description in descriptions:
        if description.get('name') in ('max_vel_x', 'max_vel_trans'):
            low = max(low, float(description.get('min', low)))
            high = min(high, float(description.get('max', high)))
    return low, high


def check_caps(s_list_mps, cap_range_mps, server_name):
    # type: (List[float], Tuple[float, float], str) -> None
    """SweepError for a cap the DWA server would clamp (the run would drive another cap than logged)."""
    low, high = cap_range_mps
    outside = [s for s in s_list_mps if not low <= s <= high]
    if outside:
        raise SweepError('--s-max-list: %g m/s is outside the caps %s accepts (max_vel_x, max_vel_trans within '
                         '%g..%g m/s): it would clamp it' % (outside[0], server_name, low, high))


def check_log_rails(log, rail_names):
    # type: (SweepLog, List[str]) -> None
    """SweepError when a log being resumed was recorded with other rails than this sweep meters: its
    runs would not add up to the same power (the log's header names its rails)."""
    recorded = sorted(log.rail_columns)
    metered = sorted(rail_column(name) for name in rail_names)
    if recorded and recorded != metered:
        raise SweepError('%s was recorded with the rails %s; this sweep meters %s (not metered now: %s; new: %s)' % (
            log.path, ', '.join(recorded), ', '.join(metered), ', '.join(sorted(set(recorded) - set(metered))) or
            'none', ', '.join(sorted(set(metered) - set(recorded))) or 'none'))


def backend_from_args(args, route=None):
    # type: (argparse.Namespace, Optional[RouteGoals]) -> RosSweepBackend
    if route is None:
        route = check_inputs(args)
    if args.route:
        route.name = args.route
    rails = parse_rails_option(args.rails) if args.rails else discover_rails(args.rails_ns, args.connect_timeout_s)
    try:
        frequency_backend = make_frequency_backend(args.frequency_backend, cpufreq_root=args.cpufreq_root,
                                                   cpufreq_method=args.cpufreq_method,
                                                   nvpmodel_conf=args.nvpmodel_conf)
    except FrequencyBackendError as error:
        raise BackendError(str(error))
    speed = SpeedActuator(args.dwa_server, DynamicReconfigureSpeedClient,
                          connect_timeout_s=min(args.connect_timeout_s, 5.0))
    return RosSweepBackend(route, rails, speed, FrequencyActuator(frequency_backend, args.frequency_backend),
                           move_base_ns=args.move_base, scan_topic=args.scan_topic, cmd_vel_topic=args.cmd_vel_topic,
                           odom_topic=args.odom_topic, goal_timeout_s=args.goal_timeout_s, settle_s=args.settle_s,
                           connect_timeout_s=args.connect_timeout_s, reset_service=args.reset_service)


def main(argv=None):
    # type: (Optional[List[str]]) -> int
    """profile_sweep --backend ros: the node's own signal handling is off, so Ctrl-C reaches the sweep,
    which cancels the goal and restores the robot before ROS shuts down."""
    argv = rospy.myargv(sys.argv)[1:] if argv is None else list(argv)
    args = profiling_cli.build_parser(add_ros_arguments).parse_args(argv)
    try:
        route = check_inputs(args)
        wait_for_master(args.connect_timeout_s)
    except (SweepError, SweepLogError, BackendError) as error:
        sys.stderr.write('profile_sweep: error: %s\n' % error)
        return 2
    rospy.init_node(NODE_NAME, anonymous=True, disable_signals=True)
    route_core_logging()
    try:
        try:
            backend = backend_from_args(args, route)
        except (SweepError, BackendError) as error:
            sys.stderr.write('profile_sweep: error: %s\n' % error)
            return 2
        sys.stderr.write('profile_sweep: rails: %s\n' % ', '.join(
            '%s (%s)' % (name, backend.rails[name]) for name in backend.rail_names()))
        try:
            check_log_rails(SweepLog(args.out), backend.rail_names())
            _f_hz_list, s_list = profiling_cli.grid_for(args, backend)
            check_caps(s_list, dwa_cap_range(args.dwa_server, min(args.connect_timeout_s, 5.0)), args.dwa_server)
        except (SweepError, SweepLogError, BackendError) as error:
            backend.close()
            sys.stderr.write('profile_sweep: error: %s\n' % error)
            return 2
        return profiling_cli.run_cli(args, backend)
    finally:
        rospy.signal_shutdown('profile_sweep done')
