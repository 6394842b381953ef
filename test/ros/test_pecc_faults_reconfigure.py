#!/usr/bin/env python3
"""rostest: a non-finite tunable through dynamic_reconfigure refuses the whole update; budgets that
mean nothing are flagged or refused.

`dynparam set /pecc rd_des nan` (omega, delta, budget, fixed_f_hz, stale_after_s alike) while a task
runs: the server keeps and returns the configuration in force (dynparam get, the parameter server), one
error line names the value, the control loop never raises, and decisions go on. An update that mixes a
good value with a NaN applies neither. A NaN in the node's YAML stops it at start. (An inf never reaches
the node: dynamic_reconfigure clamps it to the limit cfg/PECC.cfg gives, as any value beyond it.)
"""
import math
import shutil
import sys
import tempfile
import time
import unittest

import rospy
import rostest
from actionlib_msgs.msg import GoalStatus
from dynamic_reconfigure.client import Client
from std_msgs.msg import Float64

from pecc_ros1.srv import SetBudget

import pecc_fixtures as fx

ERROR_LEVEL_ROSOUT = 8  # rosgraph_msgs/Log.ERROR
NAMES = ('rd_des', 'omega', 'delta', 'budget', 'fixed_f_hz', 'stale_after_s')


class TestNonFiniteTunables(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp, cls.observer, cls.standin, cls.node = fx.start_world(
            pose_source='feedback', mode='pecc_delta', delta=1.0, rd_des=0.5, budget=3000.0)
        cls.rails = fx.RailPublisher()
        cls.pose = fx.PosePublisher()
        cls.move_base = fx.FakeMoveBase()
        cls.client = Client(fx.NODE, timeout=10.0)

    @classmethod
    def tearDownClass(cls):
        cls.client.close()
        fx.close_world((cls.move_base, cls.pose, cls.rails), (cls.node, cls.standin), cls.observer, cls.tmp)

    def refusals(self):
        return self.observer.rosout_lines(level=ERROR_LEVEL_ROSOUT, containing='dynamic_reconfigure: update refused')

    def decisions(self):
        return self.observer.rosout_lines(containing='task r1: Decision(')

    def test_1_each_non_finite_value_is_refused_and_the_loop_goes_on(self):
        self.move_base.send_goal('r1')
        fx.wait_for(lambda: self.decisions(), 10.0, 'the first decision of r1')
        before = self.client.get_configuration(timeout=5.0)
        for name in NAMES:
            refused = len(self.refusals())
            code, output = fx.dynparam('set', fx.NODE, name, 'nan')
            self.assertEqual(code, 0, output)
            line = fx.wait_for(lambda: len(self.refusals()) > refused and self.refusals()[-1], 5.0,
                               'the refusal of %s nan' % name)
            self.assertIn('%s nan' % name, line)
            time.sleep(0.2)
            self.assertEqual(len(self.refusals()), refused + 1, 'one line per refused update')
            config = self.client.get_configuration(timeout=5.0)
            self.assertEqual(config[name], before[name], '%s nan: the value in force stays' % name)
            self.assertEqual(rospy.get_param(fx.NODE + '/' + name), before[name])
        # Before, every tick after rd_des nan raised: the loop's exception counter says whether one did.
        statuses = self.observer.statuses
        fx.wait_for(lambda: self.observer.statuses > statuses + 5, 5.0, '~status going on')
        time.sleep(1.5)  # a /diagnostics period after the last refusal
        loop = self.observer.diagnostic('Control loop')
        self.assertEqual(loop[0], 0, loop)
        self.assertEqual(loop[2]['loop exceptions'], '0')
        status = self.observer.status
        self.assertEqual(status.budget_j, 3000.0)
        self.assertTrue(math.isfinite(status.s_max_mps) and math.isfinite(status.f_hz))

    def test_2_inf_is_clamped_to_the_cfg_limit_by_dynamic_reconfigure(self):
        config = self.client.update_configuration({'rd_des': float('inf')})
        self.assertEqual(config['rd_des'], 20.0, 'the max of rd_des in cfg/PECC.cfg')
        config = self.client.update_configuration({'rd_des': 0.5})
        self.assertEqual(config['rd_des'], 0.5)

    def test_3_an_update_with_one_nan_applies_nothing(self):
        refused = len(self.refusals())
        config = self.client.update_configuration({'rd_des': 0.8, 'budget': float('nan'), 'mode': 'pecc_cal'})
        self.assertEqual((config['rd_des'], config['budget'], config['mode']), (0.5, 3000.0, 'pecc_delta'))
        fx.wait_for(lambda: len(self.refusals()) > refused, 5.0, 'the refusal')
        self.assertIn('budget nan', self.refusals()[-1])
        time.sleep(0.5)
        self.assertEqual(self.observer.status.mode, 'pecc_delta')
        config = self.client.update_configuration({'rd_des': 0.8})
        self.assertEqual(config['rd_des'], 0.8, 'a good update after a refused one is applied')
        self.move_base.finish('r1', GoalStatus.SUCCEEDED)
        record = fx.wait_for(lambda: fx.ledger(self.tmp) and fx.ledger(self.tmp)[-1], 5.0, 'the r1 ledger line')
        self.assertEqual(record['outcome'], 'succeeded')
        self.assertTrue(math.isfinite(record['energy_j']))


class TestBudgetBounds(unittest.TestCase):
    """Budgets that cannot mean anything, on ~set_budget and ~budget during a task: below what the first
    metre costs at the most efficient pair (a subnormal double, 1e-9 J) are taken but flagged
    budget_insufficient, with one warning line and the Energy budget diagnostic saying why; above
    ~max_budget_j (1e308 J, the largest finite double) are refused with one error line."""

    @classmethod
    def setUpClass(cls):
        cls.tmp, cls.observer, cls.standin, cls.node = fx.start_world(pose_source='feedback', mode='pecc_delta',
                                                                      delta=1.0)
        cls.parts = (fx.RailPublisher(), fx.PosePublisher(), fx.FakeMoveBase())
        cls.set_budget = rospy.ServiceProxy(fx.NODE + '/set_budget', SetBudget)
        cls.budget_pub = rospy.Publisher(fx.NODE + '/budget', Float64, queue_size=1)
        fx.wait_for(lambda: cls.budget_pub.get_num_connections() > 0, 10.0, 'the ~budget subscriber')

    @classmethod
    def tearDownClass(cls):
        fx.close_world(cls.parts, (cls.node, cls.standin), cls.observer, cls.tmp)

    def budget_diagnostic(self, level, text):
        return fx.wait_for(lambda: self.observer.diagnostic('Energy budget')
                           and self.observer.diagnostic('Energy budget')[0] == level
                           and text in self.observer.diagnostic('Energy budget')[1]
                           and self.observer.diagnostic('Energy budget'), 5.0, 'Energy budget %d %r' % (level, text))

    def lines(self, text):
        return self.observer.rosout_lines(containing=text)

    def test_budgets_too_small_are_flagged_and_too_large_refused(self):
        least_j_per_m = float(fx.profile().pair_j_per_m.min())
        self.parts[2].send_goal('b1')
        fx.wait_for(lambda: self.lines('task b1: Decision('), 10.0, 'the first decision of b1')
        for budget_j, shown in ((5e-324, '4.941e-324'), (1e-9, '1e-09')):
            response = self.set_budget(budget_j)
            self.assertTrue(response.success, response.message)
            below = 'below the %.4g J the first metre costs at the most efficient pair' % least_j_per_m
            self.assertEqual(response.message, 'budget %s J for task b1: %s; flagged budget_insufficient'
                             % (shown, below))
            fx.wait_for(lambda: self.observer.status.budget_j == budget_j and self.observer.status.budget_insufficient,
                        5.0, 'budget_insufficient at %r J' % budget_j)
            self.budget_diagnostic(1, 'budget insufficient: E_b %s J is %s' % (shown, below))
            self.assertEqual(len(self.lines('budget %s J' % shown)), 1, 'one line: %r' % self.lines(shown))
        self.assertEqual(self.set_budget(1500.0).message, 'budget 1500.0 J for task b1')
        fx.wait_for(lambda: not self.observer.status.budget_insufficient, 5.0, 'a budget that holds')
        for budget_j in (1e308, sys.float_info.max):
            response = self.set_budget(budget_j)
            self.assertFalse(response.success)
            self.assertEqual(response.message, 'budget %r J refused: above the largest budget taken, max_budget_j '
                                               '1e+08 J' % budget_j)
            line = fx.wait_for(lambda: self.lines('budget %r J refused' % budget_j), 5.0, 'the refusal line')
            self.assertEqual(len(line), 1, line)
        self.budget_pub.publish(Float64(sys.float_info.max))  # the topic refuses it alike
        fx.wait_for(lambda: len(self.lines('budget %r J refused' % sys.float_info.max)) == 2, 5.0, 'its refusal')
        self.assertEqual(self.observer.status.budget_j, 1500.0)
        self.parts[2].finish('b1', GoalStatus.SUCCEEDED)
        record = fx.wait_for(lambda: fx.ledger(self.tmp) and fx.ledger(self.tmp)[-1], 5.0, 'the b1 ledger line')
        self.assertEqual(record['budget_j'], 1500.0)


class TestNonFiniteYaml(unittest.TestCase):
    def test_a_nan_in_the_yaml_stops_the_node_at_start(self):
        tmp = tempfile.mkdtemp(prefix='pecc_rostest_')
        try:
            process = fx.start_pecc_node(fx.node_params(tmp, omega=float('nan')), wait=False)
            code = process.wait(30.0)
            output = process.output()
            process.stop()
            self.assertIsNotNone(code, output)
            self.assertNotEqual(code, 0, output)
            self.assertIn('pecc_node cannot start', output)
            self.assertIn('omega nan', output)
        finally:
            shutil.rmtree(tmp, ignore_errors=True)

    def test_a_default_budget_above_max_budget_j_stops_the_node_at_start(self):
        tmp = tempfile.mkdtemp(prefix='pecc_rostest_')
        try:
            process = fx.start_pecc_node(fx.node_params(tmp, budget=6000.0, max_budget_j=5000.0), wait=False)
            code = process.wait(30.0)
            output = process.output()
            process.stop()
            self.assertNotIn(code, (None, 0), output)
            self.assertIn('pecc_node cannot start: dynamic_reconfigure (the node\'s YAML): default budget 6000.0 J: '
                          'above the largest budget taken, max_budget_j 5000 J', output)
        finally:
            shutil.rmtree(tmp, ignore_errors=True)


if __name__ == '__main__':
    rospy.init_node('pecc_test')
    rostest.rosrun('pecc_ros1', 'pecc_faults_reconfigure', '__main__')
