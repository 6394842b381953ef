#!/usr/bin/env python3
"""rostest: on sim time, the ROS clock jumps back 900 s mid-task (a simulator restarted, a bag played
again). pecc_node tells the reset from its clock, counts it once in /diagnostics and the ledger, and goes
on metering: the energy over the task stays the rails' power x the time that actually passed."""
import tempfile
import threading
import time
import unittest

import rospy
import rostest
from actionlib_msgs.msg import GoalStatus
from rosgraph_msgs.msg import Clock

import pecc_fixtures as fx


class SimClock(object):
    """/clock in real time from start_s; jump(to_s) sets it back or forth."""

    def __init__(self, start_s):
        self._lock = threading.Lock()
        self._now_s = start_s
        self._pub = rospy.Publisher('/clock', Clock, queue_size=10)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run)
        self._thread.daemon = True
        self._thread.start()

    def _run(self):
        last = time.monotonic()
        while not self._stop.is_set():
            now = time.monotonic()
            with self._lock:
                self._now_s += now - last
                stamp = rospy.Time.from_sec(self._now_s)
            last = now
            self._pub.publish(Clock(clock=stamp))
            self._stop.wait(0.005)

    def jump(self, to_s):
        with self._lock:
            self._now_s = to_s

    def stop(self):
        self._stop.set()
        self._thread.join(1.0)


class TestClockReset(unittest.TestCase):
    def test_a_clock_jumping_back_is_one_reset_and_metering_goes_on(self):
        clock = SimClock(1000.0)
        tmp = tempfile.mkdtemp(prefix='pecc_rostest_clock_')
        observer = fx.Observer()
        standin = fx.start_dwa_standin()
        node = fx.start_pecc_node(fx.node_params(tmp, pose_source='feedback', mode='fixed', fixed_f_hz=0.0,
                                                 fixed_s_max_mps=1.0))
        parts = [fx.RailPublisher(), fx.PosePublisher(), fx.FakeMoveBase()]
        try:
            parts[2].send_goal('c1')
            fx.wait_for(lambda: observer.status and observer.status.task_id == 'c1', 10.0, 'task c1')
            started = time.monotonic()
            time.sleep(2.0)
            clock.jump(100.0)
            values = fx.wait_for(lambda: observer.diagnostic('Power rails')
                                 and observer.diagnostic('Power rails')[2].get('clock resets') == '1'
                                 and observer.diagnostic('Power rails')[2], 10.0, 'one clock reset in /diagnostics')
            self.assertEqual(values['cpu dropped out of order'], '0')
            time.sleep(2.0)
            parts[2].finish('c1', GoalStatus.SUCCEEDED)
            record = fx.wait_for(lambda: fx.ledger(tmp) and fx.ledger(tmp)[-1], 10.0, 'the c1 ledger line')
            elapsed_s = time.monotonic() - started
            self.assertEqual(record['rails']['cpu']['clock_resets'], 1)
            # Metered over the time that passed on either side of the jump (the gap itself is not known).
            self.assertLess(record['energy_j'], fx.TOTAL_POWER_W * (elapsed_s + 1.0))
            self.assertGreater(record['energy_j'], fx.TOTAL_POWER_W * (elapsed_s - 2.0))
        finally:
            fx.close_world(parts, (node, standin), observer, tmp)
            clock.stop()


if __name__ == '__main__':
    rospy.init_node('pecc_test')
    rostest.rosrun('pecc_ros1', 'pecc_faults_clock', TestClockReset)
