#!/usr/bin/env python3
"""rostest: pecc_node meters rails of type RailPowers, several rails a message (ina_publisher's ~rails).

Two rails share one RailPowers topic. Each is metered from its own name in every message; a name not in
~rails (a fan at 100 W) is not metered; a message whose names and power_w differ in length is dropped,
counted as invalid for each rail of the topic and logged, and the task's energy stays the two rails'
power x its duration.
"""
import threading
import time
import unittest

import rospy
import rostest
from actionlib_msgs.msg import GoalStatus

import pecc_fixtures as fx
from pecc_ros1.msg import RailPowers

TOPIC = '/power/rails'
RAILS = [{'name': 'cpu', 'topic': TOPIC, 'type': 'RailPowers'}, {'name': 'gpu', 'topic': TOPIC, 'type': 'RailPowers'}]
POWERS_W = {'cpu': 10.0, 'gpu': 5.0, 'fan': 100.0}
METERED_W = POWERS_W['cpu'] + POWERS_W['gpu']


class RailPowersPublisher(object):
    """Every rail of POWERS_W in one RailPowers message at 20 Hz; send() adds a message of its own."""

    def __init__(self):
        self._lock = threading.Lock()
        self._pub = rospy.Publisher(TOPIC, RailPowers, queue_size=100)
        fx.wait_for(lambda: self._pub.get_num_connections() > 0, 15.0, 'pecc_node to subscribe to %s' % TOPIC)
        self._repeater = fx.Repeater(0.05, lambda: self.send(list(POWERS_W), list(POWERS_W.values())))

    def send(self, names, powers_w):
        msg = RailPowers(names=names, power_w=powers_w)
        msg.header.stamp = rospy.Time.now()
        with self._lock:
            self._pub.publish(msg)

    def stop(self):
        self._repeater.stop()


class TestRailPowers(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp, cls.observer, cls.standin, cls.node = fx.start_world(
            rails=RAILS, pose_source='feedback', mode='fixed', fixed_f_hz=0.0, fixed_s_max_mps=1.0)
        cls.rails = RailPowersPublisher()
        cls.pose = fx.PosePublisher()
        cls.move_base = fx.FakeMoveBase()

    @classmethod
    def tearDownClass(cls):
        fx.close_world((cls.move_base, cls.pose, cls.rails), (cls.node, cls.standin), cls.observer, cls.tmp)

    def test_each_rail_takes_its_name_and_a_malformed_message_is_counted_not_integrated(self):
        self.move_base.send_goal('r1')
        fx.wait_for(lambda: self.observer.status and self.observer.status.task_id == 'r1', 5.0, 'task r1')
        time.sleep(1.0)
        self.rails.send(['cpu', 'gpu'], [1000.0])   # two names, one power
        values = fx.wait_for(
            lambda: self.observer.diagnostic('Power rails')
            and self.observer.diagnostic('Power rails')[2].get('gpu dropped invalid') == '1'
            and self.observer.diagnostic('Power rails')[2], 5.0, 'the invalid counter in /diagnostics')
        self.assertEqual(values['cpu dropped invalid'], '1')
        self.assertNotIn('fan dropped invalid', values)
        fx.wait_for(lambda: '/power/rails: 2 names but 1 powers' in self.node.output(), 5.0, 'the warning')
        time.sleep(1.0)
        self.move_base.finish('r1', GoalStatus.SUCCEEDED)
        record = fx.wait_for(lambda: fx.ledger(self.tmp) and fx.ledger(self.tmp)[-1], 5.0, 'the r1 ledger line')
        self.assertEqual(sorted(record['rails']), ['cpu', 'gpu'])
        self.assertEqual(record['rails']['gpu']['dropped_invalid'], 1)
        # Had the fan been metered the energy would be some 7 times more; had the bad message's 1000 W
        # been taken for cpu, some 50 J (1000 W x one 0.05 s period) more.
        self.assertAlmostEqual(record['energy_j'], METERED_W * record['duration_s'], delta=METERED_W * 0.3)


if __name__ == '__main__':
    rospy.init_node('pecc_test')
    rostest.rosrun('pecc_ros1', 'pecc_rail_powers', TestRailPowers)
