#!/usr/bin/env python3
"""A small fake robot for the ros sweep backend's rostest (wall time).

- move_base: a MoveBaseAction server that drives straight to each goal at DWA's cap, min(max_vel_x,
  max_vel_trans), read from H4's DWA stand-in served in this process at /move_base/DWAPlannerROS;
  goals with x beyond ~abort_beyond_x_m are aborted (an unreachable goal).
- CPU: a fake Xavier cpufreq tree built at ~sysfs_root at start-up; the frequency its settings pin sets
  the planning latency, base_latency_s x 2265.6 MHz / f.
- /scan at 10 Hz stamped now, each answered by a /cmd_vel one latency later; /odom at 50 Hz.
- Rails (std_msgs/Float64 [W]) at 50 Hz on ~ns (default /fake_ina): cpu = 1 + 2 f / 2265.6 MHz,
  motors = 5 x speed, and total (their sum, which a sweep must not count as a rail).
"""
import math
import threading
import time

import actionlib
import rospy
from geometry_msgs.msg import Twist
from move_base_msgs.msg import MoveBaseAction, MoveBaseResult
from nav_msgs.msg import Odometry
from sensor_msgs.msg import LaserScan
from std_msgs.msg import Float64

from pecc_ros1.testing import fake_sysfs
from pecc_ros1.ros.sim.dwa_standin import DwaStandin

F_MAX_HZ = 2265.6e6
CONTROL_DT_S = 0.02


def cpu_power_w(f_hz):
    return 1.0 + 2.0 * f_hz / F_MAX_HZ


def motor_power_w(speed_mps):
    return 5.0 * speed_mps


class FakeRobot(object):
    def __init__(self, sysfs_root, rails_ns, base_latency_s, abort_beyond_x_m):
        self.cpu_root = fake_sysfs.make_xavier_cpufreq_tree(sysfs_root)
        self.base_latency_s = base_latency_s
        self.abort_beyond_x_m = abort_beyond_x_m
        self._lock = threading.Lock()
        self.x_m, self.y_m, self.speed_mps = 0.0, 0.0, 0.0
        self.dwa = DwaStandin('/move_base/DWAPlannerROS')
        self.odom = rospy.Publisher('/odom', Odometry, queue_size=10)
        self.scan = rospy.Publisher('/scan', LaserScan, queue_size=10)
        self.cmd = rospy.Publisher('/cmd_vel', Twist, queue_size=10)
        self.rails = dict((name, rospy.Publisher('%s/%s' % (rails_ns, name), Float64, queue_size=10))
                          for name in ('cpu', 'motors', 'total'))
        self.server = actionlib.SimpleActionServer('move_base', MoveBaseAction, self.execute, auto_start=False)
        self.server.start()

    def f_hz(self):
        try:
            return fake_sysfs.effective_frequency_hz(self.cpu_root)
        except (OSError, ValueError):  # a write in progress: read again next time
            return F_MAX_HZ

    def execute(self, goal):
        target_x, target_y = goal.target_pose.pose.position.x, goal.target_pose.pose.position.y
        if target_x > self.abort_beyond_x_m:
            self.server.set_aborted(MoveBaseResult(), 'no path to (%.1f, %.1f)' % (target_x, target_y))
            return
        while not rospy.is_shutdown():
            if self.server.is_preempt_requested():
                self._set_speed(0.0)
                self.server.set_preempted()
                return
            with self._lock:
                dx, dy = target_x - self.x_m, target_y - self.y_m
            remaining = math.hypot(dx, dy)
            if remaining < 1e-6:
                break
            speed = min(self.dwa.cap_mps, remaining / CONTROL_DT_S)
            with self._lock:
                self.x_m += dx / remaining * speed * CONTROL_DT_S
                self.y_m += dy / remaining * speed * CONTROL_DT_S
                self.speed_mps = speed
            time.sleep(CONTROL_DT_S)
        self._set_speed(0.0)
        self.server.set_succeeded(MoveBaseResult())

    def _set_speed(self, speed):
        with self._lock:
            self.speed_mps = speed

    def publish_state(self, _event=None):
        with self._lock:
            x, y, speed = self.x_m, self.y_m, self.speed_mps
        odom = Odometry()
        odom.header.stamp = rospy.Time.now()
        odom.header.frame_id = 'odom'
        odom.pose.pose.position.x, odom.pose.pose.position.y = x, y
        odom.pose.pose.orientation.w = 1.0
        odom.twist.twist.linear.x = speed
        self.odom.publish(odom)
        cpu, motors = cpu_power_w(self.f_hz()), motor_power_w(speed)
        for name, value in (('cpu', cpu), ('motors', motors), ('total', cpu + motors)):
            self.rails[name].publish(Float64(value))

    def planning_loop(self):
        """A scan every 0.1 s and its command one latency later (the latency follows the frequency)."""
        while not rospy.is_shutdown():
            cycle_start = time.monotonic()
            scan = LaserScan()
            scan.header.stamp = rospy.Time.now()
            scan.header.frame_id = 'laser'
            self.scan.publish(scan)
            time.sleep(self.base_latency_s * F_MAX_HZ / self.f_hz())
            self.cmd.publish(Twist())
            time.sleep(max(0.0, 0.1 - (time.monotonic() - cycle_start)))


def main():
    rospy.init_node('sweep_fake_robot')
    robot = FakeRobot(rospy.get_param('~sysfs_root'), rospy.get_param('~ns', '/fake_ina'),
                      float(rospy.get_param('~base_latency_s', 0.04)),
                      float(rospy.get_param('~abort_beyond_x_m', 50.0)))
    rospy.Timer(rospy.Duration(CONTROL_DT_S), robot.publish_state)
    threading.Thread(target=robot.planning_loop, daemon=True).start()
    rospy.loginfo('fake robot up: move_base, DWA stand-in, cpufreq tree at %s' % robot.cpu_root)
    rospy.spin()


if __name__ == '__main__':
    main()
