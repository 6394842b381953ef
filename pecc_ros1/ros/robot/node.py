"""pecc_node: PECC beside an unmodified move_base (NavfnROS + DWAPlannerROS).

A thin ROS shell around pecc_ros1.controller.TaskController: it feeds the controller from topics (power
rails, the global plan, the robot's pose, move_base's action topics, budgets), applies its decisions to
DWA's speed cap (speed_actuator) and to the CPU frequency (frequency_actuator), and publishes ~status,
/diagnostics and the task ledger. The ROS API is documented in docs/ros_api.md ("pecc_node").

This module is the wiring (subscribers, publishers, timers, services); the private parameters are read
and checked in ros.robot.config, the /diagnostics tasks live in ros.robot.diagnostics, and the DWA link
the speed actuator is given is ros.robot.dwa_client.

The RD guard (latency_monitor) closes the loop from outside: its speed limit, when engaged, caps the DWA
speed at once at min(decided cap, limit). That min() lives in the speed actuator (set_limit), not in
the core: the decision, its predictions and the ledger stay PECC's own, and ~status says the guard is
engaged (rd_guard_active, speed_limit_mps).

Threads: rospy runs every subscriber, service and timer callback in its own thread, so one lock guards
the controller; actuators work in their own threads, so no callback ever waits on DWA or nvpmodel.
"""
import collections
import copy
import math
import os
import threading
import time
import traceback
from typing import Any, Dict, List, Optional, Tuple

import rospkg
import rospy
from actionlib_msgs.msg import GoalStatusArray
from dynamic_reconfigure.server import Server
from move_base_msgs.msg import MoveBaseActionGoal, MoveBaseActionResult
from std_msgs.msg import Float64

from pecc_ros1.actuators.frequency import FrequencyActuator, FrequencyBackendError, make_frequency_backend
from pecc_ros1.actuators.speed import SpeedActuator
from pecc_ros1.actuators.state import StateFile, cpu_section, cpu_snapshot, dwa_section, dwa_values
from pecc_ros1.cfg import PECCConfig
from pecc_ros1.controller import TaskController, format_joules
from pecc_ros1.goal_tracker import END, START, STATUS_NAMES, GoalTracker
from pecc_ros1.hardware import platform
from pecc_ros1.hardware.rail_sets import is_regeneration_rail
from pecc_ros1.ledger import LedgerWriter
from pecc_ros1.ledger_file import set_aside_bad_ledger_lines, set_aside_cut_ledger_line
from pecc_ros1.msg import PeccStatus
from pecc_ros1.param_checks import ConfigError, check_reconfigure, settings_from_config
from pecc_ros1.policy import Settings
from pecc_ros1.power_ratio_store import SECTION as POWER_RATIO_SECTION
from pecc_ros1.power_ratio_store import PowerRatioStore
from pecc_ros1.profile import ProfileError, profile_rails, rails_mismatch
from pecc_ros1.ros.robot.battery_source import BatterySource
from pecc_ros1.ros.robot.config import load_profile, read_config
from pecc_ros1.ros.robot.diagnostics import PeccDiagnostics
from pecc_ros1.ros.robot.dwa_client import DynamicReconfigureSpeedClient
from pecc_ros1.ros.robot.estimate_service import EstimateService
from pecc_ros1.ros.robot.markers import PlanMarkers
from pecc_ros1.ros.robot.plan_topic import decode_plan, plan_key
from pecc_ros1.ros.robot.pose_source import PoseSource
from pecc_ros1.ros.robot.rail_topics import RailMessageError, RailTopic, rail_topics
from pecc_ros1.route import plan_ends_at
from pecc_ros1.ros.rosconsole import route_core_logging
from pecc_ros1.srv import SetBudget, SetBudgetResponse

NODE_NAME = 'pecc'
LOG_THROTTLE_S = 10.0
REMEMBERED_GOALS = 64
LEDGER_CLOSE_S = 2.0  # at shutdown, the ledger's writer gets this long before the fallback file is used
RAIL_DRAIN_AT = 256  # queued rail samples that make a rail callback integrate them itself


def ros_now_s():
    # type: () -> float
    """rospy.get_time() without building a Time object on the wall clock: rail callbacks run some 600
    times a second on a robot, and rospy.get_time() was the dearest part of them."""
    if rospy.rostime.is_wallclock():
        return time.time()
    return rospy.get_rostime().to_sec()


class PeccNode(object):
    """The wiring: subscribers, publishers, timers and services around a TaskController; parameters in
    self.config (ros.robot.config), /diagnostics in self.diagnostics (ros.robot.diagnostics)."""

    def __init__(self):
        self.lock = threading.RLock()
        self._shutdown_lock = threading.Lock()
        self._shut_down = False
        self._timers = []  # type: List[rospy.Timer]
        self._accepted_config = None  # the dynamic_reconfigure configuration in force (None: none yet)
        self.loop_errors = 0
        self.last_loop_error = None  # type: Optional[str]
        self._last_plan = None  # type: Optional[Tuple[float, List[Tuple[float, float]]]]  # (received [s], points)
        self._last_plan_key = None  # type: Optional[tuple]
        # Rail samples wait here, unparsed, until whoever next takes the lock integrates them (every
        # control tick, task event, status and diagnostic does): a rail callback only appends.
        self._rail_inbox = collections.deque()  # type: collections.deque
        self._goal_seen_s = {}  # type: Dict[str, float]  # goal id -> when /move_base/goal showed it
        self._goal_xy = {}  # type: Dict[str, Optional[Tuple[float, float]]]  # goal id -> its position (global frame)
        self.plans_ignored = 0  # plans not for the task in progress (a make_plan query's, the last task's ...)
        self.last_plan_ignored = None  # type: Optional[str]
        self.plan_repeats = 0  # second copies of a planning cycle, skipped
        self.speed_limit_mps = None  # type: Optional[float]  # the RD guard's limit; None: released
        self._chosen_cap_mps = None  # type: Optional[float]  # last published on ~chosen_speed_cap_mps
        self.speed_limits_dropped = 0
        self._last_status_s = None  # type: Optional[float]  # when move_base's status last came [s, ROS time]
        config = self.config = read_config()
        self.profile = load_profile(config)  # ProfileError / ConfigError: the node refuses to start
        self.ledger = self._open_ledger(config.ledger_path) if config.ledger_path else None
        self.controller = TaskController(self.profile, Settings(), [rail.name for rail in config.rails],
                                         ledger=self.ledger, max_power_w=config.max_power_w,
                                         first_sample_grace_s=config.rail_first_sample_grace_s,
                                         max_budget_j=config.max_budget_j)
        self.battery = BatterySource(self, config)
        self.restore_at_task_end = False
        self.tracker = GoalTracker()
        self.state = StateFile(config.state_path) if config.state_path else None
        left = self._state_left = self._state_left_by_a_node_that_did_not_finish()
        # The power ratio the last PECC-cal task measured, kept in the state file across restarts.
        self.power_ratios = PowerRatioStore(self.state, self.profile, config.power_ratio_max_age_s,
                                            config.state_path or 'state file')
        restored = self.power_ratios.restore(left)
        if restored is not None:
            self.controller.power_ratio_prior = restored
        self.speed = SpeedActuator(config.speed_server, DynamicReconfigureSpeedClient,
                                   connect_timeout_s=config.speed_timeout_s, retry_max_s=config.speed_retry_max_s,
                                   found=dwa_values(left.get('dwa'), config.speed_server, config.state_path),
                                   before_first_write=self._keep('dwa', lambda values: dwa_section(
                                       config.speed_server, values)))
        self.frequency = self._make_frequency_actuator(cpu_snapshot(left.get('cpu'), config.frequency_backend,
                                                                    config.state_path))
        # The power mode and cores against the profile's (hardware.platform); in /diagnostics too.
        self.platform_warnings = platform.startup_warnings(self.profile.comments, config.cpufreq_root,
                                                           config.nvpmodel_command, config.frequency_backend)
        metered = [rail.name for rail in config.rails if not is_regeneration_rail(rail.name)]  # regen: its own figure
        rails_problem = rails_mismatch(profile_rails(self.profile.comments), metered)
        if rails_problem:  # the profile's power and the metered energy would not cover the same rails
            self.platform_warnings.append('rails: %s (profile %s vs ~rails)' % (rails_problem, self.profile.source))
        for warning in self.platform_warnings:
            rospy.logwarn('pecc_node: %s' % warning)
        self.status_pub = rospy.Publisher('~status', PeccStatus, queue_size=1, latch=True)
        self.markers = PlanMarkers(self)
        # The cap PECC chose (before the guard), so the guard can release once it is safe at that speed.
        self.chosen_cap_pub = rospy.Publisher('~chosen_speed_cap_mps', Float64, queue_size=1, latch=True)
        self.chosen_cap_pub.publish(Float64(math.nan))
        # The server calls _on_reconfigure with the initial values (from the YAML loaded at launch).
        self.reconfigure = Server(PECCConfig, self._on_reconfigure)
        self.pose = PoseSource(config.pose_source, config.global_frame, config.base_frame,
                               config.move_base_ns + '/feedback', config.pose_timeout_s)
        self.diagnostics = PeccDiagnostics(self)
        self.diagnostics.updater.add('Battery', self.battery.diagnose)
        self._subscribe()
        self.estimate = EstimateService(self, config.make_plan_service, config.make_plan_timeout_s,
                                        config.estimate_goal_tolerance_m, config.move_base_ns + '/current_goal',
                                        battery_budget=self.battery)
        rospy.loginfo('pecc_node: profile %s (%d pairs), rails %s, speed via %s, frequency via %s, mode %s',
                      self.profile.source, self.profile.pair_count, ', '.join(r.name for r in config.rails),
                      config.speed_server, config.frequency_backend, self.controller.settings.mode)

    # ------------------------------------------------------------------ set-up
    @staticmethod
    def _open_ledger(path):
        # type: (str) -> LedgerWriter
        """What is not a task record is set aside first (a cut last line to .cut, garbage to .bad), so the
        ledger stays readable; then the writer thread."""
        if set_aside_cut_ledger_line(path):
            rospy.logwarn('ledger %s: its last line was cut (the node was killed while writing it?); moved to %s.cut'
                          % (path, path))
        bad = set_aside_bad_ledger_lines(path)
        if bad:
            rospy.logwarn('ledger %s: %d line(s) that are not task records moved to %s.bad' % (path, bad, path))
        return LedgerWriter(path)

    def _state_left_by_a_node_that_did_not_finish(self):
        # type: () -> Dict
        left = self.state.load() if self.state is not None else {}
        actuators = dict((name, section) for name, section in left.items() if name != POWER_RATIO_SECTION)
        if actuators:
            rospy.logwarn('state file %s: a node before this one did not restore what it changed (killed?); '
                          'restoring what it found at its first start: %s', self.config.state_path,
                          ', '.join('%s %s' % (name, section.get('values', section.get('found')))
                                    for name, section in sorted(actuators.items()) if isinstance(section, dict)))
        return left

    def _keep(self, section, make):
        """An actuator's before_first_write: the values it found, into the state file (None without one)."""
        if self.state is None:
            return None
        kind = self.config.frequency_backend

        def keep(found):
            self.state.save(section, make(found) if section == 'dwa' else cpu_section(kind, found))
        return keep

    def _make_frequency_actuator(self, found=None):
        # type: (object) -> FrequencyActuator
        config = self.config
        try:
            backend = make_frequency_backend(config.frequency_backend, config.cpufreq_root, config.cpufreq_method,
                                             config.nvpmodel_conf, config.nvpmodel_command, config.nvpmodel_modes)
        except FrequencyBackendError as error:
            return FrequencyActuator(None, config.frequency_backend, unavailable_reason=str(error))
        return FrequencyActuator(backend, config.frequency_backend, found=found,
                                 before_first_write=self._keep('cpu', None))

    def _subscribe(self):
        config = self.config
        for topic in rail_topics(config.rails):
            rospy.Subscriber(topic.topic, topic.message_class, self._on_rail, callback_args=topic, queue_size=100)
        # Serialized (ros.robot.plan_topic): a planning cycle's repeat copy is told from its header.
        rospy.Subscriber(config.plan_topic, rospy.AnyMsg, self._on_plan, queue_size=2)
        self._status_sub = rospy.Subscriber(config.move_base_ns + '/status', GoalStatusArray, self._on_goal_status,
                                            queue_size=10)
        rospy.Subscriber(config.move_base_ns + '/result', MoveBaseActionResult, self._on_goal_result, queue_size=10)
        rospy.Subscriber(config.move_base_ns + '/goal', MoveBaseActionGoal, self._on_goal, queue_size=10)
        rospy.Subscriber('~budget', Float64, self._on_budget, queue_size=10)
        if config.speed_limit_topic:
            rospy.Subscriber(config.speed_limit_topic, Float64, self._on_speed_limit, queue_size=1)
        rospy.Service('~set_budget', SetBudget, self._on_set_budget)

    def start(self):
        """Start the actuators and the timers; leave the robot as found at shutdown."""
        rospy.on_shutdown(self.shutdown)
        self.frequency.start()
        self.speed.start()
        # reset=True: a clock that jumps back (sim time, a bag looping) restarts the timer, not kills it.
        self._timers = [
            rospy.Timer(rospy.Duration(1.0 / rate_hz), self._guarded(tick), reset=True)
            for rate_hz, tick in ((self.config.control_rate_hz, self._control_tick),
                                  (self.config.status_rate_hz, self._status_tick))]
        self.publish_status()

    # ------------------------------------------------------------------ sensors
    def _on_rail(self, msg, topic):
        # type: (Any, RailTopic) -> None
        # deque.append is atomic: no lock taken here, unless the queue has grown (no tick for a while).
        self._rail_inbox.append((topic, ros_now_s(), msg))
        if len(self._rail_inbox) >= RAIL_DRAIN_AT:
            with self.lock:
                self.drain_rails()

    def drain_rails(self):
        """Integrate the queued rail messages' samples in arrival order (call with the lock held)."""
        inbox = self._rail_inbox
        while inbox:
            topic, received_s, msg = inbox.popleft()
            try:
                samples = topic.read(msg)
            except RailMessageError as error:
                rospy.logwarn_throttle(LOG_THROTTLE_S, str(error))
                samples = topic.invalid()
            for name, stamp_s, power_w in samples:
                self._add_rail_sample(name, received_s if stamp_s is None else stamp_s, power_w, received_s)

    def _add_rail_sample(self, name, stamp_s, power_w, received_s):
        # type: (str, float, float, float) -> None
        if not self.controller.on_rail_sample(name, stamp_s, power_w, received_s):
            rospy.logwarn_throttle(LOG_THROTTLE_S, 'rail %s: sample %r W stamped %.3f s (received %.3f s) dropped '
                                   '(not a finite power in [0, %g] W, stamped before the rail\'s last sample, or '
                                   'ahead of the clock); see /diagnostics for the counts'
                                   % (name, power_w, stamp_s, received_s, self.config.max_power_w))

    def _on_plan(self, raw):
        # type: (rospy.AnyMsg) -> None
        key = plan_key(raw._buff)
        if key is not None and key == self._last_plan_key:
            self.plan_repeats += 1
            return  # the second copy of a planning cycle: nothing new, and never deserialized
        try:
            frame, points = decode_plan(raw)
        except ValueError as error:
            rospy.logwarn_throttle(LOG_THROTTLE_S, '%s: %s' % (self.config.plan_topic, error))
            return
        self._last_plan_key = key
        if not points:
            rospy.logwarn_throttle(LOG_THROTTLE_S, '%s: empty plan ignored, the current pair is held'
                                   % self.config.plan_topic)
            return
        frame = frame.lstrip('/')
        if frame and frame != self.config.global_frame.lstrip('/'):
            rospy.logwarn_throttle(LOG_THROTTLE_S, '%s: plan in frame %s, not ~global_frame %s (used as is)'
                                   % (self.config.plan_topic, frame, self.config.global_frame))
        with self.lock:
            self._last_plan = (ros_now_s(), points)
            if self.controller.task_active:  # between tasks it waits for its task (_adopt_early_plan)
                self._use_plan_if_for_task(points)

    def _task_goal_xy(self):
        # type: () -> Optional[Tuple[float, float]]
        """The task in progress's goal; None when none runs, its goal message has not come yet (/status and
        /goal come on connections of their own), or it is in another frame."""
        goal_id = self.tracker.active_goal_id
        return None if goal_id is None else self._goal_xy.get(goal_id)

    def _use_plan_if_for_task(self, points):
        # type: (List[Tuple[float, float]]) -> bool
        """Give the controller a plan that ends at the task's goal (any, when the goal is not known);
        count and log the others (a make_plan query's, the last task's). Call with the lock held."""
        goal_xy = self._task_goal_xy()
        if goal_xy is not None and not plan_ends_at(points[-1], goal_xy, self.config.plan_goal_tolerance_m):
            self._ignore_plan('it ends at (%.2f, %.2f), not at the goal (%.2f, %.2f)' % (
                points[-1][0], points[-1][1], goal_xy[0], goal_xy[1]))
            return False
        self._last_plan = None
        self.controller.on_plan(points)
        self.markers.on_plan(points)
        return True

    def _ignore_plan(self, why):
        # type: (str) -> None
        self.plans_ignored += 1
        task = self.controller.task
        self.last_plan_ignored = 'for task %s: %s' % (task.task_id if task is not None else '?', why)
        rospy.logwarn_throttle(LOG_THROTTLE_S, '%s: a plan not for the task in progress ignored (%d so far): %s'
                               % (self.config.plan_topic, self.plans_ignored, self.last_plan_ignored))

    def _on_speed_limit(self, msg):
        """The RD guard's cap: finite and positive = engaged, +inf = released; anything else is dropped."""
        value = float(msg.data)
        if math.isnan(value) or value <= 0.0:
            self.speed_limits_dropped += 1
            rospy.logwarn_throttle(LOG_THROTTLE_S, '%s: speed limit %r dropped (a positive speed [m/s], or +inf '
                                   'to release)' % (self.config.speed_limit_topic, value))
            return
        limit_mps = value if math.isfinite(value) else None
        with self.lock:
            before_mps, self.speed_limit_mps = self.speed_limit_mps, limit_mps
            self._forward_speed_limit()
            chosen = self.controller.applied.s_max_mps if self.controller.applied is not None else None
        topic = self.config.speed_limit_topic
        if before_mps is None and limit_mps is not None:
            rospy.logwarn('RD guard engaged (%s): DWA cap limited to %.3f m/s at once (PECC chose %s)'
                          % (topic, limit_mps, 'no cap' if chosen is None else '%.3f m/s' % chosen))
        elif before_mps is not None and limit_mps is None:
            rospy.loginfo('RD guard released (%s): DWA cap back to PECC\'s %s' % (
                topic, 'values found at start' if chosen is None else '%.3f m/s' % chosen))
        elif limit_mps is not None and limit_mps != before_mps:
            rospy.logdebug('RD guard limit now %.3f m/s (was %.3f)' % (limit_mps, before_mps))
        self.publish_status()

    def _forward_speed_limit(self):
        # Mode off touches nothing, the guard's limit included.
        engaged = self.speed_limit_mps is not None and self.controller.settings.mode != 'off'
        self.speed.set_limit(self.speed_limit_mps if engaged else None)

    # ------------------------------------------------------------------ tasks and budgets
    def _on_goal(self, msg):
        with self.lock:
            if len(self._goal_seen_s) >= REMEMBERED_GOALS:
                self._goal_seen_s.pop(min(self._goal_seen_s, key=self._goal_seen_s.get))
            # The goal's own stamp (when it was sent) when it has one: the plan topic's callback may run
            # before this one, so the receive time alone could come after the plan's.
            stamp_s = msg.goal_id.stamp.to_sec()
            received_s = rospy.get_time()
            self._goal_seen_s[msg.goal_id.id] = min(received_s, stamp_s) if stamp_s > 0 else received_s
            for goal_id in [g for g in self._goal_xy if g not in self._goal_seen_s]:
                del self._goal_xy[goal_id]
            self._goal_xy[msg.goal_id.id] = self._goal_in_global_frame(msg.goal.target_pose)
        rospy.loginfo('goal %s sent to move_base: (%.2f, %.2f) in %s', msg.goal_id.id,
                      msg.goal.target_pose.pose.position.x, msg.goal.target_pose.pose.position.y,
                      msg.goal.target_pose.header.frame_id)

    def _goal_in_global_frame(self, pose):
        # type: (Any) -> Optional[Tuple[float, float]]
        """The goal's (x, y) when it is given in ~global_frame (the plans' frame); None: not comparable."""
        frame = pose.header.frame_id.lstrip('/')
        if frame and frame != self.config.global_frame.lstrip('/'):
            return None
        return (pose.pose.position.x, pose.pose.position.y)

    def _on_goal_status(self, msg):
        statuses = [(s.goal_id.id, s.goal_id.stamp.to_sec(), s.status) for s in msg.status_list]
        with self.lock:
            self._last_status_s = rospy.get_time()
            self._handle_task_events(self.tracker.on_status(statuses))

    def _check_move_base(self, now_s):
        # type: (float) -> None
        """During a task, move_base gone (its status silent for ~move_base_timeout_s, or no publisher of it
        left) ends the task as lost (call with the lock held)."""
        if self.tracker.active_goal_id is None:
            return
        last_s = self._last_status_s
        if last_s is None or now_s < last_s:
            self._last_status_s = now_s  # a clock gone back: count the silence from now
            return
        silent_s = now_s - last_s
        if self._status_sub.get_num_connections() > 0 and silent_s <= self.config.move_base_timeout_s:
            return
        why = ('no publisher of %s left' % self._status_sub.name if self._status_sub.get_num_connections() == 0
               else '%s silent for %.1f s' % (self._status_sub.name, silent_s))
        rospy.logwarn('move_base gone (%s): task %s closed as lost%s', why, self.tracker.active_goal_id,
                      '; DWA and the CPU restored' if self.restore_at_task_end else '')
        self._handle_task_events(self.tracker.on_server_gone())

    def _on_goal_result(self, msg):
        with self.lock:
            events = self.tracker.on_result(msg.status.goal_id.id, msg.status.status)
            if not events and msg.status.status < len(STATUS_NAMES):
                rospy.logdebug('result %s for goal %s (not the task in progress)',
                               STATUS_NAMES[msg.status.status], msg.status.goal_id.id)
            self._handle_task_events(events)

    def _handle_task_events(self, events):
        if not events:
            return
        self.drain_rails()  # the energy at the task boundary counts every sample received before it
        now_s = rospy.get_time()
        for event in events:
            if event.kind == START:
                self.controller.start_task(event.goal_id, now_s, self.battery.task_budget_j(now_s))
                self._adopt_early_plan(event)
            elif event.kind == END:
                self.controller.end_task(now_s, event.outcome)
                self._keep_power_ratio()
                if self.restore_at_task_end:
                    self._restore_actuators()
        self.publish_status()

    def _keep_power_ratio(self):
        """A ratio the task just measured, into the state file (a restarted node starts from it)."""
        self.power_ratios.save_if_new(self.controller.power_ratio_prior, self.controller.power_ratios_measured)

    def _adopt_early_plan(self, event):
        """The plan of a new goal can arrive before its task starts here (the status array that says
        ACTIVE may come later), and ending the task it preempted clears the plan: give the new task the
        last plan not used yet when it was received after the goal was sent and ends at its goal."""
        if self.controller.plan.has_plan or self._last_plan is None:
            return
        known = [s for s in (self._goal_seen_s.get(event.goal_id), event.stamp_s) if s]
        sent_s = min(known) if known else None
        received_s, points = self._last_plan
        self._last_plan = None  # offered to one task start only
        if sent_s is None or received_s < sent_s:
            self._ignore_plan('received before the goal was sent')
        elif self._use_plan_if_for_task(points):
            rospy.logdebug('task %s: its plan arrived before the task started (%.3f s after the goal)',
                           event.goal_id, received_s - sent_s)

    def _on_budget(self, msg):
        self._take_budget(msg.data)

    def _on_set_budget(self, request):
        accepted, message = self._take_budget(request.budget_j)
        if accepted:
            self.publish_status()
        return SetBudgetResponse(accepted, message)

    def _take_budget(self, budget_j):
        # type: (float) -> Tuple[bool, str]
        """A budget from ~budget or ~set_budget: (taken, what was done), said in one line: refused (an
        error, by the controller), taken, or taken but too small to pay for anything (a warning)."""
        with self.lock:
            refusal = self.controller.budget_refusal(budget_j)
            accepted = self.controller.set_budget(budget_j, rospy.get_time())
            target = self._budget_target()
            too_small = self.controller.budget_too_small(budget_j) if accepted else None
        if not accepted:
            return False, 'budget %r J refused: %s' % (budget_j, refusal)
        message = 'budget %s J for %s' % (format_joules(budget_j), target)
        if too_small is None:
            rospy.loginfo(message)
            return True, message
        message += ': %s; flagged budget_insufficient' % too_small
        rospy.logwarn(message)
        return True, message

    def _budget_target(self):
        task = self.controller.task
        return 'task %s' % task.task_id if task is not None else 'the next task'

    # ------------------------------------------------------------------ tunables
    def _on_reconfigure(self, config, level):
        """Apply a whole update, or none of it: a value that cannot be used (NaN, an unknown mode) refuses
        the update, and the server keeps and returns the configuration in force. (An inf never gets here:
        the server clamps it to cfg/PECC.cfg's limit, as any value beyond it.)"""
        with self.lock:
            try:
                check_reconfigure(config)
                self.controller.check_default_budget(float(config['budget']))
                settings = settings_from_config(config, solver=self.config.solver, cal_margin=self.config.cal_margin)
            except ValueError as error:
                if self._accepted_config is None:  # a bad initial value (the launch YAML): refuse to start
                    raise ConfigError('dynamic_reconfigure (the node\'s YAML): %s' % error)
                rospy.logerr('dynamic_reconfigure: update refused, %s; the configuration in force stays', error)
                return copy.deepcopy(self._accepted_config)
            leaving_control = settings.mode == 'off' and self.controller.settings.mode != 'off'
            self.controller.update_settings(settings, rospy.get_time())
            self.controller.set_default_budget(float(config['budget']))
            self.controller.set_stale_after(float(config['stale_after_s']))
            self.restore_at_task_end = bool(config['restore_at_task_end'])
            self._forward_speed_limit()
            if leaving_control:
                # off touches nothing: what PECC changed goes back to what it found.
                self._restore_actuators()
            self._accepted_config = copy.deepcopy(config)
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
        with self.lock:
            self.drain_rails()
            now_s = rospy.get_time()
            if pose is not None:
                self.controller.on_pose(pose[0], pose[1])
            else:
                self.controller.on_pose_lost()  # none yet, or too old: d_r unknown, the pair is held
            self._check_move_base(now_s)
            decision = self.controller.tick(now_s)
            if decision is not None:
                self._actuate(decision)
            self.frequency.retry()  # a write that failed, again: a fault that cleared ends within a period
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
        if self.config.frequency_backend == 'cpufreq':
            self.frequency.refresh_status()  # a few sysfs reads, outside the lock (nvpmodel: at each write)
        self.publish_status()
        self.markers.maybe_publish()
        self.diagnostics.maybe_publish(rospy.get_time())

    def publish_status(self):
        with self.lock:
            self.drain_rails()
            status = self.controller.status(rospy.get_time())
            limit_mps = self.speed_limit_mps
            status['rd_guard_active'] = limit_mps is not None and status['mode'] != 'off'
            status['speed_limit_mps'] = math.inf if limit_mps is None else limit_mps
            confirmed_mps = self.speed.confirmed_cap_mps
            status['ledger_error'] = self.ledger is not None and self.ledger.state()['failing']
            status['s_max_confirmed_mps'] = math.nan if confirmed_mps is None else confirmed_mps
            status.update(self.battery.status_fields(rospy.get_time()))
        status.update(_backend_status_fields(self.frequency.state()['backend_fields']))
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
            elif slot_type == 'int32':
                value = int(value)
            setattr(msg, name, value)
        self.status_pub.publish(msg)

    # ------------------------------------------------------------------ shutdown
    def shutdown(self):
        """Close the task in progress (ledger), restore DWA and the CPU settings found at start."""
        with self._shutdown_lock:
            if self._shut_down:
                return
            self._shut_down = True
        for timer in self._timers:
            timer.shutdown()
        with self.lock:
            self.drain_rails()
            if self.controller.task_active:
                self.controller.end_task(rospy.get_time(), 'shutdown')
                self._keep_power_ratio()
        self.publish_status()
        if self.ledger is not None:
            # What the disk did not take goes beside the node's log, so that no task is lost.
            self.ledger.close(LEDGER_CLOSE_S, os.path.join(rospkg.get_log_dir(), 'pecc_ledger_unwritten.jsonl'))
        speed = self.speed.restore_outcome(self.speed.shutdown(self.config.shutdown_timeout_s))
        frequency = self.frequency.restore_outcome(self.frequency.shutdown(self.config.shutdown_timeout_s))
        # Nothing left to restore unless a restore failed, or the backend a state file's CPU section is for
        # could not be built this time.
        complete = not any(outcome.startswith('NOT restored') for outcome in (speed, frequency)) and not (
            'cpu' in self._state_left and frequency.startswith('not available'))
        if self.state is not None and complete:
            self.state.remove()  # everything is as found: nothing to restore at the next start
        log = rospy.logwarn if not complete else rospy.loginfo
        log('pecc_node shut down: DWA %s; CPU frequency %s%s', speed, frequency,
            '' if complete or self.state is None else '; %s kept for the next start' % self.config.state_path)


def _backend_status_fields(fields):
    # type: (Dict) -> Dict
    """~status's view of what the frequency backend runs (FrequencyActuator.backend_fields)."""
    cores, cur_hz = fields.get('cores_online'), fields.get('cur_freq_hz')
    return {'nvpmodel_mode': fields.get('mode') or '', 'nvpmodel_mode_id': fields.get('mode_id', -1),
            'cpu_cores_online': -1 if cores is None else cores,
            'cpu_cur_freq_hz': math.nan if cur_hz is None else cur_hz}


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
