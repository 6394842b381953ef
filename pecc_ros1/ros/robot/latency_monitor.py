"""latency_monitor: the navigation stack's e2e latency and observed reaction distance, from outside it.

The e2e latency of a planning cycle is the time from a laser scan's stamp to the first velocity command
published after it (pecc_ros1.latency.LatencyTracker). /cmd_vel (geometry_msgs/Twist) carries no stamp,
so a command's time is its arrival time on the ROS clock (sim time under /use_sim_time). The observed
reaction distance is the robot's current speed (from odometry) times that latency. The optional guard
(pecc_ros1.latency.RdGuard; beyond the paper, whose RD model is open-loop) lowers the speed cap at once
when the observed RD exceeds rd_des over a window.

ROS API
  Subscribed topics
    ~scan_topic  (sensor_msgs/LaserScan, default /scan)        its header.stamp starts a cycle
    ~cmd_vel_topic (geometry_msgs/Twist, default /cmd_vel)     its arrival time ends the cycle
    ~odom_topic  (nav_msgs/Odometry, default /odom)            the current speed |twist.linear| [m/s]
    ~guard_ceiling_topic (std_msgs/Float64, default '' = none) the speed cap the controller chose
                                                               itself (before this guard) [m/s]
  Published topics
    ~latency_s     (std_msgs/Float64, s)  each cycle's e2e latency
    ~observed_rd_m (std_msgs/Float64, m)  speed x latency, each cycle with a fresh odometry speed
    ~stats         (std_msgs/Float64MultiArray, every ~stats_period_s) over the last ~window cycles:
                   data = [latency_mean_s, latency_p95_s, latency_max_s, samples, observed_rd_mean_m,
                   observed_rd_max_m]; layout.dim[0].label names them; nan while there is no sample
    ~speed_cap_mps (std_msgs/Float64, m/s, latched; only with ~guard_enabled) the guard's speed cap:
                   a finite positive value = engaged (apply min(own cap, this) at once); +inf =
                   released (no cap; min(own cap, inf) is the own cap, so no special case is needed).
                   Published +inf at start-up and at each change.
    /diagnostics   (diagnostic_msgs/DiagnosticArray) 'latency_monitor: e2e latency': the statistics,
                   drop counters and the guard state (WARN while engaged, when the RD exceeds rd_des,
                   or when no cycle was measured for 5 s of a running clock)
  Parameters
    ~window (int, 50)              cycles in the statistics window
    ~max_latency_s (float, 5.0)    a scan unanswered for longer is dropped (counted), not a latency
    ~odom_timeout_s (float, 1.0)   odometry older than this is not the current speed: no RD then
    ~stats_period_s (float, 1.0)   period of ~stats and /diagnostics [s, ROS time]
    ~guard_enabled (bool, false)   run the guard
    ~rd_des (float, 0.5)           RD_des [m]
    ~guard_window (int, 10)        cycles the guard looks at
    ~guard_min_fraction (float, 0.5)  engage/tighten when at least this fraction of them exceed rd_des
    ~guard_min_cap_mps (float, 0.1)   never cap below this [m/s]
    ~guard_relax_fraction (float, 0.1)  relax only when the safe cap is this much above the current one
    ~guard_ceiling_mps (float, 0 = none)  release once the safe cap reaches this (else: relax only),
                                          overridden by ~guard_ceiling_topic's messages

Bad input never stops it: a scan with a zero stamp is dropped and counted; a clock that jumps back by
more than a second (a bag loop, a simulator restart) clears the pending scan and goes on (the latency
window keeps its values: they are durations, valid on any time base; see LatencyTracker).
"""
import collections
import math
import sys
import threading
from typing import Deque, List, Optional

import rospy
from diagnostic_msgs.msg import DiagnosticStatus
from diagnostic_updater import Updater
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
from sensor_msgs.msg import LaserScan
from std_msgs.msg import Float64, Float64MultiArray, MultiArrayDimension

from pecc_ros1.latency import LatencyTracker, RdGuard
from pecc_ros1.param_checks import check_bool, check_in_range, check_int, check_non_negative, check_positive, check_text
from pecc_ros1.ros import params
from pecc_ros1.ros.rosconsole import route_core_logging

NODE_NAME = 'latency_monitor'
STATS_LABELS = ('latency_mean_s', 'latency_p95_s', 'latency_max_s', 'samples', 'observed_rd_mean_m',
                'observed_rd_max_m')
RELEASED_CAP_MPS = float('inf')
NO_CYCLE_WARN_S = 5.0
LOG_THROTTLE_S = 10.0


class ScanCommandLatency(LatencyTracker):
    """The core LatencyTracker (clock resets included) plus ROS's 'zero time = not set'; used by this node
    and the sweep backend.

    A scan with a zero header.stamp says nothing about when it was taken: dropped and counted. A command
    at ROS time zero arrived before the clock started (sim time before the first /clock): ignored.
    """

    def on_scan(self, stamp_s):
        # type: (float) -> None
        if not stamp_s > 0.0:
            self.dropped += 1
            return
        super().on_scan(stamp_s)

    def on_command(self, now_s):
        # type: (float) -> Optional[float]
        """A command received at now_s (ROS time); returns the latency it closes, or None."""
        if not now_s > 0.0:
            return None
        return super().on_command(now_s)


def speed_of(twist):
    # type: (Twist) -> float
    """The planar speed of a twist [m/s] (a holonomic base may move sideways too)."""
    return math.hypot(twist.linear.x, twist.linear.y)


class LatencyMonitor(object):
    """The node's state; rospy runs each callback in its own thread, so one lock guards it."""

    def __init__(self, window=50, max_latency_s=5.0, odom_timeout_s=1.0, guard=None, guard_ceiling_mps=None):
        # type: (int, float, float, Optional[RdGuard], Optional[float]) -> None
        self._lock = threading.Lock()
        self.latency = ScanCommandLatency(window, max_latency_s)
        self.observed_rd_m = collections.deque(maxlen=int(window))  # type: Deque[float]
        self.odom_timeout_s = float(odom_timeout_s)
        self.guard = guard
        if guard is not None and guard_ceiling_mps:
            guard.ceiling_mps = float(guard_ceiling_mps)
        self.cycles = 0
        self.no_speed_cycles = 0
        self.bad_odom = 0
        self._speed_mps = None  # type: Optional[float]
        self._speed_stamp_s = None  # type: Optional[float]
        self._last_cycle_s = None  # type: Optional[float]
        self._started_s = None  # type: Optional[float]
        self._latency_pub = rospy.Publisher('~latency_s', Float64, queue_size=10)
        self._rd_pub = rospy.Publisher('~observed_rd_m', Float64, queue_size=10)
        self._stats_pub = rospy.Publisher('~stats', Float64MultiArray, queue_size=2)
        self._cap_pub = rospy.Publisher('~speed_cap_mps', Float64, queue_size=1, latch=True) if guard else None
        if self._cap_pub is not None:
            self._cap_pub.publish(Float64(RELEASED_CAP_MPS))
        self.updater = Updater()
        self.updater.setHardwareID('none')
        self.updater.add('e2e latency', self._diagnose)

    # ------------------------------------------------------------------ callbacks
    def on_scan(self, message):
        # type: (LaserScan) -> None
        with self._lock:
            self.latency.on_scan(message.header.stamp.to_sec())

    def on_odom(self, message):
        # type: (Odometry) -> None
        speed_mps = speed_of(message.twist.twist)
        if not math.isfinite(speed_mps):
            with self._lock:
                self.bad_odom += 1
            return
        with self._lock:
            self._speed_mps = speed_mps
            # Odometry is stamped; an unstamped one counts from its arrival.
            stamp_s = message.header.stamp.to_sec()
            self._speed_stamp_s = stamp_s if stamp_s > 0 else rospy.get_rostime().to_sec()

    def on_command(self, _message):
        # type: (Twist) -> None
        now_s = rospy.get_rostime().to_sec()
        with self._lock:
            latency_s = self.latency.on_command(now_s)
            if latency_s is None:
                return
            self.cycles += 1
            self._last_cycle_s = now_s
            speed_mps = self._current_speed(now_s)
            rd_m = None if speed_mps is None else speed_mps * latency_s
            if rd_m is None:
                self.no_speed_cycles += 1
            else:
                self.observed_rd_m.append(rd_m)
            change = self._guard(speed_mps, latency_s, rd_m)
        self._latency_pub.publish(Float64(latency_s))
        if rd_m is not None:
            self._rd_pub.publish(Float64(rd_m))
        if change is not None:
            self._announce(*change)

    def on_ceiling(self, message):
        # type: (Float64) -> None
        value = float(message.data)
        with self._lock:
            if self.guard is not None:
                self.guard.ceiling_mps = value if math.isfinite(value) and value > 0 else None

    def _current_speed(self, now_s):
        # type: (float) -> Optional[float]
        if self._speed_mps is None or self._speed_stamp_s is None:
            return None
        # After a clock reset the odometry stamp may lie 'in the future': it is still the latest speed.
        if now_s - self._speed_stamp_s > self.odom_timeout_s:
            return None
        return self._speed_mps

    def _guard(self, speed_mps, latency_s, rd_m):
        """Feed the guard (locked); returns (old cap, new cap, rd_m) when the cap changed."""
        if self.guard is None or speed_mps is None:
            return None
        before = self.guard.cap_mps
        if not self.guard.observe(speed_mps, latency_s):
            return None
        return before, self.guard.cap_mps, rd_m

    def _announce(self, before, after, rd_m):
        # type: (Optional[float], Optional[float], float) -> None
        guard, cap_pub = self.guard, self._cap_pub
        if guard is None or cap_pub is None:  # a change comes only from a guard, which has its publisher
            return
        cap_pub.publish(Float64(RELEASED_CAP_MPS if after is None else after))
        if after is None:
            rospy.logwarn('%s: RD guard released: observed RD back within rd_des %.2f m, speed cap lifted%s'
                          % (rospy.get_name(), guard.rd_des_m, '' if before is None else ' (was %.2f m/s)' % before))
            return
        verb = 'engaged' if before is None else ('tightened' if after < before else 'relaxed')
        rospy.logwarn('%s: RD guard %s: observed RD %.2f m vs rd_des %.2f m over the last %d cycles; speed cap '
                      '%.2f m/s%s, published on %s' % (rospy.get_name(), verb, rd_m, guard.rd_des_m, guard.window,
                                                      after, '' if before is None else ' (was %.2f)' % before,
                                                      cap_pub.resolved_name))

    # ------------------------------------------------------------------ periodic
    def publish_stats(self, _event=None):
        with self._lock:
            message = self._stats()
        self._stats_pub.publish(message)
        # force_update: Updater.update() rate-limits on ROS time and would fall silent after the clock
        # went back (until it caught up with the old time); this timer already sets the rate.
        self.updater.force_update()

    def _stats(self):
        # type: () -> Float64MultiArray
        latency_stats = self.latency.stats()
        values = list(latency_stats) if latency_stats is not None else [math.nan] * 3
        values.append(float(len(self.latency.latencies_s)))
        rd = list(self.observed_rd_m)
        values += [sum(rd) / len(rd), max(rd)] if rd else [math.nan, math.nan]
        message = Float64MultiArray()
        message.layout.dim = [MultiArrayDimension(label=','.join(STATS_LABELS), size=len(STATS_LABELS),
                                                  stride=len(STATS_LABELS))]
        message.data = values
        return message

    def _diagnose(self, status):
        now_s = rospy.get_rostime().to_sec()
        with self._lock:
            stats = self.latency.stats()
            rd = list(self.observed_rd_m)
            level, summary = self._level(now_s, stats, rd)
            status.summary(level, summary)
            if stats is not None:
                status.add('latency mean [s]', '%.3f' % stats[0])
                status.add('latency p95 [s]', '%.3f' % stats[1])
                status.add('latency max [s]', '%.3f' % stats[2])
            if rd:
                status.add('observed RD max [m]', '%.3f' % max(rd))
            status.add('cycles', str(self.cycles))
            status.add('dropped scans', str(self.latency.dropped))
            status.add('clock resets', str(self.latency.clock_resets))
            status.add('cycles without a current speed', str(self.no_speed_cycles))
            if self.guard is not None:
                status.add('rd_des [m]', '%.3f' % self.guard.rd_des_m)
                status.add('guard speed cap [m/s]', 'released' if self.guard.cap_mps is None
                           else '%.3f' % self.guard.cap_mps)
        return status

    def _level(self, now_s, stats, rd):
        if self._started_s is None or now_s < self._started_s:
            self._started_s = now_s
        last_s = self._last_cycle_s if self._last_cycle_s is not None else self._started_s
        if now_s - last_s > NO_CYCLE_WARN_S:
            return DiagnosticStatus.WARN, 'no planning cycle measured for %.0f s (is /scan or /cmd_vel silent?)' % (
                now_s - last_s)
        if self.guard is not None and self.guard.cap_mps is not None:
            return DiagnosticStatus.WARN, 'RD guard engaged: speed cap %.2f m/s' % self.guard.cap_mps
        if self.guard is not None and rd and max(rd) > self.guard.rd_des_m:
            return DiagnosticStatus.WARN, 'observed RD %.2f m exceeds rd_des %.2f m' % (max(rd), self.guard.rd_des_m)
        if stats is None:
            return DiagnosticStatus.OK, 'waiting for the first planning cycle'
        return DiagnosticStatus.OK, 'e2e latency mean %.3f s, p95 %.3f s' % (stats[0], stats[1])


def make_guard():
    # type: () -> Optional[RdGuard]
    if not params.get('guard_enabled', False, check_bool):
        return None
    return RdGuard(rd_des_m=params.get('rd_des', 0.5, check_positive),
                   window=params.get('guard_window', 10, check_int, minimum=1),
                   min_fraction=params.get('guard_min_fraction', 0.5, check_in_range, low=0.0, high=1.0,
                                           low_open=True),
                   min_cap_mps=params.get('guard_min_cap_mps', 0.1, check_positive),
                   relax_fraction=params.get('guard_relax_fraction', 0.1, check_non_negative))


def main(argv=None):
    # type: (Optional[List[str]]) -> int
    rospy.init_node(NODE_NAME, argv=argv if argv is not None else sys.argv)
    route_core_logging()
    try:
        guard = make_guard()
        ceiling_mps = params.get('guard_ceiling_mps', 0.0, check_non_negative)
        monitor = LatencyMonitor(window=params.get('window', 50, check_int, minimum=1),
                                 max_latency_s=params.get('max_latency_s', 5.0, check_positive),
                                 odom_timeout_s=params.get('odom_timeout_s', 1.0, check_positive),
                                 guard=guard, guard_ceiling_mps=ceiling_mps or None)
        period_s = params.get('stats_period_s', 1.0, check_positive)
        topics = [params.get(name, default, check_text) for name, default in (
            ('scan_topic', '/scan'), ('cmd_vel_topic', '/cmd_vel'), ('odom_topic', '/odom'))]
        ceiling_topic = params.get('guard_ceiling_topic', '', check_text)
    except ValueError as error:  # ConfigError, or a value RdGuard / LatencyMonitor refuse
        rospy.logfatal('%s: %s' % (rospy.get_name(), error))
        return 1
    scan_topic, cmd_topic, odom_topic = topics
    rospy.Subscriber(scan_topic, LaserScan, monitor.on_scan, queue_size=10)
    rospy.Subscriber(cmd_topic, Twist, monitor.on_command, queue_size=10)
    rospy.Subscriber(odom_topic, Odometry, monitor.on_odom, queue_size=10)
    if guard is not None and ceiling_topic:
        rospy.Subscriber(ceiling_topic, Float64, monitor.on_ceiling, queue_size=1)
    # reset=True: a clock going back (bag loop) restarts the timer instead of killing it.
    rospy.Timer(rospy.Duration(period_s), monitor.publish_stats, reset=True)
    rospy.loginfo('%s: latency from %s stamps to %s arrivals, speed from %s%s' % (
        rospy.get_name(), scan_topic, cmd_topic, odom_topic,
        '; RD guard on (rd_des %.2f m, cap on %s)' % (guard.rd_des_m, rospy.resolve_name('~speed_cap_mps'))
        if guard is not None else ''))
    rospy.spin()
    return 0
