#!/usr/bin/env python3
"""rostest: a non-finite tunable through dynamic_reconfigure refuses the whole update.

`dynparam set /pecc rd_des nan` (omega, delta, budget, fixed_f_hz, stale_after_s alike) while a task
runs: the server keeps and returns the configuration in force (dynparam get, the parameter server), one
error line names the value, the control loop never raises, and decisions go on. An update that mixes a
good value with a NaN applies neither. A NaN in the node's YAML stops it at start. (An inf never reaches
the node: dynamic_reconfigure clamps it to the limit cfg/PECC.cfg gives, as any value beyond it.)
"""
import math
import shutil
import tempfile
import time
import unittest

import rospy
import rostest
from actionlib_msgs.msg import GoalStatus
from dynamic_reconfigure.client import Client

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


if __name__ == '__main__':
    rospy.init_node('pecc_test')
    rostest.rosrun('pecc_ros1', 'pecc_faults_reconfigure', '__main__')
