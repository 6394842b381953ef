#!/usr/bin/env python3
"""rostest: DWA frozen (SIGSTOP: it accepts the connection and never answers) mid-task.

An RD-guard limit asks for a write DWA never answers: within ~speed_timeout_s (1 s) plus the back-off
the call is abandoned, ~status raises actuator_error and carries the cap DWA last confirmed beside the
limit asked for, /diagnostics says ERROR "DWA not answering for N s", and the node goes on (status keeps
coming). SIGCONT: the limit is applied, the error clears; SIGINT then ends the node in time.
"""
import math
import signal
import time
import unittest

import rospy
import rostest
from std_msgs.msg import Float64

import pecc_fixtures as fx


class TestDwaFrozen(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp, cls.observer, cls.standin, cls.node = fx.start_world(
            pose_source='feedback', mode='fixed', fixed_f_hz=0.0, fixed_s_max_mps=1.0, speed_timeout_s=1.0)
        cls.limit_pub = rospy.Publisher('/latency_monitor/speed_cap_mps', Float64, queue_size=1, latch=True)
        cls.parts = [fx.RailPublisher(), fx.PosePublisher(), fx.FakeMoveBase()]

    @classmethod
    def tearDownClass(cls):
        cls.standin.signal(signal.SIGCONT)
        fx.close_world(cls.parts, (cls.node, cls.standin), cls.observer, cls.tmp)

    def speed_diagnostic(self):
        return self.observer.diagnostic('Speed actuator (DWA)')

    def test_a_frozen_dwa_is_reported_not_waited_on(self):
        self.parts[2].send_goal('f1')
        fx.wait_for(lambda: self.observer.status and fx.close(self.observer.status.s_max_confirmed_mps, 1.0), 10.0,
                    'the cap 1.0 confirmed')
        self.standin.signal(signal.SIGSTOP)
        frozen_s = time.monotonic()
        self.limit_pub.publish(Float64(0.4))
        status = fx.wait_for(lambda: self.observer.status.actuator_error and self.observer.status, 10.0,
                             'actuator_error while DWA does not answer')
        self.assertLess(time.monotonic() - frozen_s, 6.0)
        self.assertTrue(status.rd_guard_active)
        self.assertEqual(status.speed_limit_mps, 0.4)
        self.assertAlmostEqual(status.s_max_confirmed_mps, 1.0, places=6, msg='DWA still holds 1.0: said so')
        level, message, values = fx.wait_for(
            lambda: self.speed_diagnostic() and self.speed_diagnostic()[0] == 2
            and 'DWA not answering for' in self.speed_diagnostic()[1] and self.speed_diagnostic(), 10.0,
            'ERROR DWA not answering')
        self.assertGreaterEqual(int(values['abandoned_calls']), 1)
        statuses = self.observer.statuses
        fx.wait_for(lambda: self.observer.statuses > statuses + 3, 5.0, '~status going on while DWA is frozen')
        self.standin.signal(signal.SIGCONT)
        fx.wait_for(lambda: fx.close(self.observer.status.s_max_confirmed_mps, 0.4), 20.0, 'the limit applied')
        fx.wait_for(lambda: not self.observer.status.actuator_error, 5.0, 'actuator_error cleared')
        self.assertTrue(math.isfinite(self.observer.status.s_max_mps))
        self.standin.signal(signal.SIGSTOP)  # frozen again: shutdown must not wait on it for ever
        started = time.monotonic()
        self.node.signal(signal.SIGINT)
        self.assertIsNotNone(self.node.wait(20.0), 'pecc_node ends on SIGINT with DWA frozen')
        self.assertLess(time.monotonic() - started, 15.0)
        self.assertIn('DWA NOT restored (', self.node.output())


if __name__ == '__main__':
    rospy.init_node('pecc_test')
    rostest.rosrun('pecc_ros1', 'pecc_faults_dwa_frozen', TestDwaFrozen)
