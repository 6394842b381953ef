#!/usr/bin/env python3
"""rostest: pecc_node killed with SIGKILL mid-task, restarted, stopped: DWA's values and every policy's
governor are the ones found before the first node started, not the killed node's leftovers.

The first node keeps what it found in ~state_path before its first write; the restarted node finds the
file, says so, restores from it at once, and removes it after its complete restore at shutdown.
"""
import json
import os
import signal
import tempfile
import unittest

import rospy
import rostest

import pecc_fixtures as fx

DWA_START = {'max_vel_x': 0.55, 'max_vel_trans': 0.55, 'min_vel_x': 0.45, 'min_vel_trans': 0.5}
ORIGINAL_SPEEDS = (0.55, 0.55, 0.45, 0.5)


class TestStateAfterSigkill(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix='pecc_rostest_state_')
        self.cpu_root = fx.make_cpufreq_tree(self.tmp)
        self.observer = fx.Observer()
        self.standin = fx.start_dwa_standin(DWA_START)
        self.params = fx.node_params(self.tmp, frequency_backend='cpufreq', cpufreq_root=self.cpu_root,
                                     pose_source='feedback', mode='fixed', fixed_f_hz=0.0, fixed_s_max_mps=1.0)
        self.state_path = self.params['state_path']
        self.node = fx.start_pecc_node(self.params)
        self.parts = [fx.RailPublisher(), fx.PosePublisher(), fx.FakeMoveBase()]

    def tearDown(self):
        fx.close_world(self.parts, (self.node, self.standin), self.observer, self.tmp)

    def test_sigkill_restart_stop_restores_what_was_found_first(self):
        governors = fx.policy_files(self.cpu_root, 'scaling_governor')
        self.assertEqual(fx.wait_for(lambda: fx.dwa_values(self.observer)[0] is not None
                                     and fx.dwa_values(self.observer), 10.0, 'DWA'), ORIGINAL_SPEEDS)
        self.parts[2].send_goal('s1')
        fx.wait_for(lambda: fx.dwa_values(self.observer)[:2] == (1.0, 1.0), 10.0, 'the cap 1.0 on DWA')
        fx.wait_for(lambda: fx.policy_files(self.cpu_root, 'scaling_governor') == ['userspace'] * 4, 10.0,
                    'userspace')
        with open(self.state_path) as stream:
            state = json.load(stream)
        self.assertEqual(state['dwa']['values'], DWA_START)
        found = state['cpu']['found']   # plain JSON (no pickle): the governors and limits found, in Hz
        self.assertEqual((found['format'], found['version']), ('pecc-cpufreq-snapshot', 1))
        self.assertEqual([policy['governor'] for policy in found['policies']], governors)
        self.node.signal(signal.SIGKILL)
        self.assertEqual(self.node.wait(10.0), -signal.SIGKILL)
        self.node.stop()
        self.parts[2].forget()
        self.assertEqual(fx.dwa_values(self.observer)[:2], (1.0, 1.0), 'the killed node\'s leftovers')
        self.node = fx.start_pecc_node(self.params)
        fx.wait_for(lambda: 'restoring what it found at its first start' in self.node.output(), 10.0,
                    'the restart saying so')
        fx.wait_for(lambda: fx.dwa_values(self.observer) == ORIGINAL_SPEEDS, 10.0, 'DWA restored at the restart')
        fx.wait_for(lambda: fx.policy_files(self.cpu_root, 'scaling_governor') == governors, 10.0,
                    'the governors restored at the restart')
        self.node.signal(signal.SIGINT)
        self.assertEqual(self.node.wait(15.0), 0, self.node.output())
        self.assertIn('pecc_node shut down: DWA restored; CPU frequency restored', self.node.output())
        self.assertEqual(fx.dwa_values(self.observer), ORIGINAL_SPEEDS)
        self.assertEqual(fx.policy_files(self.cpu_root, 'scaling_governor'), governors)
        self.assertFalse(os.path.exists(self.state_path), 'a complete restore removes the state file')


if __name__ == '__main__':
    rospy.init_node('pecc_test')
    rostest.rosrun('pecc_ros1', 'pecc_faults_state', TestStateAfterSigkill)
