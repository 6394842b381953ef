#!/usr/bin/env python3
"""rostest: pecc_node killed with SIGKILL mid-task, restarted, stopped: DWA's values and every policy's
governor are the ones found before the first node started, not the killed node's leftovers.

The first node keeps what it found in ~state_path before its first write; the restarted node finds the
file, says so, restores from it at once, and removes it after its complete restore at shutdown.

And the power ratio a PECC-cal task measured: kept in ~state_path, so the node restarted after a SIGKILL
between tasks starts its next task from it; too old (~power_ratio_max_age_s) it is dropped; a clean stop
removes the file with it.
"""
import json
import os
import signal
import tempfile
import unittest

import rospy
import rostest
from actionlib_msgs.msg import GoalStatus

import pecc_fixtures as fx
from pecc_ros1.calibration import CARRY_MIN_TIME_S
from pecc_ros1.power_ratio_store import SECTION, profile_sha256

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
        self.assertEqual(self.node.kill(), -signal.SIGKILL)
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


CARRIED = 'power / profile, carried to the next task'
STARTED_FROM = 'power / profile, the task in progress started from'
MEASURING = 'power / profile, measured by the task in progress'
RAIL_POWER_W = {'cpu': 25.0, 'gpu': 12.0, 'battery': 12.0}  # ~49 W: more than the profile's fastest pairs


class TestPowerRatioAfterSigkill(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix='pecc_rostest_ratio_')
        self.observer = fx.Observer()
        self.standin = fx.start_dwa_standin(DWA_START)
        self.params = fx.node_params(self.tmp, pose_source='feedback', mode='pecc_cal', rd_des=0.5)
        self.state_path = self.params['state_path']
        self.node = fx.start_pecc_node(self.params)
        self.pose = fx.PosePublisher()
        self.parts = [fx.RailPublisher(powers_w=RAIL_POWER_W), self.pose, fx.FakeMoveBase()]

    def tearDown(self):
        fx.close_world(self.parts, (self.node, self.standin), self.observer, self.tmp)

    def loop_diagnostic(self, predicate, what):
        return fx.wait_for(lambda: self.observer.diagnostic('Control loop') and predicate(
            self.observer.diagnostic('Control loop')[2]) and self.observer.diagnostic('Control loop')[2], 20.0, what)

    def drive_until_measured(self, goal_id):
        """The robot drives goal_id's straight plan at the chosen cap until the task has measured it."""
        self.parts[2].send_goal(goal_id, plan_length_m=60.0)
        fx.wait_for(lambda: self.observer.status is not None and self.observer.status.task_id == goal_id
                    and fx.finite(self.observer.status.s_max_mps), 15.0, 'a decision for %s' % goal_id)
        # A little faster than the cap: the model learns from intervals driven at the cap.
        mover = fx.Repeater(0.05, lambda: setattr(self.pose, 'xy', (
            self.pose.xy[0] + 0.055 * self.observer.status.s_max_mps, 0.0)))
        try:
            self.loop_diagnostic(lambda values: values[MEASURING] and float(
                values[MEASURING].split(' over ')[1].rstrip(' s')) > CARRY_MIN_TIME_S + 0.5,
                'the task to measure the robot for %g s' % CARRY_MIN_TIME_S)
        finally:
            mover.stop()

    def restart(self, **params):
        self.node.stop()
        self.node = fx.start_pecc_node(dict(self.params, **params))

    def restarted_loop_diagnostic(self, predicate, what):
        """The restarted node's (it finished no task yet, the one before it did)."""
        return self.loop_diagnostic(lambda values: values['tasks finished'] == '0' and predicate(values), what)

    def test_the_task_after_a_sigkill_starts_from_the_kept_power_ratio(self):
        self.drive_until_measured('m1')
        self.parts[2].finish('m1', GoalStatus.SUCCEEDED)
        section = fx.wait_for(lambda: os.path.exists(self.state_path) and json.load(open(self.state_path)).get(
            SECTION), 10.0, 'the ratio in the state file')
        ratio = section['ratio']
        self.assertNotAlmostEqual(ratio, 1.0, delta=0.01)
        self.assertEqual(section['profile_sha256'], profile_sha256(fx.profile()))
        self.assertEqual(self.loop_diagnostic(lambda values: values[CARRIED] != '1.0000', 'the ratio carried')[
            CARRIED], '%.4f' % ratio)
        # Killed between tasks: nothing runs at its end, the restarted node reads the file.
        self.assertEqual(self.node.kill(), -signal.SIGKILL)
        self.parts[2].forget()
        self.restart()
        fx.wait_for(lambda: 'power ratio %.4f restored' % ratio in self.node.output(), 10.0, 'the restart saying so')
        self.restarted_loop_diagnostic(lambda values: values[CARRIED] == '%.4f' % ratio, 'the kept ratio carried')
        self.pose.xy = (0.0, 0.0)
        self.parts[2].send_goal('m2')
        self.loop_diagnostic(lambda values: values[STARTED_FROM] == '%.4f' % ratio, 'm2 started from the kept ratio')
        self.parts[2].finish('m2', GoalStatus.SUCCEEDED)
        self.loop_diagnostic(lambda values: values['tasks finished'] == '1', 'm2 finished')
        # m2 measured nothing new: the file keeps m1's ratio and time. Killed again, restarted with a
        # shorter ~power_ratio_max_age_s: too old, dropped, and said.
        self.assertEqual(self.node.kill(), -signal.SIGKILL)
        self.parts[2].forget()
        with open(self.state_path) as stream:
            self.assertEqual(json.load(stream)[SECTION], section)
        self.restart(power_ratio_max_age_s=1e-3)
        fx.wait_for(lambda: 'power ratio dropped (measured' in self.node.output(), 10.0, 'the drop said')
        self.assertIn('older than ~power_ratio_max_age_s', self.node.output())
        self.restarted_loop_diagnostic(lambda values: values[CARRIED] == '1.0000', 'the profile\'s power carried')
        # A clean stop restores everything and removes the file, the ratio with it.
        self.node.signal(signal.SIGINT)
        self.assertEqual(self.node.wait(15.0), 0, self.node.output())
        self.assertFalse(os.path.exists(self.state_path))


if __name__ == '__main__':
    rospy.init_node('pecc_test')
    rostest.rosrun('pecc_ros1', 'pecc_faults_state', '__main__')
