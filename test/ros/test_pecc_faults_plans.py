#!/usr/bin/env python3
"""rostest: a plan counts for a task only when it arrived after its goal and ends at the goal.

A make_plan query's plan before the goal, another one during the task, and the previous task's second
copy arriving after its result are ignored and counted (/diagnostics 'Plan and pose'), also when the goal
is heard only after its task started (status first); pecc0 decides on
the task's own d_r. Each planning cycle published as the real NavfnROS does (the second copy with the goal
pose appended: n+1 poses, same stamp) counts once in the ledger's plans and is read once.
"""
import copy
import math
import time
import unittest

import rospy
import rostest
from actionlib_msgs.msg import GoalStatus
from geometry_msgs.msg import PoseStamped

import pecc_fixtures as fx


def with_goal_appended(plan):
    """NavfnROS's second copy of a plan: the goal pose appended, the same stamp."""
    second = copy.deepcopy(plan)
    goal = PoseStamped()
    goal.header = plan.poses[-1].header
    goal.pose = copy.deepcopy(plan.poses[-1].pose)
    goal.pose.position.x += 0.02  # the goal itself, a little beyond the last cell's centre
    second.poses.append(goal)
    return second


class TestStalePlans(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp, cls.observer, cls.standin, cls.node = fx.start_world(pose_source='feedback', mode='pecc0')
        cls.rails = fx.RailPublisher()
        cls.pose = fx.PosePublisher()
        cls.move_base = fx.FakeMoveBase()

    @classmethod
    def tearDownClass(cls):
        fx.close_world((cls.move_base, cls.pose, cls.rails), (cls.node, cls.standin), cls.observer, cls.tmp)

    def decisions_for(self, goal_id):
        return self.observer.rosout_lines(containing='task %s: Decision(' % goal_id)

    def plan_values(self):
        return fx.wait_for(lambda: self.observer.diagnostic('Plan and pose')
                           and self.observer.diagnostic('Plan and pose')[2], 5.0, 'Plan and pose')

    def wait_ignored(self, count):
        return fx.wait_for(lambda: self.plan_values().get('plans ignored (not for the task)') == str(count)
                           and self.plan_values(), 5.0, '%d plan(s) ignored' % count)

    def test_1_a_query_plan_before_the_goal_and_one_during_the_task_are_ignored(self):
        self.move_base.publish_plan(fx.straight_plan(20.0))  # a make_plan query to 20 m, before the goal
        time.sleep(0.5)
        self.move_base.send_goal('q1', x_m=10.0, plan=False)
        fx.wait_for(lambda: self.observer.status and self.observer.status.task_id == 'q1', 5.0, 'task q1')
        values = self.wait_ignored(1)
        self.assertIn('received before the goal was sent', values['last plan ignored'])
        time.sleep(0.5)
        self.assertEqual(self.decisions_for('q1'), [], 'no d_r, no decision: the 20 m plan is not q1\'s')
        self.move_base.publish_plan(fx.straight_plan(10.0))
        fx.wait_for(lambda: self.decisions_for('q1'), 5.0, 'q1 decided on its own plan')
        fx.wait_for(lambda: fx.close(self.observer.status.remaining_distance_m, 10.0), 5.0, 'd_r = 10 m')
        self.move_base.publish_plan(fx.straight_plan(20.0))  # another query while q1 drives
        values = self.wait_ignored(2)
        self.assertIn('not at the goal (10.00, 0.00)', values['last plan ignored'])
        time.sleep(0.5)
        self.assertAlmostEqual(self.observer.status.remaining_distance_m, 10.0, places=6)
        self.move_base.finish('q1', GoalStatus.SUCCEEDED)
        record = fx.wait_for(lambda: len(fx.ledger(self.tmp)) == 1 and fx.ledger(self.tmp)[-1], 5.0, 'q1 ledger')
        self.assertEqual(record['initial_plan_length_m'], 10.0)
        self.assertEqual(record['plans'], 1)

    def test_2_navfn_copies_count_once_per_planning_cycle(self):
        self.move_base.send_goal('q2', x_m=10.0, plan=False)
        fx.wait_for(lambda: self.observer.status and self.observer.status.task_id == 'q2', 5.0, 'task q2')
        repeats = int(self.plan_values()['plan repeats skipped'])
        for length_m in (10.0, 10.0, 10.0):  # three planning cycles, each published twice as NavfnROS does
            plan = fx.straight_plan(length_m)
            self.move_base.plan_pub.publish(plan)
            self.move_base.plan_pub.publish(with_goal_appended(plan))
            time.sleep(0.3)
        fx.wait_for(lambda: self.plan_values()['plan repeats skipped'] == str(repeats + 3), 5.0, 'three repeats')
        self.move_base.finish('q2', GoalStatus.SUCCEEDED)
        record = fx.wait_for(lambda: len(fx.ledger(self.tmp)) == 2 and fx.ledger(self.tmp)[-1], 5.0, 'q2 ledger')
        self.assertLessEqual(record['plans'], 3, 'one per planning cycle, never one per copy')
        self.assertGreaterEqual(record['plans'], 1)

    def test_3_the_last_tasks_late_copy_is_not_the_next_tasks_plan(self):
        self.move_base.send_goal('q3', x_m=10.0, plan=False)
        fx.wait_for(lambda: self.observer.status and self.observer.status.task_id == 'q3', 5.0, 'task q3')
        plan = fx.straight_plan(10.0)
        self.move_base.plan_pub.publish(plan)
        fx.wait_for(lambda: self.decisions_for('q3'), 5.0, 'the q3 decision')
        self.move_base.finish('q3', GoalStatus.SUCCEEDED)
        fx.wait_for(lambda: len(fx.ledger(self.tmp)) == 3, 5.0, 'q3 ledger')
        self.move_base.plan_pub.publish(with_goal_appended(plan))  # q3's second copy, after its result
        late = copy.deepcopy(plan)
        late.header.stamp = rospy.Time.now()  # and a late replan of q3 (a new cycle) after its result
        self.move_base.plan_pub.publish(late)
        time.sleep(0.5)
        ignored = int(self.plan_values()['plans ignored (not for the task)'])
        self.move_base.send_goal('q4', x_m=5.0, plan=False)
        fx.wait_for(lambda: self.observer.status and self.observer.status.task_id == 'q4', 5.0, 'task q4')
        self.wait_ignored(ignored + 1)
        time.sleep(0.5)
        self.assertEqual(self.decisions_for('q4'), [])
        self.assertTrue(math.isnan(self.observer.status.remaining_distance_m), 'q4 has no plan of its own yet')
        self.move_base.publish_plan(fx.straight_plan(5.0))
        fx.wait_for(lambda: self.decisions_for('q4'), 5.0, 'q4 decided on its own plan')
        fx.wait_for(lambda: fx.close(self.observer.status.remaining_distance_m, 5.0), 5.0, 'd_r = 5 m')
        self.move_base.finish('q4', GoalStatus.SUCCEEDED)

    def test_4_a_goal_heard_after_its_task_started_still_screens_the_plans(self):
        # /status and /goal come on connections of their own: here the task starts before its goal is heard.
        gid = self.move_base.send_goal('q5', x_m=8.0, plan=False, goal_msg=False)
        fx.wait_for(lambda: self.observer.status and self.observer.status.task_id == 'q5', 5.0, 'task q5')
        ignored = int(self.plan_values()['plans ignored (not for the task)'])
        self.move_base.publish_goal(gid, 8.0)
        fx.wait_for(lambda: self.observer.rosout_lines(containing='goal q5 sent to move_base'), 5.0, 'q5 heard')
        self.move_base.publish_plan(fx.straight_plan(20.0))  # a make_plan query while q5 drives
        values = self.wait_ignored(ignored + 1)
        self.assertIn('not at the goal (8.00, 0.00)', values['last plan ignored'])
        self.move_base.publish_plan(fx.straight_plan(8.0))
        fx.wait_for(lambda: self.decisions_for('q5'), 5.0, 'q5 decided on its own plan')
        fx.wait_for(lambda: fx.close(self.observer.status.remaining_distance_m, 8.0), 5.0, 'd_r = 8 m')
        self.move_base.finish('q5', GoalStatus.SUCCEEDED)


if __name__ == '__main__':
    rospy.init_node('pecc_test')
    rostest.rosrun('pecc_ros1', 'pecc_faults_plans', TestStalePlans)
