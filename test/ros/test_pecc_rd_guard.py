#!/usr/bin/env python3
"""rostest: the RD guard's speed limit reaches DWA at once and goes when released; ~s_max_ceiling_mps
keeps every decision at or below the robot's safe top speed.

The guard (latency_monitor) is played by a latched publisher on /latency_monitor/speed_cap_mps, as the
node publishes it: a finite positive value engages, +inf releases.
"""
import math
import shutil
import signal
import tempfile
import time
import unittest

import rospy
import rostest
from actionlib_msgs.msg import GoalStatus
from std_msgs.msg import Float64

import pecc_fixtures as fx

LIMIT_TOPIC = '/latency_monitor/speed_cap_mps'
CEILING_MPS = 1.2
DWA_START = {'max_vel_x': 0.55, 'max_vel_trans': 0.55, 'min_vel_x': 0.0, 'min_vel_trans': 0.1}
# Mode fixed at the profile's top speed (fixed_s_max_mps 0): with the ceiling, that is 1.2 m/s, not 2.4.
PARAMS = dict(mode='fixed', fixed_f_hz=0.0, fixed_s_max_mps=0.0, rd_des=5.0, pose_source='feedback',
              s_max_ceiling_mps=CEILING_MPS)


class Latest(object):
    def __init__(self, topic):
        self.value = None
        self.messages = 0
        self._sub = rospy.Subscriber(topic, Float64, self._on, queue_size=10)

    def _on(self, msg):
        self.value = msg.data
        self.messages += 1


def speed_diagnostic(observer):
    """(level, message, values) of the node's speed actuator diagnostic ((None, '', {}) before the first)."""
    return observer.diagnostic('Speed actuator (DWA)') or (None, '', {})


def dwa_cap(observer):
    values = fx.dwa_values(observer)
    return values[0] if values[0] == values[1] else None


class TestRdGuard(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix='pecc_rostest_guard_')
        cls.observer = fx.Observer()
        cls.chosen = Latest(fx.NODE + '/chosen_speed_cap_mps')
        cls.standin = fx.start_dwa_standin(DWA_START)
        cls.node = fx.start_pecc_node(fx.node_params(cls.tmp, **PARAMS))
        cls.limit_pub = rospy.Publisher(LIMIT_TOPIC, Float64, queue_size=1, latch=True)
        fx.wait_for(lambda: cls.limit_pub.get_num_connections() > 0, 10.0, 'pecc_node to subscribe to the limit')
        cls.rails = fx.RailPublisher()
        cls.pose = fx.PosePublisher()
        cls.move_base = fx.FakeMoveBase()

    @classmethod
    def tearDownClass(cls):
        fx.close_world((cls.move_base, cls.pose, cls.rails), (cls.node, cls.standin), cls.observer, cls.tmp)

    def engaged_lines(self):
        return self.observer.rosout_lines(containing='RD guard engaged')

    def test_1_the_ceiling_bounds_the_decision(self):
        self.move_base.send_goal('r1')
        fx.wait_for(lambda: self.observer.status is not None and self.observer.status.task_id == 'r1'
                    and fx.finite(self.observer.status.s_max_mps), 10.0, 'the decision of r1')
        self.assertAlmostEqual(self.observer.status.s_max_mps, CEILING_MPS, places=6)
        fx.wait_for(lambda: fx.close(dwa_cap(self.observer), CEILING_MPS), 10.0, 'DWA at the ceiling')
        fx.wait_for(lambda: fx.close(self.chosen.value, CEILING_MPS), 5.0, '~chosen_speed_cap_mps = 1.2')
        status = self.observer.status
        self.assertFalse(status.rd_guard_active)
        self.assertTrue(math.isinf(status.speed_limit_mps))

    def test_2_a_limit_caps_dwa_at_once_and_its_release_restores_the_decision(self):
        decisions_before = len(self.observer.rosout_lines(containing='task r1: Decision('))
        begin = time.time()
        self.limit_pub.publish(Float64(0.45))
        fx.wait_for(lambda: fx.close(dwa_cap(self.observer), 0.45), 3.0, 'DWA capped at the guard\'s 0.45 m/s')
        self.assertLess(time.time() - begin, 3.0)
        fx.wait_for(lambda: self.observer.status.rd_guard_active, 3.0, 'rd_guard_active in ~status')
        status = self.observer.status
        self.assertAlmostEqual(status.speed_limit_mps, 0.45)
        self.assertAlmostEqual(status.s_max_mps, CEILING_MPS, places=6, msg='the decision stays PECC\'s')
        fx.wait_for(lambda: speed_diagnostic(self.observer)[0] == 1
                    and 'RD guard engaged' in speed_diagnostic(self.observer)[1],
                    5.0, 'a WARN diagnostic for the guard')
        # Tightened while engaged: applied at once, but no second 'engaged' log.
        self.limit_pub.publish(Float64(0.3))
        fx.wait_for(lambda: fx.close(dwa_cap(self.observer), 0.3), 3.0, 'DWA capped at 0.3 m/s')
        fx.wait_for(lambda: self.engaged_lines(), 3.0, 'the engagement log')
        self.limit_pub.publish(Float64(math.inf))
        fx.wait_for(lambda: fx.close(dwa_cap(self.observer), CEILING_MPS), 3.0, 'DWA back at the decision')
        fx.wait_for(lambda: not self.observer.status.rd_guard_active, 3.0, 'rd_guard_active cleared')
        self.assertTrue(math.isinf(self.observer.status.speed_limit_mps))
        self.assertEqual(len(self.engaged_lines()), 1, self.engaged_lines())
        self.assertTrue(self.observer.rosout_lines(containing='RD guard released'))
        self.assertEqual(len(self.observer.rosout_lines(containing='task r1: Decision(')), decisions_before,
                         'the limit acts without a new decision')

    def test_3_a_limit_that_is_not_a_speed_is_dropped_and_counted(self):
        # One at a time: the node keeps only the newest limit (queue_size=1), so two published back to back
        # may reach its callback as one.
        for count, value in ((1, math.nan), (2, -1.0)):
            self.limit_pub.publish(Float64(value))
            fx.wait_for(lambda: speed_diagnostic(self.observer)[2].get('rd guard limits dropped') == str(count),
                        5.0, '%d dropped limit(s) in /diagnostics' % count)
        self.assertFalse(self.observer.status.rd_guard_active)
        self.assertTrue(fx.close(dwa_cap(self.observer), CEILING_MPS))

    def test_4_a_limit_after_the_task_still_caps_and_shutdown_restores_what_was_found(self):
        self.move_base.finish('r1', GoalStatus.SUCCEEDED)
        fx.wait_for(lambda: not self.observer.status.task_active, 5.0, 'r1 ended')
        self.limit_pub.publish(Float64(0.25))
        fx.wait_for(lambda: fx.close(dwa_cap(self.observer), 0.25), 3.0, 'DWA capped at 0.25 m/s')
        self.node.signal(signal.SIGINT)
        self.assertEqual(self.node.wait(15.0), 0, self.node.output())
        fx.wait_for(lambda: fx.dwa_values(self.observer) == (0.55, 0.55, 0.0, 0.1), 5.0,
                    'the DWA values found at start after shutdown, limit or not')


class TestCeilingConfig(unittest.TestCase):
    def test_a_ceiling_below_every_speed_stops_the_node_naming_the_parameter(self):
        tmp = tempfile.mkdtemp(prefix='pecc_rostest_guard_')
        try:
            process = fx.start_pecc_node(fx.node_params(tmp, s_max_ceiling_mps=0.1), wait=False)
            status = process.wait(30.0)
            output = process.output()
            process.stop()
            self.assertEqual(status, 1, output)
            self.assertIn('~s_max_ceiling_mps', output)
        finally:
            shutil.rmtree(tmp, ignore_errors=True)


if __name__ == '__main__':
    rospy.init_node('pecc_test')
    rostest.rosrun('pecc_ros1', 'pecc_rd_guard', '__main__')
