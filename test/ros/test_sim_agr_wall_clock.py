#!/usr/bin/env python3
"""rostest: sim_agr on the wall clock (test/ros/sim_agr_wall_clock.test: ~wall_clock true, speed-up 1).

No /clock is published; /odom, /tf and /ina_publisher/rails are stamped with the wall time of their
step, as a robot's drivers stamp theirs; a goal is driven as under sim time.
"""
import functools
import math
import threading
import time
import unittest

import actionlib
import rosgraph
import rospy
import rostest
from actionlib_msgs.msg import GoalStatus
from move_base_msgs.msg import MoveBaseAction, MoveBaseGoal
from nav_msgs.msg import Odometry

from pecc_ros1.ros.robot.rail_topics import rail_powers_class
from pecc_ros1.sim.routes import get_route
import waiting

wait_for = functools.partial(waiting.wait_for, period_s=0.02)
STAMP_TOLERANCE_S = 0.5  # a stamp this far from the wall time of arrival is not on the wall clock


class Arrivals(object):
    """(wall time of arrival, header stamp) of each message on a topic."""

    def __init__(self, topic, message_class):
        self.lock = threading.Lock()
        self.items = []
        self.last = None
        rospy.Subscriber(topic, message_class, self._on_message, queue_size=50)

    def _on_message(self, msg):
        with self.lock:
            self.items.append((time.time(), msg.header.stamp.to_sec()))
            self.last = msg

    def count(self):
        with self.lock:
            return len(self.items)

    def since(self, start):
        with self.lock:
            return list(self.items[start:])


class SimAgrWallClockTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.odom = Arrivals('/odom', Odometry)
        cls.rails = Arrivals('/ina_publisher/rails', rail_powers_class())
        wait_for(lambda: cls.odom.count() and cls.rails.count(), 30.0, 'odometry and rails')

    def test_no_clock_is_published(self):
        publishers = dict(rosgraph.Master('/test').getSystemState()[0])
        self.assertIn('/sim_agr', publishers.get('/odom', []))
        self.assertNotIn('/clock', publishers)
        self.assertFalse(rospy.get_param('/use_sim_time'))

    def test_stamps_are_the_wall_time_of_their_step(self):
        for name, arrivals in (('/odom', self.odom), ('/ina_publisher/rails', self.rails)):
            start = arrivals.count()
            wait_for(lambda: arrivals.count() >= start + 20, 10.0, '20 messages on %s' % name)
            items = arrivals.since(start)
            late_s = sorted(arrival - stamp for arrival, stamp in items)
            self.assertLess(abs(late_s[len(late_s) // 2]), STAMP_TOLERANCE_S, '%s: %s' % (name, late_s))
            stamps = [stamp for _arrival, stamp in items]
            self.assertEqual(stamps, sorted(stamps), name)
            wall_span_s = items[-1][0] - items[0][0]
            self.assertAlmostEqual(stamps[-1] - stamps[0], wall_span_s, delta=0.2 + 0.1 * wall_span_s)

    def test_a_goal_is_driven(self):
        client = actionlib.SimpleActionClient('move_base', MoveBaseAction)
        self.assertTrue(client.wait_for_server(rospy.Duration(30.0)), 'move_base action server')
        (x0, y0), (x1, y1) = get_route('RS').waypoints_xy_m[:2]
        along = 1.5 / math.hypot(x1 - x0, y1 - y0)
        goal = MoveBaseGoal()
        goal.target_pose.header.frame_id = 'map'
        goal.target_pose.header.stamp = rospy.Time.now()
        goal.target_pose.pose.position.x = x0 + along * (x1 - x0)
        goal.target_pose.pose.position.y = y0 + along * (y1 - y0)
        goal.target_pose.pose.orientation.w = 1.0
        client.send_goal(goal)
        self.assertTrue(client.wait_for_result(rospy.Duration(60.0)), 'no result')
        self.assertEqual(client.get_state(), GoalStatus.SUCCEEDED)
        position = self.odom.last.pose.pose.position
        self.assertLess(math.hypot(position.x - goal.target_pose.pose.position.x,
                                   position.y - goal.target_pose.pose.position.y), 0.6)


if __name__ == '__main__':
    rospy.init_node('test_sim_agr_wall_clock')
    rostest.rosrun('pecc_ros1', 'sim_agr_wall_clock', SimAgrWallClockTest)
