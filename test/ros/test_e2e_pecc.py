#!/usr/bin/env python3
"""rostest end to end: pecc_node (pecc_delta, cpufreq backend) manages a task on sim_agr (e2e_pecc.test).

Asserts that the task is managed through the real interfaces: each decision reaches the DWA stand-in
(max_vel_x = max_vel_trans = s_max) and the sim's cpufreq tree (its effective frequency = f), the robot
then runs at that pair, pecc_delta re-decides, and the ledger line's energy, measured from the sim's
noisy rails, is within 2 % of the simulator's ground truth for the task.
"""
import functools
import json
import math
import threading
import unittest

import actionlib
import rospy
import rostest
from actionlib_msgs.msg import GoalStatus
from dynamic_reconfigure.client import Client
from move_base_msgs.msg import MoveBaseAction, MoveBaseGoal
from nav_msgs.msg import Odometry
from std_msgs.msg import String

from pecc_ros1.testing import fake_sysfs
from pecc_ros1.msg import PeccStatus
from pecc_ros1.ros.sim.demo_client import read_ledger_record, wait_until_metering
from pecc_ros1.sim.routes import get_route
from pecc_ros1.srv import SetBudget
import waiting

ROUTE = 'RS'
BUDGET_J = 2600.0
DELTA_S = 10.0


wait_for = functools.partial(waiting.wait_for, period_s=0.02)


class EndToEndTest(unittest.TestCase):
    def setUp(self):
        self.lock = threading.Lock()
        self.statuses = []
        self.speeds = []
        self.tasks = {}
        rospy.Subscriber('/pecc/status', PeccStatus, self._on_status, queue_size=50)
        rospy.Subscriber('/odom', Odometry, self._on_odom, queue_size=50)
        rospy.Subscriber('/sim_agr/last_task', String, self._on_task, queue_size=5)
        wait_for(lambda: rospy.get_time() > 0.0, 30.0, 'the sim clock')
        self.move_base = actionlib.SimpleActionClient('move_base', MoveBaseAction)
        self.assertTrue(self.move_base.wait_for_server(rospy.Duration(30.0)), 'move_base')
        rospy.wait_for_service('/pecc/set_budget', timeout=30.0)
        self.pecc = Client('/pecc', timeout=30.0)
        self.dwa = Client('/move_base/DWAPlannerROS', timeout=30.0)
        self.cpu_root = rospy.get_param('/sim_agr/cpufreq_root')
        self.ledger_path = rospy.get_param('~ledger_path')
        wait_until_metering('/pecc', 60.0)  # every rail connected before the task starts

    def _on_status(self, message):
        with self.lock:
            self.statuses.append((rospy.get_time(), message.task_active, message.f_hz, message.s_max_mps))

    def _on_odom(self, message):
        with self.lock:
            self.speeds.append((message.header.stamp.to_sec(), message.twist.twist.linear.x))

    def _on_task(self, message):
        task = json.loads(message.data)
        with self.lock:
            self.tasks[task['task_id']] = task

    def applied_pair(self):
        """(cap from the DWA server, frequency the cpufreq tree pins)."""
        config = self.dwa.get_configuration(timeout=5.0)
        return min(config['max_vel_x'], config['max_vel_trans']), fake_sysfs.effective_frequency_hz(self.cpu_root)

    def test_pecc_delta_manages_a_task_on_the_simulated_agr(self):
        self.pecc.update_configuration({'mode': 'pecc_delta', 'delta': DELTA_S, 'rd_des': 0.5})
        response = rospy.ServiceProxy('/pecc/set_budget', SetBudget)(BUDGET_J)
        self.assertTrue(response.success, response.message)
        goal = MoveBaseGoal()
        goal.target_pose.header.frame_id = 'map'
        goal.target_pose.header.stamp = rospy.Time.now()
        goal.target_pose.pose.position.x, goal.target_pose.pose.position.y = get_route(ROUTE).waypoints_xy_m[-1]
        goal.target_pose.pose.orientation.w = 1.0
        self.move_base.send_goal(goal)
        goal_id = self.move_base.gh.comm_state_machine.action_goal.goal_id.id

        # the first decision reaches DWA and the cpufreq tree, and the robot runs at its cap
        def decided():
            with self.lock:
                return next(((f, s) for _, active, f, s in self.statuses if active and math.isfinite(f)), None)
        f_hz, s_max_mps = wait_for(decided, 30.0, 'a decision on /pecc/status')

        def applied():
            cap, tree_f = self.applied_pair()
            return (cap, tree_f) if abs(cap - s_max_mps) < 1e-6 and abs(tree_f - f_hz) < 1.0 else None
        cap_mps, tree_f_hz = wait_for(applied, 10.0, 'the pair on DWA and the cpufreq tree')
        decided_s = rospy.get_time()
        self.assertTrue(self.move_base.wait_for_result(rospy.Duration(600.0)))
        self.assertEqual(self.move_base.get_state(), GoalStatus.SUCCEEDED)
        task = wait_for(lambda: self.tasks.get(goal_id), 10.0, 'the sim\'s task summary')
        record = wait_for(lambda: read_ledger_record(self.ledger_path, goal_id), 10.0, 'the ledger line')

        with self.lock:
            speeds = [speed for stamp, speed in self.speeds if decided_s + 0.5 <= stamp <= task['end_stamp_s']]
        caps = [decision['s_max_mps'] for decision in record['decisions']]
        self.assertLessEqual(max(speeds), max(caps) + 1e-6)
        self.assertEqual(record['outcome'], 'succeeded')
        self.assertEqual(record['mode'], 'pecc_delta')
        self.assertAlmostEqual(record['budget_j'], BUDGET_J)
        # pecc_delta decides at the start and re-decides every delta seconds (the ledger lists the changes)
        self.assertGreater(task['duration_s'], 3.0 * DELTA_S)
        self.assertGreaterEqual(len(record['decisions']), 2)
        self.assertTrue(all(entry['redecision'] for entry in record['decisions'][1:]))
        self.assertAlmostEqual(record['decisions'][0]['f_hz'], f_hz)
        # the last decision is what DWA and the tree hold at the end (the node restores only at shutdown)
        final_cap_mps, final_f_hz = self.applied_pair()
        self.assertAlmostEqual(final_cap_mps, record['decisions'][-1]['s_max_mps'], places=6)
        self.assertAlmostEqual(final_f_hz, record['decisions'][-1]['f_hz'], delta=1.0)
        # metering from the sim's noisy 50 Hz rails: within 2 % of the ground truth, same duration
        self.assertAlmostEqual(record['energy_j'], task['true_energy_j'], delta=0.02 * task['true_energy_j'])
        self.assertAlmostEqual(record['duration_s'], task['duration_s'], delta=0.5)
        self.assertEqual(record['estimated_energy_j'], 0.0)   # no rail went stale: all of it was measured
        self.assertEqual(sum(counts['stale_periods'] for counts in record['rails'].values()), 0)
        rospy.loginfo('e2e: %d decisions, first %.4g GHz / %.2f m/s (DWA %.2f, tree %.4g GHz); ledger %.1f J vs '
                      'true %.1f J; %.1f s', len(record['decisions']), f_hz / 1e9, s_max_mps, cap_mps,
                      tree_f_hz / 1e9, record['energy_j'], task['true_energy_j'], task['duration_s'])


if __name__ == '__main__':
    rospy.init_node('e2e_pecc_test')
    rostest.rosrun('pecc_ros1', 'e2e_pecc', EndToEndTest)
