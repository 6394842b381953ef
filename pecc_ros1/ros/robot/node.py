"""pecc_node: PECC beside an unmodified move_base (NavfnROS + DWAPlannerROS).

A thin ROS shell around pecc_ros1.controller.TaskController: it feeds the controller from topics (power
rails, the global plan, the robot's pose, move_base's action topics, budgets), applies its decisions to
DWA's speed cap (speed_actuator) and to the CPU frequency (frequency_actuator), and publishes ~status,
/diagnostics and the task ledger. The ROS API is documented in the README ("pecc_node").

The RD guard (latency_monitor) closes the loop from outside: its speed limit, when engaged, caps the DWA
speed at once at min(decided cap, limit). That min() lives in the speed actuator (set_limit), not in
the core: the decision, its predictions and the ledger stay PECC's own, and ~status says the guard is
engaged (rd_guard_active, speed_limit_mps).

Threads: rospy runs every subscriber, service and timer callback in its own thread, so one lock guards
the controller; actuators work in their own threads, so no callback ever waits on DWA or nvpmodel.
"""
import collections
import math
import os
import threading
import time
import traceback
from typing import Dict, List, Optional, Tuple

import rospy
import rospkg
from actionlib_msgs.msg import GoalStatusArray
from diagnostic_msgs.msg import DiagnosticStatus
from diagnostic_updater import Updater
from dynamic_reconfigure.server import Server
from move_base_msgs.msg import MoveBaseActionGoal, MoveBaseActionResult
from nav_msgs.msg import Path
from sensor_msgs.msg import BatteryState
from std_msgs.msg import Float32, Float64

from pecc_ros1.cfg import PECCConfig
from pecc_ros1.controller import TaskController
from pecc_ros1.models.base import ModelError
from pecc_ros1.models.table import TableError, profile_from_models
from pecc_ros1.msg import PeccStatus
from pecc_ros1.policy import Settings
from pecc_ros1.profile import Profile, ProfileError
from pecc_ros1.actuators.frequency import FrequencyActuator, FrequencyBackendError, make_frequency_backend
from pecc_ros1.goal_tracker import END, START, STATUS_NAMES, GoalTracker
from pecc_ros1.ledger_file import set_aside_cut_ledger_line
from pecc_ros1.param_checks import (CPUFREQ_METHODS, FREQUENCY_BACKENDS, POSE_SOURCES, SOLVERS, TABLE_SPEED_PARAMS,
                                  ConfigError, check_choice, check_non_negative, check_positive,
                                  parse_nvpmodel_modes, parse_rails, parse_table_f_hz, settings_from_config)
from pecc_ros1.ros.robot.pose_source import DEFAULT_POSE_TIMEOUT_S, PoseSource
from pecc_ros1.ros.rosconsole import route_core_logging
from pecc_ros1.actuators.speed import SpeedActuator
from pecc_ros1.srv import SetBudget, SetBudgetResponse

NODE_NAME = 'pecc'
LOG_THROTTLE_S = 10.0
REMEMBERED_GOALS = 64
RAIL_DRAIN_AT = 256  # queued rail samples that make a rail callback integrate them itself

OK = DiagnosticStatus.OK
WARN = DiagnosticStatus.WARN
ERROR = DiagnosticStatus.ERROR


def ros_now_s():
    # type: () -> float
    """rospy.get_time() without building a Time object on the wall clock: rail callbacks run some 600
    times a second on a robot, and rospy.get_time() was the dearest part of them."""
    if rospy.rostime.is_wallclock():
        return time.time()
    return rospy.get_rostime().to_sec()


def _plan_key(msg):
    """What tells a repeat of a plan (NavfnROS publishes each twice) without reading its poses; None for
    an unstamped plan, which is always read."""
    if not msg.poses or (msg.header.stamp.secs == 0 and msg.header.stamp.nsecs == 0):
        return None
    first, last = msg.poses[0].pose.position, msg.poses[-1].pose.position
    return (msg.header.stamp.secs, msg.header.stamp.nsecs, msg.header.frame_id, len(msg.poses),
            first.x, first.y, last.x, last.y)


def _rail_reader(msg_type):
    """(message class, fn(msg) -> (header stamp [s] or None, power [W])) for a rail type."""
    if msg_type == 'Float32':
        return Float32, lambda msg: (None, float(msg.data))
    if msg_type == 'Float64':
        return Float64, lambda msg: (None, float(msg.data))

    def battery(msg):
        # sensor_msgs/BatteryState: current is negative while discharging; the rail's draw is |V x I|.
        stamp_s = msg.header.stamp.to_sec()
        return (stamp_s if stamp_s > 0 else None), abs(float(msg.voltage) * float(msg.current))
    return BatteryState, battery


class PeccNode(object):
    def __init__(self):
        self._lock = threading.RLock()
        self._shutdown_lock = threading.Lock()
        self._shut_down = False
        self._timers = []  # type: List[rospy.Timer]
        self._configured = False  # False while the reconfigure server hands over the initial values
        self.loop_errors = 0
        self.last_loop_error = None  # type: Optional[str]
        self._last_plan = None  # type: Optional[Tuple[float, List[Tuple[float, float]]]]  # (received [s], points)
        self._last_plan_key = None  # type: Optional[tuple]
        # Rail samples wait here, unparsed, until whoever next takes the lock integrates them (every
        # control tick, task event, status and diagnostic does): a rail callback only appends.
        self._rail_inbox = collections.deque()  # type: collections.deque
        self._goal_seen_s = {}  # type: Dict[str, float]  # goal id -> when /move_base/goal showed it
        self._speed_limit_mps = None  # type: Optional[float]  # the RD guard's limit; None: released
        self._chosen_cap_mps = None  # type: Optional[float]  # last published on ~chosen_speed_cap_mps
        self.speed_limits_dropped = 0
        self._read_parameters()
        self.profile = self._load_profile()  # ProfileError / ConfigError: the node refuses to start
        if self.ledger_path and set_aside_cut_ledger_line(self.ledger_path):
            rospy.logwarn('ledger %s: its last line was cut (the node was killed while writing it?); moved to %s.cut'
                          % (self.ledger_path, self.ledger_path))
        self.controller = TaskController(self.profile, Settings(), [rail.name for rail in self.rails],
                                         ledger_path=self.ledger_path or None, max_power_w=self.max_power_w,
                                         first_sample_grace_s=self.rail_first_sample_grace_s)
        self.restore_at_task_end = False
        self.tracker = GoalTracker()
        self.speed = SpeedActuator(self.speed_server, connect_timeout_s=self.speed_timeout_s,
                                   retry_max_s=self.speed_retry_max_s)
        self.frequency = self._make_frequency_actuator()
        self.status_pub = rospy.Publisher('~status', PeccStatus, queue_size=1, latch=True)
        # The cap PECC chose (before the guard), so the guard can release once it is safe at that speed.
        self.chosen_cap_pub = rospy.Publisher('~chosen_speed_cap_mps', Float64, queue_size=1, latch=True)
        self.chosen_cap_pub.publish(Float64(math.nan))
        # The server calls _on_reconfigure with the initial values (from the YAML loaded at launch).
        self.reconfigure = Server(PECCConfig, self._on_reconfigure)
        self._configured = True
        self.pose = PoseSource(self.pose_source, self.global_frame, self.base_frame, self.move_base_ns + '/feedback',
                               self.pose_timeout_s)
        self.diagnostics = self._make_diagnostics()
        self._subscribe()
        rospy.loginfo('pecc_node: profile %s (%d pairs), rails %s, speed via %s, frequency via %s, mode %s',
                      self.profile.source, self.profile.pair_count, ', '.join(r.name for r in self.rails),
                      self.speed_server, self.frequency_backend, self.controller.settings.mode)

    # ------------------------------------------------------------------ set-up
    def _read_parameters(self):
        self._read_profile_parameters()
        self.rails = parse_rails(rospy.get_param('~rails', None))
        self.plan_topic = rospy.get_param('~plan_topic', '/move_base/NavfnROS/plan')
        self.move_base_ns = rospy.get_param('~move_base_ns', '/move_base').rstrip('/')
        self.global_frame = rospy.get_param('~global_frame', 'map')
        self.base_frame = rospy.get_param('~base_frame', 'base_link')
        self.pose_source = check_choice(rospy.get_param('~pose_source', 'auto'), POSE_SOURCES, '~pose_source')
        self.pose_timeout_s = check_positive(rospy.get_param('~pose_timeout_s', DEFAULT_POSE_TIMEOUT_S),
                                             '~pose_timeout_s')
        self.speed_server = rospy.get_param('~speed_server', '/move_base/DWAPlannerROS')
        self.speed_timeout_s = check_positive(rospy.get_param('~speed_timeout_s', 2.0), '~speed_timeout_s')
        self.speed_retry_max_s = check_positive(rospy.get_param('~speed_retry_max_s', 10.0), '~speed_retry_max_s')
        self.frequency_backend = check_choice(rospy.get_param('~frequency_backend', 'none'), FREQUENCY_BACKENDS,
                                              '~frequency_backend')
        self.cpufreq_root = rospy.get_param('~cpufreq_root', '/sys/devices/system/cpu')
        self.cpufreq_method = check_choice(rospy.get_param('~cpufreq_method', 'userspace'), CPUFREQ_METHODS,
                                           '~cpufreq_method')
        self.nvpmodel_conf = rospy.get_param('~nvpmodel_conf', '/etc/nvpmodel.conf')
        self.nvpmodel_command = rospy.get_param('~nvpmodel_command', 'nvpmodel')
        self.nvpmodel_modes = parse_nvpmodel_modes(rospy.get_param('~nvpmodel_modes', None))
        default_ledger = os.path.join(rospkg.get_ros_home(), 'pecc_ledger.jsonl')
        self.ledger_path = str(rospy.get_param('~ledger_path', default_ledger))
        self.control_rate_hz = check_positive(rospy.get_param('~control_rate_hz', 5.0), '~control_rate_hz')
        self.status_rate_hz = check_positive(rospy.get_param('~status_rate_hz', 2.0), '~status_rate_hz')
        self.diagnostic_period_s = check_positive(rospy.get_param('~diagnostic_period', 1.0), '~diagnostic_period')
        self._last_diagnostics_s = None  # type: Optional[float]
        self.max_power_w = check_positive(rospy.get_param('~max_power_w', 2000.0), '~max_power_w')
        # The rails' publishers connect a moment after this node subscribes: a rail never heard from is
        # flagged stale only after stale_after_s + this (and then charged from the start of metering).
        self.rail_first_sample_grace_s = check_non_negative(
            rospy.get_param('~rail_first_sample_grace_s', 5.0), '~rail_first_sample_grace_s')
        self.shutdown_timeout_s = check_positive(rospy.get_param('~shutdown_timeout_s', 5.0), '~shutdown_timeout_s')
        self.solver = check_choice(rospy.get_param('~solver', 'exact'), SOLVERS, '~solver')
        self.s_max_ceiling_mps = check_non_negative(rospy.get_param('~s_max_ceiling_mps', 0.0), '~s_max_ceiling_mps')
        self.speed_limit_topic = str(rospy.get_param('~speed_limit_topic', '/latency_monitor/speed_cap_mps'))
        cal_margin = rospy.get_param('~cal_margin', 0.0)
        if not isinstance(cal_margin, (int, float)) or isinstance(cal_margin, bool) or not 0.0 <= cal_margin < 1.0:
            raise ConfigError('~cal_margin: a fraction of the budget in [0, 1), got %r' % (cal_margin,))
        self.cal_margin = float(cal_margin)

    def _read_profile_parameters(self):
        """~profile (a CSV) or ~models_dir (the table is built at start), exactly one of them."""
        self.profile_path = str(rospy.get_param('~profile', ''))
        self.models_dir = str(rospy.get_param('~models_dir', ''))
        if bool(self.profile_path) == bool(self.models_dir):
            raise ConfigError('~profile: the path of the profile CSV (f_hz,s_max,power_w,rd_m) is required, or '
                              'instead ~models_dir: the directory train_models saved the models in (one of the '
                              'two, got %r and %r)' % (self.profile_path, self.models_dir))
        self.table_f_hz = parse_table_f_hz(rospy.get_param('~table_f_hz', None))
        self.table_speeds_mps = [check_positive(rospy.get_param(name, default), name)
                                 for name, default in TABLE_SPEED_PARAMS]

    def _load_profile(self):
        # type: () -> Profile
        profile = self._profile_from_models() if self.models_dir else Profile.from_csv(self.profile_path)
        if not self.s_max_ceiling_mps:
            return profile
        try:
            restricted = profile.restricted(self.s_max_ceiling_mps)
        except ProfileError as error:
            raise ConfigError('~s_max_ceiling_mps %g m/s leaves no pair of the profile: %s'
                              % (self.s_max_ceiling_mps, error))
        rospy.loginfo('~s_max_ceiling_mps: speeds above %.3f m/s left out of the profile (%d of %d pairs kept)',
                      self.s_max_ceiling_mps, restricted.pair_count, profile.pair_count)
        return restricted

    def _profile_from_models(self):
        # type: () -> Profile
        """The table over ~table_f_hz (default: the robot's cpufreq frequencies within the models' profiled
        range) x ~table_s_min_mps..~table_s_max_mps, built with numpy from the models in ~models_dir."""
        s_min_mps, s_max_mps, s_step_mps = self.table_speeds_mps
        try:
            profile = profile_from_models(self.models_dir, self.table_f_hz, cpufreq_root=self.cpufreq_root,
                                          s_min_mps=s_min_mps, s_max_mps=s_max_mps, s_step_mps=s_step_mps,
                                          tool='pecc_node', speed_options=[name for name, _ in TABLE_SPEED_PARAMS],
                                          f_advice='set ~table_f_hz (or ~cpufreq_root)')
        except (ModelError, TableError) as error:
            raise ConfigError('~models_dir: %s' % error)
        rospy.loginfo('~models_dir: table built from %s: %d frequencies %.4g..%.4g GHz x %d speeds %g..%g m/s',
                      self.models_dir, profile.f_hz.size, profile.f_hz[0] / 1e9, profile.f_hz[-1] / 1e9,
                      profile.s_max_mps.size, profile.s_max_mps[0], profile.s_max_mps[-1])
        return profile

    def _make_frequency_actuator(self):
        # type: () -> FrequencyActuator
        try:
            backend = make_frequency_backend(self.frequency_backend, self.cpufreq_root, self.cpufreq_method,
                                             self.nvpmodel_conf, self.nvpmodel_command, self.nvpmodel_modes)
        except FrequencyBackendError as error:
            return FrequencyActuator(None, self.frequency_backend, unavailable_reason=str(error))
        return FrequencyActuator(backend, self.frequency_backend)

    def _subscribe(self):
        for rail in self.rails:
            message_class, read = _rail_reader(rail.msg_type)
            rospy.Subscriber(rail.topic, message_class, self._on_rail, callback_args=(rail.name, read),
                             queue_size=100)
        rospy.Subscriber(self.plan_topic, Path, self._on_plan, queue_size=2)
        rospy.Subscriber(self.move_base_ns + '/status', GoalStatusArray, self._on_goal_status, queue_size=10)
        rospy.Subscriber(self.move_base_ns + '/result', MoveBaseActionResult, self._on_goal_result, queue_size=10)
        rospy.Subscriber(self.move_base_ns + '/goal', MoveBaseActionGoal, self._on_goal, queue_size=10)
        rospy.Subscriber('~budget', Float64, self._on_budget, queue_size=10)
        if self.speed_limit_topic:
            rospy.Subscriber(self.speed_limit_topic, Float64, self._on_speed_limit, queue_size=1)
        rospy.Service('~set_budget', SetBudget, self._on_set_budget)

    def start(self):
        """Start the actuators and the timers; leave the robot as found at shutdown."""
        rospy.on_shutdown(self.shutdown)
        self.frequency.start()
        self.speed.start()
        # reset=True: a clock that jumps back (sim time, a bag looping) restarts the timer, not kills it.
        self._timers = [
            rospy.Timer(rospy.Duration(1.0 / self.control_rate_hz), self._guarded(self._control_tick), reset=True),
            rospy.Timer(rospy.Duration(1.0 / self.status_rate_hz), self._guarded(self._status_tick), reset=True),
        ]
        self.publish_status()

    # ------------------------------------------------------------------ sensors
    def _on_rail(self, msg, args):
        # deque.append is atomic: no lock taken here, unless the queue has grown (no tick for a while).
        self._rail_inbox.append((args, ros_now_s(), msg))
        if len(self._rail_inbox) >= RAIL_DRAIN_AT:
            with self._lock:
                self._drain_rails()

    def _drain_rails(self):
        """Integrate the queued rail samples in arrival order (call with the lock held)."""
        inbox = self._rail_inbox
        while inbox:
            (name, read), received_s, msg = inbox.popleft()
            try:
                stamp_s, power_w = read(msg)
            except (TypeError, ValueError):
                stamp_s, power_w = None, float('nan')
            if stamp_s is None:
                stamp_s = received_s
            if not self.controller.on_rail_sample(name, stamp_s, power_w):
                rospy.logwarn_throttle(LOG_THROTTLE_S, 'rail %s: sample %r W at %.3f s dropped (not a finite power '
                                       'in [0, %g] W, or older than the last one); see /diagnostics for the counts'
                                       % (name, power_w, stamp_s, self.max_power_w))

    def _on_plan(self, msg):
        key = _plan_key(msg)
        if key is not None and key == self._last_plan_key and self.controller.plan.has_plan:
            return  # the second copy NavfnROS publishes: nothing new (unless a task end cleared the plan)
        self._last_plan_key = key
        points = [(pose.pose.position.x, pose.pose.position.y) for pose in msg.poses]
        if not points:
            rospy.logwarn_throttle(LOG_THROTTLE_S, '%s: empty plan ignored, the current pair is held' % self.plan_topic)
            return
        frame = msg.header.frame_id.lstrip('/')
        if frame and frame != self.global_frame.lstrip('/'):
            rospy.logwarn_throttle(LOG_THROTTLE_S, '%s: plan in frame %s, not ~global_frame %s (used as is)'
                                   % (self.plan_topic, frame, self.global_frame))
        with self._lock:
            self._last_plan = (ros_now_s(), points)
            self.controller.on_plan(points)

    def _on_speed_limit(self, msg):
        """The RD guard's cap: finite and positive = engaged, +inf = released; anything else is dropped."""
        value = float(msg.data)
        if math.isnan(value) or value <= 0.0:
            self.speed_limits_dropped += 1
            rospy.logwarn_throttle(LOG_THROTTLE_S, '%s: speed limit %r dropped (a positive speed [m/s], or +inf '
                                   'to release)' % (self.speed_limit_topic, value))
            return
        limit_mps = value if math.isfinite(value) else None
        with self._lock:
            before_mps, self._speed_limit_mps = self._speed_limit_mps, limit_mps
            self._forward_speed_limit()
            chosen = self.controller.applied.s_max_mps if self.controller.applied is not None else None
        if before_mps is None and limit_mps is not None:
            rospy.logwarn('RD guard engaged (%s): DWA cap limited to %.3f m/s at once (PECC chose %s)'
                          % (self.speed_limit_topic, limit_mps, 'no cap' if chosen is None else '%.3f m/s' % chosen))
        elif before_mps is not None and limit_mps is None:
            rospy.loginfo('RD guard released (%s): DWA cap back to PECC\'s %s' % (
                self.speed_limit_topic, 'values found at start' if chosen is None else '%.3f m/s' % chosen))
        elif limit_mps is not None and limit_mps != before_mps:
            rospy.logdebug('RD guard limit now %.3f m/s (was %.3f)' % (limit_mps, before_mps))
        self.publish_status()

    def _forward_speed_limit(self):
        # Mode off touches nothing, the guard's limit included.
        engaged = self._speed_limit_mps is not None and self.controller.settings.mode != 'off'
        self.speed.set_limit(self._speed_limit_mps if engaged else None)

    # ------------------------------------------------------------------ tasks and budgets
    def _on_goal(self, msg):
        with self._lock:
            if len(self._goal_seen_s) >= REMEMBERED_GOALS:
                self._goal_seen_s.pop(min(self._goal_seen_s, key=self._goal_seen_s.get))
            # The goal's own stamp (when it was sent) when it has one: the plan topic's callback may run
            # before this one, so the receive time alone could come after the plan's.
            stamp_s = msg.goal_id.stamp.to_sec()
            received_s = rospy.get_time()
            self._goal_seen_s[msg.goal_id.id] = min(received_s, stamp_s) if stamp_s > 0 else received_s
        rospy.loginfo('goal %s sent to move_base: (%.2f, %.2f) in %s', msg.goal_id.id,
                      msg.goal.target_pose.pose.position.x, msg.goal.target_pose.pose.position.y,
                      msg.goal.target_pose.header.frame_id)

    def _on_goal_status(self, msg):
        statuses = [(s.goal_id.id, s.goal_id.stamp.to_sec(), s.status) for s in msg.status_list]
        with self._lock:
            self._handle_task_events(self.tracker.on_status(statuses))

    def _on_goal_result(self, msg):
        with self._lock:
            events = self.tracker.on_result(msg.status.goal_id.id, msg.status.status)
            if not events and msg.status.status < len(STATUS_NAMES):
                rospy.logdebug('result %s for goal %s (not the task in progress)',
                               STATUS_NAMES[msg.status.status], msg.status.goal_id.id)
            self._handle_task_events(events)

    def _handle_task_events(self, events):
        if not events:
            return
        self._drain_rails()  # the energy at the task boundary counts every sample received before it
        now_s = rospy.get_time()
        for event in events:
            if event.kind == START:
                self.controller.start_task(event.goal_id, now_s)
                self._adopt_early_plan(event)
            elif event.kind == END:
                self.controller.end_task(now_s, event.outcome)
                if self.restore_at_task_end:
                    self._restore_actuators()
        self.publish_status()

    def _adopt_early_plan(self, event):
        """The plan of a new goal can arrive before its task starts here (the status array that says
        ACTIVE may come later), and ending the task it preempted clears the plan: give the new task the
        last plan when it was received after the goal was sent."""
        if self.controller.plan.has_plan or self._last_plan is None:
            return
        known = [s for s in (self._goal_seen_s.get(event.goal_id), event.stamp_s) if s]
        sent_s = min(known) if known else None
        received_s, points = self._last_plan
        if sent_s is not None and received_s >= sent_s:
            self.controller.on_plan(points)
            rospy.logdebug('task %s: its plan arrived before the task started (%.3f s after the goal)',
                           event.goal_id, received_s - sent_s)

    def _on_budget(self, msg):
        with self._lock:
            accepted = self.controller.set_budget(msg.data, rospy.get_time())
        if accepted:
            rospy.loginfo('budget %.1f J for %s', msg.data, self._budget_target())

    def _on_set_budget(self, request):
        with self._lock:
            accepted = self.controller.set_budget(request.budget_j, rospy.get_time())
            target = self._budget_target()
        if not accepted:
            return SetBudgetResponse(False, 'budget %r J refused: it must be a finite positive number of joules'
                                     % request.budget_j)
        self.publish_status()
        return SetBudgetResponse(True, 'budget %.1f J set for %s' % (request.budget_j, target))

    def _budget_target(self):
        task = self.controller.task
        return 'task %s' % task.task_id if task is not None else 'the next task'

    # ------------------------------------------------------------------ tunables
    def _on_reconfigure(self, config, level):
        with self._lock:
            try:
                settings = settings_from_config(config, solver=self.solver, cal_margin=self.cal_margin)
            except ValueError as error:
                if not self._configured:  # a bad initial value (the launch YAML): refuse to start
                    raise ConfigError('~mode: %s' % error)
                rospy.logerr('dynamic_reconfigure: %s; mode stays %s', error, self.controller.settings.mode)
                config['mode'] = self.controller.settings.mode
                return config
            leaving_control = settings.mode == 'off' and self.controller.settings.mode != 'off'
            self.controller.update_settings(settings, rospy.get_time())
            self.controller.set_default_budget(float(config['budget']))
            self.controller.set_stale_after(float(config['stale_after_s']))
            self.restore_at_task_end = bool(config['restore_at_task_end'])
            self._forward_speed_limit()
            if leaving_control:
                # off touches nothing: what PECC changed goes back to what it found.
                self._restore_actuators()
        return config

    # ------------------------------------------------------------------ control
    def _guarded(self, tick):
        """A timer callback that survives an exception: rospy.Timer's thread would die of it and the
        control loop stop for good. The error is logged (throttled) and counted in /diagnostics."""
        def callback(event):
            try:
                tick()
            except Exception as error:
                self.loop_errors += 1
                self.last_loop_error = '%s: %s' % (type(error).__name__, error)
                rospy.logerr_throttle(LOG_THROTTLE_S, '%s failed (%d so far): %s\n%s' % (
                    tick.__name__, self.loop_errors, self.last_loop_error, traceback.format_exc()))
        return callback

    def _control_tick(self):
        pose = self.pose.current(ros_now_s())
        with self._lock:
            self._drain_rails()
            now_s = rospy.get_time()
            if pose is not None:
                self.controller.on_pose(pose[0], pose[1])
            else:
                self.controller.on_pose_lost()  # none yet, or too old: d_r unknown, the pair is held
            decision = self.controller.tick(now_s)
            if decision is not None:
                self._actuate(decision)
            self.controller.report_actuator_error(self.speed.failing or self.frequency.failed)
        if decision is not None:
            self.publish_status()

    def _actuate(self, decision):
        task_id = self.controller.task.task_id if self.controller.task is not None else ''
        rospy.loginfo('task %s: %r', task_id, decision)
        self.speed.request_cap(decision.s_max_mps)
        self.frequency.request(decision.f_hz)
        self.controller.mark_applied(decision)
        self._publish_chosen_cap(decision.s_max_mps)

    def _restore_actuators(self):
        self.speed.request_restore()
        self.frequency.request_restore()
        self.controller.mark_applied(None)
        self._publish_chosen_cap(None)

    def _publish_chosen_cap(self, cap_mps):
        # type: (Optional[float]) -> None
        """~chosen_speed_cap_mps on change: PECC's cap before the guard; NaN when PECC sets none."""
        if cap_mps != self._chosen_cap_mps:
            self._chosen_cap_mps = cap_mps
            self.chosen_cap_pub.publish(Float64(math.nan if cap_mps is None else cap_mps))

    # ------------------------------------------------------------------ outputs
    def _status_tick(self):
        self.publish_status()
        # Not Updater.update(): it asks the parameter server for ~diagnostic_period at every call when
        # the parameter is not set (most of this node's idle cost), and stalls after a clock jump back.
        now_s = rospy.get_time()
        elapsed_s = None if self._last_diagnostics_s is None else now_s - self._last_diagnostics_s
        # Half a tick of slack, so that a 1 s period on 2 Hz ticks is 1 s, not 1.5 s.
        if elapsed_s is None or elapsed_s < 0.0 or elapsed_s >= self.diagnostic_period_s - 0.5 / self.status_rate_hz:
            self._last_diagnostics_s = now_s
            self.diagnostics.force_update()

    def publish_status(self):
        with self._lock:
            self._drain_rails()
            status = self.controller.status(rospy.get_time())
            limit_mps = self._speed_limit_mps
            status['rd_guard_active'] = limit_mps is not None and status['mode'] != 'off'
            status['speed_limit_mps'] = math.inf if limit_mps is None else limit_mps
        msg = PeccStatus()
        msg.header.stamp = rospy.Time.now()
        for name, slot_type in zip(msg.__slots__, msg._slot_types):
            if name not in status:
                continue
            value = status[name]
            if slot_type == 'float64':
                value = float(value)
            elif slot_type == 'bool':
                value = bool(value)
            elif slot_type == 'string':
                value = str(value)
            setattr(msg, name, value)
        self.status_pub.publish(msg)

    def _make_diagnostics(self):
        updater = Updater()
        updater.setHardwareID('pecc')
        updater.add('Power rails', self._diagnose_rails)
        updater.add('Plan and pose', self._diagnose_inputs)
        updater.add('Speed actuator (DWA)', self._diagnose_speed)
        updater.add('Frequency actuator', self._diagnose_frequency)
        updater.add('Energy budget', self._diagnose_budget)
        updater.add('Control loop', self._diagnose_loop)
        return updater

    def _diagnose_loop(self, stat):
        with self._lock:
            mode = self.controller.settings.mode
            finished = self.controller.finished_tasks
        if self.loop_errors:
            stat.summary(ERROR, '%d exception(s) in the loops, last: %s' % (self.loop_errors, self.last_loop_error))
        else:
            stat.summary(OK, 'mode %s' % mode)
        stat.add('mode', mode)
        stat.add('tasks finished', finished)
        stat.add('loop exceptions', self.loop_errors)
        return stat

    def _diagnose_rails(self, stat):
        with self._lock:
            self._drain_rails()
            meter = self.controller.meter
            stale, never = meter.stale_rails(), meter.never_seen_rails()
            counters = meter.counters()
            powers = {name: state.last_power_w for name, state in meter.rails.items()}
            total_w = self.controller.status(rospy.get_time())['power_w']
        if stale:
            # A rail never heard from for stale_after_s is stale too (estimated, flagged): say which.
            named = ['%s (nothing received since start)' % name if name in never else name for name in stale]
            stat.summary(WARN, 'stale, power estimated from the profile: %s' % ', '.join(named))
        elif never:
            stat.summary(WARN, 'no data yet from: %s' % ', '.join(never))
        else:
            stat.summary(OK, '%d rail(s) fresh, %.2f W' % (len(powers), total_w))
        stat.add('total power [W]', '%.3f' % total_w)
        for name in sorted(counters):
            counts = counters[name]
            stat.add('%s power [W]' % name, '%.3f' % powers[name])
            stat.add('%s samples' % name, counts['samples'])
            stat.add('%s dropped invalid' % name, counts['dropped_invalid'])
            stat.add('%s dropped out of order' % name, counts['dropped_out_of_order'])
            stat.add('%s stale periods' % name, counts['stale_periods'])
        return stat

    def _diagnose_inputs(self, stat):
        with self._lock:
            has_plan = self.controller.plan.has_plan
            pose = self.controller.last_pose
            remaining_m = self.controller.remaining_distance_m
            task_active = self.controller.task_active
        lost = self.pose.lost
        no_pose = 'no pose'
        if lost is not None:
            no_pose = 'pose lost (the newest, from %s, is %.1f s old; ~pose_timeout_s %.1f s)' % (
                lost[1], lost[0], self.pose_timeout_s)
        missing = [what for what, ok in (('no plan', has_plan), (no_pose, pose is not None)) if not ok]
        if task_active and missing:
            stat.summary(WARN, '%s: holding the current pair' % ' and '.join(missing))
        else:
            stat.summary(OK, 'd_r %s' % ('unknown' if remaining_m is None else '%.2f m' % remaining_m))
        stat.add('plan topic', self.plan_topic)
        stat.add('pose source', self.pose.in_use or 'none yet (%s)' % self.pose_source)
        stat.add('pose timeout [s]', '%.3f' % self.pose_timeout_s)
        if lost is not None:
            stat.add('pose age [s]', '%.3f' % lost[0])
        if self.pose.tf_error:
            stat.add('tf', self.pose.tf_error)
        stat.add('remaining distance [m]', 'unknown' if remaining_m is None else '%.3f' % remaining_m)
        return stat

    def _diagnose_speed(self, stat):
        state = self.speed.state()
        if state['error']:
            stat.summary(ERROR, '%s unreachable, retrying: %s' % (state['server'], state['error']))
        elif state['limit_mps'] is not None:
            chosen = state['requested_cap_mps']
            stat.summary(WARN, 'RD guard engaged: cap limited to %.3f m/s (PECC chose %s)' % (
                state['limit_mps'], 'no cap' if chosen is None else '%.3f m/s' % chosen))
        elif state['overridden']:
            stat.summary(WARN, 'cap changed behind PECC\'s back: %s (%d times so far); not fought, it stays until '
                         'PECC writes the cap again' % (state['last_override'], state['overrides']))
        elif state['applied_cap_mps'] is not None:
            stat.summary(OK, 'cap %.3f m/s on %s' % (state['applied_cap_mps'], state['server']))
        elif not state['connected']:
            stat.summary(WARN, 'connecting to %s' % state['server'])
        else:
            stat.summary(OK, 'connected to %s, values found at start in force' % state['server'])
        for key in ('connected', 'requested_cap_mps', 'applied_cap_mps', 'writes', 'overrides'):
            stat.add(key, state[key])
        limit_mps = self._speed_limit_mps
        stat.add('rd guard limit [m/s]', 'released' if limit_mps is None else '%.3f' % limit_mps)
        stat.add('rd guard limits dropped', self.speed_limits_dropped)
        for key, value in sorted((state['server_values'] or {}).items()):
            stat.add('server %s' % key, '%.3f' % value)
        return stat

    def _diagnose_frequency(self, stat):
        state = self.frequency.state()
        if state['error']:
            stat.summary(ERROR, '%s (speed-only control)' % state['error'])
        elif state['backend'] == 'none':
            stat.summary(OK, 'backend none: frequencies are decided and published only')
        elif state['applied_f_hz'] is not None:
            stat.summary(OK, '%.4g GHz applied (%s)' % (state['applied_f_hz'] / 1e9, state['backend']))
        else:
            stat.summary(OK, 'settings found at start in force (%s)' % state['backend'])
        for key in ('backend', 'requested_f_hz', 'applied_f_hz', 'writes', 'restores'):
            stat.add(key, state[key])
        return stat

    def _diagnose_budget(self, stat):
        with self._lock:
            self._drain_rails()
            status = self.controller.status(rospy.get_time())
        ebu = status['forecast_ebu']
        if not status['task_active']:
            stat.summary(OK, 'no task')
        elif status['budget_insufficient']:
            stat.summary(WARN, 'budget insufficient: the decision needed %.3f J/m of reserve'
                         % status['epsilon_j_per_m'])
        elif math.isfinite(ebu) and ebu > 1.0:
            stat.summary(WARN, 'forecast EBU %.3f: the budget will not hold' % ebu)
        elif status['rd_infeasible']:
            stat.summary(WARN, 'no pair meets rd_des: the smallest-RD pair is used')
        elif math.isfinite(ebu):
            stat.summary(OK, 'on track: forecast EBU %.3f' % ebu)
        else:
            stat.summary(OK, 'forecast not known yet')
        for key in ('task_id', 'budget_j', 'energy_consumed_j', 'remaining_distance_m',
                    'predicted_energy_at_arrival_j', 'forecast_ebu'):
            stat.add(key, status[key])
        return stat

    # ------------------------------------------------------------------ shutdown
    def shutdown(self):
        """Close the task in progress (ledger), restore DWA and the CPU settings found at start."""
        with self._shutdown_lock:
            if self._shut_down:
                return
            self._shut_down = True
        for timer in self._timers:
            timer.shutdown()
        with self._lock:
            self._drain_rails()
            if self.controller.task_active:
                self.controller.end_task(rospy.get_time(), 'shutdown')
        self.publish_status()
        speed_ok = self.speed.shutdown(self.shutdown_timeout_s)
        frequency_ok = self.frequency.shutdown(self.shutdown_timeout_s)
        rospy.loginfo('pecc_node shut down: DWA %s, CPU frequency %s',
                      'restored' if speed_ok else 'NOT restored', 'restored' if frequency_ok else 'NOT restored')


def main():
    rospy.init_node(NODE_NAME)
    route_core_logging()
    try:
        node = PeccNode()
    except (ProfileError, ConfigError) as error:
        rospy.logfatal('pecc_node cannot start: %s', error)
        return 1
    node.start()
    rospy.spin()
    return 0
