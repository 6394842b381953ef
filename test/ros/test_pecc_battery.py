#!/usr/bin/env python3
"""rostest: budgets from the battery (pecc_battery.test).

pecc_node (budget_source battery, 40 Wh reserve, 4 tasks per charge) reads the battery this test
publishes: a task gets (charge x voltage - reserve) / 4; ~set_budget still wins; bad messages are
dropped and counted on /diagnostics; a silent battery gives the tunable budget; a task that needs more
than the battery has left is flagged on ~status and by ~estimate. sim_agr's own /battery_state follows
its true energy.
"""
import functools
import math
import threading
import unittest

import actionlib
import rospy
import rostest
from actionlib_msgs.msg import GoalStatus
from diagnostic_msgs.msg import DiagnosticArray
from move_base_msgs.msg import MoveBaseAction, MoveBaseGoal
from sensor_msgs.msg import BatteryState

from pecc_ros1.msg import PeccStatus
from pecc_ros1.ros.sim.demo_client import wait_until_metering
from pecc_ros1.sim.routes import get_route
from pecc_ros1.sim.session import route_goal_xy
from pecc_ros1.srv import EstimateTask, EstimateTaskRequest, SetBudget
import pecc_fixtures as fx
import waiting

wait_for = functools.partial(waiting.wait_for, period_s=0.05)
GOAL_XY = route_goal_xy(get_route('RS'))
NAN = float('nan')


def battery(voltage_v, charge_ah, percentage=NAN, capacity_ah=20.0):
    msg = BatteryState(voltage=voltage_v, charge=charge_ah, capacity=capacity_ah, design_capacity=capacity_ah,
                       percentage=percentage, current=NAN, temperature=NAN, present=True)
    msg.header.stamp = rospy.Time.now()
    return msg


class BatteryTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.lock = threading.Lock()
        cls.status = None
        cls.diagnostics = {}
        cls.sim_batteries = []
        wait_for(lambda: rospy.get_time() > 0.0, 30.0, 'the sim clock')
        rospy.Subscriber('/pecc/status', PeccStatus, cls._on_status, queue_size=10)
        rospy.Subscriber('/diagnostics', DiagnosticArray, cls._on_diagnostics, queue_size=10)
        rospy.Subscriber('/battery_state', BatteryState, cls._on_sim_battery, queue_size=10)
        cls.battery_pub = rospy.Publisher('/test_battery', BatteryState, queue_size=10)
        cls.move_base = actionlib.SimpleActionClient('move_base', MoveBaseAction)
        assert cls.move_base.wait_for_server(rospy.Duration(30.0))
        rospy.wait_for_service('/pecc/estimate', timeout=60.0)
        wait_until_metering('/pecc', 60.0)
        wait_for(lambda: cls.battery_pub.get_num_connections() > 0, 30.0, 'pecc_node on /test_battery')

    @classmethod
    def _on_status(cls, msg):
        with cls.lock:
            cls.status = msg

    @classmethod
    def _on_diagnostics(cls, msg):
        with cls.lock:
            for status in msg.status:
                cls.diagnostics[status.name] = (status.level, status.message,
                                                dict((kv.key, kv.value) for kv in status.values))

    @classmethod
    def _on_sim_battery(cls, msg):
        with cls.lock:
            cls.sim_batteries.append(msg)

    def battery_diagnostics(self):
        with self.lock:
            return self.diagnostics.get('pecc: Battery')

    def run_task(self, while_active=None):
        """Start a task on RS; its ~status once its plan is known; while_active() is called before the
        task is cancelled."""
        self.move_base.send_goal(MoveBaseGoal(target_pose=fx.pose_stamped(*GOAL_XY)))
        status = wait_for(lambda: self.status if self.status.task_active and math.isfinite(
            self.status.remaining_distance_m) and self.status.energy_consumed_j > 0 else None, 30.0, 'the task')
        with self.lock:
            type(self).status = None  # the class's: the callbacks write there
        status = wait_for(lambda: self.status, 10.0, 'a status after the plan')
        if while_active is not None:
            while_active()
        self.move_base.cancel_all_goals()
        wait_for(lambda: self.move_base.get_state() not in (GoalStatus.ACTIVE, GoalStatus.PENDING), 30.0, 'the cancel')
        wait_for(lambda: self.status is not None and not self.status.task_active, 30.0, 'the task to end')
        return status

    def publish_until_accepted(self, msg, accepted_before):
        self.battery_pub.publish(msg)
        wait_for(lambda: int(self.battery_diagnostics()[2]['readings accepted']) > accepted_before, 20.0,
                 'the reading accepted')

    def accepted(self):
        diagnostics = wait_for(self.battery_diagnostics, 20.0, 'the battery diagnostics')
        return int(diagnostics[2]['readings accepted'])

    def test_1_a_task_gets_what_is_left_above_the_reserve_over_the_tasks_per_charge(self):
        self.publish_until_accepted(battery(25.0, 10.0), self.accepted())
        expected_j = (250.0 - 40.0) * 3600.0 / 4.0
        status = self.run_task()
        self.assertAlmostEqual(status.budget_j, expected_j, places=3)
        self.assertAlmostEqual(status.battery_available_j, (250.0 - 40.0) * 3600.0, places=3)
        self.assertFalse(status.battery_insufficient)

    def test_2_a_budget_sent_on_set_budget_still_wins(self):
        self.publish_until_accepted(battery(25.0, 10.0), self.accepted())
        self.assertTrue(rospy.ServiceProxy('/pecc/set_budget', SetBudget)(1234.0).success)
        self.assertAlmostEqual(self.run_task().budget_j, 1234.0, places=6)

    def test_3_bad_messages_are_dropped_and_counted_and_silence_falls_back(self):
        self.publish_until_accepted(battery(25.0, 10.0), self.accepted())
        before = int(self.battery_diagnostics()[2]['readings dropped'])
        for msg in (battery(NAN, 10.0), battery(0.0, 10.0), battery(25.0, NAN, percentage=1.5)):
            self.battery_pub.publish(msg)
        diagnostics = wait_for(lambda: int(self.battery_diagnostics()[2]['readings dropped']) >= before + 3
                               and self.battery_diagnostics(), 20.0, 'three drops counted')
        self.assertGreaterEqual(int(diagnostics[2]['dropped (voltage)']), 2)
        self.assertGreaterEqual(int(diagnostics[2]['dropped (percentage)']), 1)
        silent_s = rospy.get_time() + 6.0
        wait_for(lambda: rospy.get_time() > silent_s, 30.0, 'the battery silent for 6 s')
        status = self.run_task()
        self.assertAlmostEqual(status.budget_j, rospy.get_param('/pecc/budget'), places=6)
        self.assertTrue(math.isnan(status.battery_available_j))
        # Diagnostics published before this task still name the last one's budget: wait for this task's.
        diagnostics = wait_for(lambda: 'tunable' in self.battery_diagnostics()[2]['last task budget from']
                               and self.battery_diagnostics(), 20.0, 'the diagnostics to name the tunable budget')
        self.assertIn('silent', diagnostics[1])
        self.assertGreaterEqual(int(diagnostics[2]['fallbacks to the tunable budget']), 1)

    def test_4_a_task_that_needs_more_than_is_left_is_flagged(self):
        self.publish_until_accepted(battery(25.0, 1.609375), self.accepted())  # 0.234375 Wh above the reserve
        request = EstimateTaskRequest(goal=fx.pose_stamped(*GOAL_XY))
        estimate = rospy.ServiceProxy('/pecc/estimate', EstimateTask)(request)
        self.assertTrue(estimate.success, estimate.message)
        self.assertAlmostEqual(estimate.battery_available_j, 843.75, places=3)
        self.assertTrue(estimate.battery_insufficient)
        self.assertIn('the battery has 844 J left', estimate.message)
        self.battery_pub.publish(battery(25.0, 1.609375))
        # The flag holds while the task runs (it is cleared at its end): the WARN is awaited before the cancel.
        status = self.run_task(while_active=lambda: wait_for(
            lambda: self.battery_diagnostics()[0] == 1 and 'needs at least' in self.battery_diagnostics()[1],
            20.0, 'the diagnostics to WARN for this task'))
        self.assertTrue(status.battery_insufficient)

    def test_5_sim_agr_publishes_its_battery_from_its_true_energy(self):
        with self.lock:
            del self.sim_batteries[:]
        wait_for(lambda: len(self.sim_batteries) >= 3, 30.0, 'sim_agr /battery_state')
        with self.lock:
            first, last = self.sim_batteries[0], self.sim_batteries[-1]
        self.assertEqual(first.voltage, 25.0)
        self.assertAlmostEqual(first.design_capacity, 8.0)
        self.assertLess(last.charge, first.charge)
        self.assertLess(last.percentage, 0.8)
        self.assertAlmostEqual(last.percentage, last.charge / 8.0, places=6)
        self.assertLess(last.current, 0.0)


if __name__ == '__main__':
    rospy.init_node('test_pecc_battery')
    rostest.rosrun('pecc_ros1', 'pecc_battery', BatteryTest)
