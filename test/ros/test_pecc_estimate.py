#!/usr/bin/env python3
"""rostest: pecc_node's ~estimate with sim_agr's make_plan (pecc_estimate.test).

Idle, the goal of route RS is priced on make_plan's path, with the core's estimate_task (one model);
a budget below the least energy is insufficient and says the least budget. During the task, its own
goal is priced on the plan in force with PECC-cal's learnt model, and another goal is refused the way
move_base refuses make_plan while it has a goal. pecc_estimate prints the same as JSON.
"""
import functools
import json
import math
import os
import subprocess
import unittest

import actionlib
import rospy
import rostest
from move_base_msgs.msg import MoveBaseAction, MoveBaseGoal
from nav_msgs.srv import GetPlan, GetPlanRequest

from pecc_ros1.estimate import SOURCE_PRIOR, SOURCE_TASK, estimate_task
from pecc_ros1.policy import Settings
from pecc_ros1.profile import Profile
from pecc_ros1.ros.sim.demo_client import wait_until_metering
from pecc_ros1.ros.sim.make_plan import REFUSAL
from pecc_ros1.sim.routes import get_route
from pecc_ros1.sim.session import route_goal_xy
from pecc_ros1.srv import EstimateTask, EstimateTaskRequest
import pecc_fixtures as fx
import waiting

wait_for = functools.partial(waiting.wait_for, period_s=0.05)
ROUTE = get_route('RS')


class EstimateTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        wait_for(lambda: rospy.get_time() > 0.0, 30.0, 'the sim clock')
        rospy.wait_for_service('/pecc/estimate', timeout=60.0)
        rospy.wait_for_service('/move_base/make_plan', timeout=60.0)
        cls.estimate = rospy.ServiceProxy('/pecc/estimate', EstimateTask)
        cls.profile = Profile.from_csv(rospy.get_param('~profile'))
        wait_until_metering('/pecc', 60.0)

    def ask(self, x_m, y_m, budget_j=0.0, rd_des_m=0.0):
        request = EstimateTaskRequest(goal=fx.pose_stamped(x_m, y_m), rd_des_m=rd_des_m, budget_j=budget_j)
        return self.estimate(request)

    def test_1_idle_the_route_is_priced_on_make_plans_path_by_the_core(self):
        goal_xy = route_goal_xy(ROUTE)
        answer = self.ask(goal_xy[0], goal_xy[1], budget_j=3000.0)
        self.assertTrue(answer.success, answer.message)
        self.assertFalse(answer.used_plan_in_force)
        self.assertEqual(answer.model, SOURCE_PRIOR)
        self.assertAlmostEqual(answer.plan_length_m, ROUTE.length_m, delta=0.01 * ROUTE.length_m)
        rd_des_m = rospy.get_param('/pecc/rd_des')
        core = estimate_task(self.profile, Settings(mode='pecc_cal', rd_des_m=rd_des_m), answer.plan_length_m, 3000.0)
        self.assertAlmostEqual(answer.ee_energy_j, core.ee.energy_j, places=6)
        self.assertAlmostEqual(answer.ee_time_s, core.ee.time_s, places=6)
        self.assertAlmostEqual(answer.fastest_time_s, core.fastest.time_s, places=6)
        self.assertAlmostEqual(answer.cal_time_s, core.cal_time_s, places=6)
        self.assertEqual(len(answer.pareto_time_s), len(core.pareto))
        self.assertLess(answer.fastest_time_s, answer.ee_time_s)
        low = self.ask(goal_xy[0], goal_xy[1], budget_j=0.5 * answer.ee_energy_j)
        self.assertTrue(low.success and low.budget_insufficient, low.message)
        self.assertAlmostEqual(low.least_budget_j, answer.pareto_energy_j[-1], places=6)
        self.assertTrue(math.isnan(low.battery_available_j) and not low.battery_insufficient)

    def test_2_the_command_line_prints_it(self):
        goal_xy = route_goal_xy(ROUTE)
        output = subprocess.check_output(['rosrun', 'pecc_ros1', 'pecc_estimate', str(goal_xy[0]), str(goal_xy[1]),
                                          '--budget', '2500', '--json'], env=dict(os.environ), timeout=60)
        answer = json.loads(output.decode('utf-8'))
        self.assertTrue(answer['success'], answer['message'])
        self.assertEqual(answer['budget_j'], 2500.0)
        self.assertAlmostEqual(answer['plan_length_m'], ROUTE.length_m, delta=0.01 * ROUTE.length_m)
        text = subprocess.check_output(['rosrun', 'pecc_ros1', 'pecc_estimate', str(goal_xy[0]), str(goal_xy[1]),
                                        '--budget', '2500'], timeout=60).decode('utf-8')
        self.assertIn('budget 2500 J: PECC-cal ', text)

    def test_3_during_the_task_own_goal_on_the_plan_in_force_another_refused(self):
        goal_xy = route_goal_xy(ROUTE)
        move_base = actionlib.SimpleActionClient('move_base', MoveBaseAction)
        self.assertTrue(move_base.wait_for_server(rospy.Duration(30.0)))
        move_base.send_goal(MoveBaseGoal(target_pose=fx.pose_stamped(goal_xy[0], goal_xy[1])))
        started_s = rospy.get_time()
        wait_for(lambda: rospy.get_time() > started_s + 15.0, 60.0, '15 s of the task')
        own = self.ask(goal_xy[0], goal_xy[1], budget_j=2500.0)
        self.assertTrue(own.success, own.message)
        self.assertTrue(own.used_plan_in_force)
        self.assertEqual(own.model, SOURCE_TASK)
        self.assertLess(own.plan_length_m, ROUTE.length_m - 5.0)
        other = self.ask(0.0, 3.0)
        self.assertFalse(other.success)
        self.assertIn('cannot plan now', other.message)
        self.assertIn(REFUSAL, other.message)
        make_plan = rospy.ServiceProxy('/move_base/make_plan', GetPlan)
        with self.assertRaises(rospy.ServiceException) as caught:
            make_plan(GetPlanRequest(start=fx.pose_stamped(0.0, 0.0), goal=fx.pose_stamped(0.0, 3.0)))
        self.assertIn(REFUSAL, str(caught.exception))
        move_base.cancel_all_goals()

    def test_4_after_a_task_the_idle_price_uses_the_power_ratio_it_measured(self):
        # test_3's task drove 15 s with PECC-cal: pecc_node carries the power ratio it measured (the sim
        # draws a few tenths of a percent more than the reference profile) into the next prices.
        key = 'power / profile, carried to the next task'
        observer = fx.Observer()
        try:
            values = wait_for(lambda: observer.diagnostic('Control loop')
                              and int(observer.diagnostic('Control loop')[2]['tasks finished']) >= 1
                              and observer.diagnostic('Control loop')[2], 30.0, 'test_3\'s task finished')
            carried = float(values[key])
        finally:
            observer.close()
        self.assertNotEqual(carried, 1.0, 'a 15 s PECC-cal task measures the robot')
        self.assertLess(abs(carried - 1.0), 0.05)
        goal_xy = route_goal_xy(ROUTE)
        answer = self.ask(goal_xy[0], goal_xy[1], budget_j=3000.0)
        self.assertTrue(answer.success, answer.message)
        rd_des_m = rospy.get_param('/pecc/rd_des')
        settings = Settings(mode='pecc_cal', rd_des_m=rd_des_m)
        core = estimate_task(self.profile, settings, answer.plan_length_m, 3000.0, power_ratio_prior=carried)
        self.assertAlmostEqual(answer.ee_energy_j / core.ee.energy_j, 1.0, delta=1e-4)
        self.assertAlmostEqual(answer.ee_time_s, core.ee.time_s, places=6)


if __name__ == '__main__':
    rospy.init_node('test_pecc_estimate')
    rostest.rosrun('pecc_ros1', 'pecc_estimate', EstimateTest)
