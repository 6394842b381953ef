#!/usr/bin/env python3
"""rostest: badly stamped BatteryState samples during a task are dropped and counted, not integrated.

A sample stamped 5 s in the past is out of order (not a clock reset: the ROS clock did not go back);
one stamped 100 s ahead of the clock is dropped as ahead. The task's ledger energy stays the rails' true
power x its duration, and /diagnostics and the ledger carry the counters (clock resets 0).
"""
import time
import unittest

import rospy
import rostest
from actionlib_msgs.msg import GoalStatus

import pecc_fixtures as fx


class TestBadStamps(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp, cls.observer, cls.standin, cls.node = fx.start_world(
            pose_source='feedback', mode='fixed', fixed_f_hz=0.0, fixed_s_max_mps=1.0)
        cls.rails = fx.RailPublisher()
        cls.pose = fx.PosePublisher()
        cls.move_base = fx.FakeMoveBase()

    @classmethod
    def tearDownClass(cls):
        fx.close_world((cls.move_base, cls.pose, cls.rails), (cls.node, cls.standin), cls.observer, cls.tmp)

    def test_stamps_behind_and_ahead_are_dropped_counted_and_not_integrated(self):
        self.move_base.send_goal('s1')
        fx.wait_for(lambda: self.observer.status and self.observer.status.task_id == 's1', 5.0, 'task s1')
        time.sleep(1.0)
        self.rails.inject_battery_stamp('battery', rospy.Time.now() - rospy.Duration(5.0))
        time.sleep(0.5)
        self.rails.inject_battery_stamp('battery', rospy.Time.now() + rospy.Duration(100.0))
        values = fx.wait_for(
            lambda: self.observer.diagnostic('Power rails')
            and self.observer.diagnostic('Power rails')[2].get('battery dropped ahead of the clock') == '1'
            and self.observer.diagnostic('Power rails')[2], 5.0, 'the ahead counter in /diagnostics')
        self.assertEqual(values['battery dropped out of order'], '1')
        self.assertEqual(values['clock resets'], '0')
        time.sleep(1.0)
        self.move_base.finish('s1', GoalStatus.SUCCEEDED)
        record = fx.wait_for(lambda: fx.ledger(self.tmp) and fx.ledger(self.tmp)[-1], 5.0, 'the s1 ledger line')
        battery = record['rails']['battery']
        self.assertEqual((battery['dropped_out_of_order'], battery['dropped_ahead'], battery['clock_resets']),
                         (1, 1, 0))
        # Had the past sample been taken for a clock reset, or the future one integrated, the energy would be
        # some 30 J (6 W x 5 s) or 600 J (6 W x 100 s) more than the rails' true power x the duration.
        self.assertAlmostEqual(record['energy_j'], fx.TOTAL_POWER_W * record['duration_s'],
                               delta=fx.TOTAL_POWER_W * 0.3)


if __name__ == '__main__':
    rospy.init_node('pecc_test')
    rostest.rosrun('pecc_ros1', 'pecc_faults_stamps', TestBadStamps)
