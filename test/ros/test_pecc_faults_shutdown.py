#!/usr/bin/env python3
"""rostest: the shutdown line says what was restored, what was not, and why.

No DWA server and frequency_backend none: "DWA never reached (...); CPU frequency not used (no frequency
backend)". DWA and cpufreq found but mode off (nothing written): "nothing changed" for both. A task that
set a cap and a frequency: both restored, and the tree and DWA hold what they held before.
"""
import shutil
import signal
import tempfile
import unittest

import rospy
import rostest

import pecc_fixtures as fx


class TestShutdownClaims(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix='pecc_rostest_')
        self.observer = fx.Observer()
        self.processes = []
        self.parts = []

    def tearDown(self):
        fx.close_world(self.parts, self.processes, self.observer, self.tmp)
        shutil.rmtree(self.tmp, ignore_errors=True)

    def shutdown_line(self, node):
        node.signal(signal.SIGINT)
        self.assertIsNotNone(node.wait(20.0), 'pecc_node should end on SIGINT')
        lines = [line for line in node.output().splitlines() if 'pecc_node shut down:' in line]
        self.assertEqual(len(lines), 1, node.output())
        return lines[0]

    def test_nothing_reached_nothing_claimed(self):
        if rospy.has_param(fx.DWA_NS):
            rospy.delete_param(fx.DWA_NS)
        node = fx.start_pecc_node(fx.node_params(self.tmp, speed_timeout_s=0.5))
        self.processes.append(node)
        line = self.shutdown_line(node)
        self.assertIn('DWA never reached (', line)
        self.assertIn('CPU frequency not used (no frequency backend)', line)
        self.assertNotIn('restored', line)

    def test_found_but_untouched_is_nothing_changed(self):
        cpu_root = fx.make_cpufreq_tree(self.tmp)
        self.processes.append(fx.start_dwa_standin())
        node = fx.start_pecc_node(fx.node_params(self.tmp, mode='off', frequency_backend='cpufreq',
                                                 cpufreq_root=cpu_root))
        self.processes.insert(0, node)
        fx.wait_for(lambda: self.observer.diagnostic('Speed actuator (DWA)')
                    and 'values found at start' in self.observer.diagnostic('Speed actuator (DWA)')[1], 10.0,
                    'DWA found')
        line = self.shutdown_line(node)
        self.assertIn('DWA nothing changed; CPU frequency nothing changed', line)

    def test_what_was_changed_is_restored_and_said_so(self):
        cpu_root = fx.make_cpufreq_tree(self.tmp)
        governors = fx.policy_files(cpu_root, 'scaling_governor')
        self.processes.append(fx.start_dwa_standin())
        node = fx.start_pecc_node(fx.node_params(self.tmp, pose_source='feedback', mode='fixed', fixed_f_hz=0.0,
                                                 fixed_s_max_mps=1.0, frequency_backend='cpufreq',
                                                 cpufreq_root=cpu_root))
        self.processes.insert(0, node)
        self.parts = [fx.RailPublisher(), fx.PosePublisher(), fx.FakeMoveBase()]
        found = fx.wait_for(lambda: fx.dwa_values(self.observer)[0] is not None and fx.dwa_values(self.observer),
                            10.0, 'DWA values')
        self.parts[2].send_goal('d1')
        fx.wait_for(lambda: fx.close(fx.dwa_values(self.observer)[0], 1.0), 10.0, 'the cap on DWA')
        fx.wait_for(lambda: fx.policy_files(cpu_root, 'scaling_governor') == ['userspace'] * 4, 10.0, 'userspace')
        for part in self.parts:
            part.stop()
        self.parts = []
        line = self.shutdown_line(node)
        self.assertIn('DWA restored; CPU frequency restored', line)
        self.assertEqual(fx.policy_files(cpu_root, 'scaling_governor'), governors)
        fx.wait_for(lambda: fx.dwa_values(self.observer) == found, 5.0, 'DWA back to what it held')


if __name__ == '__main__':
    rospy.init_node('pecc_test')
    rostest.rosrun('pecc_ros1', 'pecc_faults_shutdown', TestShutdownClaims)
