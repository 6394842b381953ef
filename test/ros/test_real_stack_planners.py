#!/usr/bin/env python3
"""rostest on the real move_base with the other planners (real_stack_planners.test): GlobalPlanner as the
global planner (its plan on /move_base/GlobalPlanner/plan) and TrajectoryPlannerROS as the local one
(only max_vel_x bounds its speed). RS, seed 9, start to the second corner.

1. pecc_node's cap is TrajectoryPlannerROS's max_vel_x (it has no max_vel_trans), and the robot's speed
   keeps below it after a control cycle, the model latency and the drive's ramp;
2. d_r follows GlobalPlanner's plan, from its own topic: it starts at a plan's length from the start and
   ends within a metre of the goal.
"""
import math
import unittest

import rospy
import rostest

from pecc_ros1.ros.sim.demo_client import read_ledger_record
from pecc_ros1.sim import compute
from pecc_ros1.sim.params import DEFAULT_PARAMS
from pecc_ros1.sim.routes import get_route
import pecc_fixtures as fx
import real_stack_fixtures as rs

ROUTE = get_route('RS')
GOAL_XY = tuple(float(value) for value in ROUTE.waypoints_xy_m[2])
FIXED_F_HZ = 2265.6e6
CAP_MPS = 0.72
SLACK_S = 0.2


class RealStackPlannersTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.world = rs.RealStackObserver(plan_topic='/move_base/GlobalPlanner/plan',
                                         planner_server='/move_base/TrajectoryPlannerROS')
        cls.pecc = rs.wait_for_pecc()
        cls.ledger_path = rospy.get_param('/pecc/ledger_path')

    def test_1_trajectory_planner_takes_the_cap_on_max_vel_x_and_d_r_follows_global_planner(self):
        world = self.world
        self.pecc.update_configuration({'mode': 'fixed', 'fixed_f_hz': FIXED_F_HZ, 'fixed_s_max_mps': CAP_MPS})
        outcome, start_s, end_s = world.drive(GOAL_XY)
        self.assertEqual(outcome, 'succeeded')
        config = world.planner().get_configuration(timeout=10.0)
        self.assertEqual(config['max_vel_x'], CAP_MPS)
        self.assertNotIn('max_vel_trans', config)
        truth = world.sim_task(start_s)
        record = read_ledger_record(self.ledger_path, truth['task_id'])
        fx.wait_for(lambda: read_ledger_record(self.ledger_path, truth['task_id']) is not None, 30.0, 'the ledger')
        record = read_ledger_record(self.ledger_path, truth['task_id'])
        self.assertAlmostEqual(record['energy_j'], truth['true_energy_j'], delta=0.02 * truth['true_energy_j'])
        settle_s = 1.0 / rs.CONTROLLER_FREQUENCY_HZ + compute.nominal_latency_s(FIXED_F_HZ, 1.0) + \
            1.0 / DEFAULT_PARAMS.acc_lim_mps2 + SLACK_S
        speeds = [speed for _stamp, _x, _y, speed in world.odom_between(start_s + settle_s, end_s)]
        self.assertLessEqual(max(speeds), CAP_MPS + 0.02)
        self.assertGreater(max(speeds), 0.8 * CAP_MPS)
        plans = [points for arrival, _stamp, points in world.plans if start_s <= arrival <= end_s]
        self.assertTrue(plans, 'GlobalPlanner published on its own topic')
        statuses = [status for status in world.statuses_between(start_s, end_s)
                    if status.task_active and math.isfinite(status.remaining_distance_m)]
        # The first d_r is a plan's length from the start: one of those come so far (the first status may
        # follow a replan; the plan may reach this test a moment after pecc_node).
        first = statuses[0]
        lengths_m = world.plan_lengths_before_m(first.header.stamp.to_sec() + 1.0, start_s)   # (ours may lag)
        driven_m = world.driven_m(start_s, first.header.stamp.to_sec())
        self.assertTrue(any(abs(first.remaining_distance_m + driven_m - length_m) < 0.05 * length_m
                            for length_m in lengths_m), (first.remaining_distance_m, driven_m, lengths_m))
        # (d_r between two plans against odom: real_stack_dwa; here no stretch between two of GlobalPlanner's
        # plans held two of pecc_node's statuses clear of a replan, in the one run that tried.)
        self.assertLess(statuses[-1].remaining_distance_m, 1.0)


if __name__ == '__main__':
    rospy.init_node('test_real_stack_planners')
    rostest.rosrun('pecc_ros1', 'real_stack_planners', RealStackPlannersTest)
