#!/usr/bin/env python3
"""rostest: pecc_node on a fake move_base with a real DWA stand-in and a Xavier-like cpufreq tree.

Asserts the caps and frequencies written, the energy integrated, the decisions of each mode, budgets
from the topic and the service, tasks closed on every outcome, tunables through dynparam, and that the
node leaves DWA and cpufreq as it found them (mode off, task end, SIGINT, SIGTERM, rosnode kill).
"""
import math
import os
import shutil
import signal
import tempfile
import time
import unittest

import rosgraph
import rospy
import rostest
from actionlib_msgs.msg import GoalStatus
from dynamic_reconfigure.client import Client
from std_msgs.msg import Float64

import pecc_fixtures as fx
from pecc_ros1.testing import fake_sysfs as fs
from pecc_ros1.decide import choose_ee, choose_fixed, choose_pecc
from pecc_ros1.hardware.nvpmodel import load_nvpmodel_conf
from pecc_ros1.srv import SetBudget

RD_DES_M = 0.5
# DWA starts with minima above some caps, so keeping min <= cap is visible.
DWA_START = {'max_vel_x': 0.55, 'max_vel_trans': 0.55, 'min_vel_x': 0.45, 'min_vel_trans': 0.5}
ORIGINAL_SPEEDS = (0.55, 0.55, 0.45, 0.5)


def expected_pair(entry, profile, omega=1.0):
    """The pair PECC must choose for the per-metre budget recorded with a decision."""
    return choose_pecc(profile, RD_DES_M, entry['budget_j_per_m'], omega)


class World(object):
    """Everything around one pecc_node: stand-in DWA, cpufreq tree, rails, pose, move_base, observer."""

    def __init__(self, use_tf=False, **params):
        self.tmp = tempfile.mkdtemp(prefix='pecc_rostest_')
        self.cpu_root = fx.make_cpufreq_tree(self.tmp)
        self.profile = fx.profile()
        self.observer = fx.Observer()
        self.standin = fx.start_dwa_standin(DWA_START)
        self.client = None
        defaults = dict(frequency_backend='cpufreq', cpufreq_root=self.cpu_root, rd_des=RD_DES_M,
                        pose_source='auto' if use_tf else 'feedback')
        defaults.update(params)
        self.node = fx.start_pecc_node(fx.node_params(self.tmp, **defaults))
        self.rails = fx.RailPublisher()
        self.pose = fx.PosePublisher(use_tf=use_tf)
        self.move_base = fx.FakeMoveBase()
        self.budget_pub = rospy.Publisher(fx.NODE + '/budget', Float64, queue_size=1)
        fx.wait_for(lambda: self.budget_pub.get_num_connections() > 0, 10.0, 'the ~budget subscriber')
        fx.wait_for(lambda: fx.close(fx.dwa_values(self.observer)[3], 0.5), 10.0, 'the DWA stand-in config')

    def reconfigure(self, **values):
        if self.client is None:
            self.client = Client(fx.NODE, timeout=10.0)
        return self.client.update_configuration(values)

    def publish_budget(self, budget_j):
        """Publishes a budget on ~budget and waits until the node has taken it (a goal sent before that
        would get the dynamic_reconfigure budget instead)."""
        taken = 'budget %.1f J for' % budget_j
        seen = len(self.observer.rosout_lines(containing=taken))
        self.budget_pub.publish(Float64(budget_j))
        fx.wait_for(lambda: len(self.observer.rosout_lines(containing=taken)) > seen, 5.0, 'the node to take ' + taken)

    def wait_decision(self, goal_id):
        """The status after the node's first decision for goal_id (the pair of the task before stays in
        force until then, so a finite f_hz alone does not say the new task decided)."""
        fx.wait_for(lambda: self.observer.rosout_lines(containing='task %s: Decision(' % goal_id), 10.0,
                    'a decision for %s' % goal_id)
        seen = self.observer.statuses
        fx.wait_for(lambda: self.observer.statuses >= seen + 2 and self.observer.status.task_id == goal_id, 5.0,
                    'the status after the decision for %s' % goal_id)
        return self.observer.status

    def wait_applied(self, f_hz, s_max_mps, timeout_s=10.0):
        fx.wait_for(lambda: fx.close(fx.dwa_values(self.observer)[0], s_max_mps)
                    and fx.close(fx.dwa_values(self.observer)[1], s_max_mps), timeout_s,
                    'DWA cap %.3f m/s' % s_max_mps)
        fx.wait_for(lambda: fx.policy_files(self.cpu_root, 'scaling_setspeed') == [fx.khz(f_hz)] * 4, timeout_s,
                    'scaling_setspeed %s kHz on every policy' % fx.khz(f_hz))

    def wait_ledger(self, count):
        return fx.wait_for(lambda: len(fx.ledger(self.tmp)) >= count and fx.ledger(self.tmp), 10.0,
                           '%d ledger line(s)' % count)

    def assert_found_state(self, test):
        """DWA and cpufreq hold what they held before pecc_node started."""
        fx.wait_for(lambda: fx.dwa_values(self.observer) == ORIGINAL_SPEEDS, 10.0, 'the DWA values found at start')
        fx.wait_for(lambda: fx.policy_files(self.cpu_root, 'scaling_governor') == ['schedutil'] * 4, 10.0,
                    'the governor found at start')
        test.assertEqual(fx.policy_files(self.cpu_root, 'scaling_min_freq'), ['115200'] * 4)
        test.assertEqual(fx.policy_files(self.cpu_root, 'scaling_max_freq'), ['2265600'] * 4)

    def close(self):
        fx.close_world((self.move_base, self.pose, self.rails), (self.node, self.standin), self.observer, self.tmp)


class TestModes(unittest.TestCase):
    """One node through a sequence of tasks; tests run in name order and share it."""

    @classmethod
    def setUpClass(cls):
        cls.world = World(use_tf=True)

    @classmethod
    def tearDownClass(cls):
        cls.world.close()

    def test_01_pecc0_decides_once_with_the_topic_budget_and_actuates(self):
        world = self.world
        world.pose.xy, world.pose.feedback_xy = (0.0, 0.0), None  # the plan's start (d_r = 10 m)
        world.publish_budget(280.0)  # for the next task: E_bpm ~ 28 J/m
        world.move_base.send_goal('g1')
        status = world.wait_decision('g1')
        self.assertAlmostEqual(status.budget_j, 280.0)
        self.assertAlmostEqual(status.remaining_distance_m, 10.0, places=6)
        world.wait_applied(status.f_hz, status.s_max_mps)
        # min_vel_* stay at what DWA had (0.45 / 0.5): below the cap.
        self.assertEqual(fx.dwa_values(world.observer)[2:], (0.45, 0.5))
        self.assertEqual(fx.policy_files(world.cpu_root, 'scaling_governor'), ['userspace'] * 4)
        self.check_status_reports_what_cpufreq_runs(world, status.f_hz)
        time.sleep(2.0)
        world.move_base.finish('g1', GoalStatus.SUCCEEDED)
        record = world.wait_ledger(1)[-1]
        self.assertEqual((record['task_id'], record['outcome'], record['mode']), ('g1', 'succeeded', 'pecc0'))
        self.assertEqual(record['budget_j'], 280.0)
        self.assertEqual(len(record['decisions']), 1, 'pecc0 decides once: %s' % fx.dump(record['decisions']))
        entry = record['decisions'][0]
        self.assertAlmostEqual(entry['remaining_distance_m'], 10.0, places=6)
        self.assertAlmostEqual(entry['budget_j_per_m'], (280.0 - entry['energy_consumed_j']) / 10.0, places=6)
        want = expected_pair(entry, world.profile)
        self.assertEqual((entry['f_hz'], entry['s_max_mps']), (want.f_hz, want.s_max_mps))
        self.assertEqual((status.f_hz, status.s_max_mps), (want.f_hz, want.s_max_mps))
        self.assertTrue(want.f_hz < world.profile.f_max_hz and want.budget_feasible,
                        'a 28 J/m budget must constrain the choice, and suffice')
        # Energy: 21 W over the task, integrated from all three rails (one sample period of slack at each end).
        self.assertAlmostEqual(record['energy_j'], fx.TOTAL_POWER_W * record['duration_s'],
                               delta=fx.TOTAL_POWER_W * 0.15)
        self.assertEqual(record['estimated_energy_j'], 0.0)
        for name in ('cpu', 'gpu', 'battery'):
            self.assertGreater(record['rails'][name]['samples'], 20)
            self.assertEqual(record['rails'][name]['dropped_invalid'], 0)

    def check_status_reports_what_cpufreq_runs(self, world, f_hz):
        """~status carries the measured scaling_cur_freq and the CPUs online, not the chosen f as if it ran:
        a kernel throttling policy0 below the pin and cpu7 going offline show up, f_hz stays the choice."""
        throttled_khz = 1036800
        cur_freq = os.path.join(world.cpu_root, 'cpufreq', 'policy0', 'scaling_cur_freq')
        cpu7 = os.path.join(world.cpu_root, 'cpu7', 'online')
        fx.wait_for(lambda: world.observer.status.cpu_cores_online == 8, 5.0, '8 cores online in ~status')
        with open(cur_freq, 'w') as stream:
            stream.write('%d\n' % throttled_khz)
        with open(cpu7, 'w') as stream:
            stream.write('0\n')
        try:
            fx.wait_for(lambda: world.observer.status.cpu_cur_freq_hz == throttled_khz * 1e3
                        and world.observer.status.cpu_cores_online == 7, 5.0, 'the measured state in ~status')
        finally:
            with open(cpu7, 'w') as stream:
                stream.write('1\n')
        status = world.observer.status
        self.assertEqual(status.f_hz, f_hz, 'the chosen frequency stays what was chosen')
        self.assertEqual((status.nvpmodel_mode, status.nvpmodel_mode_id), ('', -1), 'cpufreq has no mode')

    def test_02_ee_via_the_dynparam_cli_and_the_set_budget_service(self):
        world = self.world
        code, output = fx.dynparam('set', fx.NODE, 'mode', 'ee')
        self.assertEqual(code, 0, output)
        fx.wait_for(lambda: world.observer.status.mode == 'ee', 5.0, 'mode ee in ~status')
        self.assertEqual(rospy.get_param(fx.NODE + '/mode'), 'ee')
        world.move_base.send_goal('g2')
        status = world.wait_decision('g2')
        want = choose_ee(world.profile, RD_DES_M)
        self.assertEqual((status.f_hz, status.s_max_mps), (want.f_hz, want.s_max_mps))
        world.wait_applied(want.f_hz, want.s_max_mps)
        fx.wait_for(lambda: world.observer.diagnostic('Energy budget')[0] == 0
                    and 'on track' in world.observer.diagnostic('Energy budget')[1], 5.0, 'budget on track')
        set_budget = rospy.ServiceProxy(fx.NODE + '/set_budget', SetBudget)
        refused = set_budget(-1.0)
        self.assertFalse(refused.success)
        accepted = set_budget(500.0)
        self.assertTrue(accepted.success, accepted.message)
        self.assertIn('g2', accepted.message)
        fx.wait_for(lambda: world.observer.status.budget_j == 500.0, 5.0, 'budget 500 J in ~status')
        world.move_base.finish('g2', GoalStatus.ABORTED)
        record = world.wait_ledger(2)[-1]
        self.assertEqual((record['task_id'], record['outcome'], record['budget_j']), ('g2', 'aborted', 500.0))
        # Without a per-task budget the next task gets the cfg's budget again.
        fx.wait_for(lambda: world.observer.status.budget_j == 3000.0, 5.0, 'the cfg budget between tasks')

    def test_03_fixed_keeps_the_minima_at_or_below_the_cap(self):
        world = self.world
        world.reconfigure(mode='fixed', fixed_f_hz=1958400000.0, fixed_s_max_mps=0.4)
        world.move_base.send_goal('g3')
        status = world.wait_decision('g3')
        want = choose_fixed(world.profile, 1958400000.0, 0.4, RD_DES_M)
        self.assertEqual((status.f_hz, status.s_max_mps), (want.f_hz, want.s_max_mps))
        world.wait_applied(1958400000.0, 0.4)
        fx.wait_for(lambda: fx.dwa_values(world.observer) == (0.4, 0.4, 0.4, 0.4), 5.0, 'minima lowered to the cap')
        world.move_base.finish('g3', GoalStatus.SUCCEEDED)
        world.wait_ledger(3)

    def test_04_pecc_delta_redecides_every_delta_with_the_energy_left(self):
        world = self.world
        world.reconfigure(mode='pecc_delta', delta=1.0)
        world.publish_budget(320.0)
        world.move_base.send_goal('g4')
        world.wait_decision('g4')
        # The robot stands still: 21 W eat the budget, E_bpm = (320 - E) / 10 falls, the pair must change.
        fx.wait_for(lambda: world.observer.status.s_max_mps < 1.2, 15.0, 'a slower pair as the budget drains')
        # Below the least J/m of any RD-feasible pair the budget cannot hold: status and diagnostics say so.
        fx.wait_for(lambda: world.observer.status.budget_insufficient, 5.0, 'budget_insufficient')
        fx.wait_for(lambda: world.observer.diagnostic('Energy budget')[0] == 1
                    and 'insufficient' in world.observer.diagnostic('Energy budget')[1], 5.0, 'a budget warning')
        fx.wait_for(lambda: world.observer.status.forecast_ebu > 1.0, 5.0, 'a forecast EBU above 1')
        world.move_base.finish('g4', GoalStatus.PREEMPTED)
        record = world.wait_ledger(4)[-1]
        self.assertEqual((record['task_id'], record['outcome'], record['mode']), ('g4', 'preempted', 'pecc_delta'))
        self.assertEqual(record['budget_j'], 320.0)
        decisions = record['decisions']
        self.assertGreaterEqual(len(decisions), 2, fx.dump(decisions))
        pairs = [(d['f_hz'], d['s_max_mps']) for d in decisions]
        self.assertEqual(len(set(pairs)), len(pairs), 'a redecision is logged only when the pair changes')
        for entry in decisions:
            self.assertAlmostEqual(entry['budget_j_per_m'], (320.0 - entry['energy_consumed_j']) / 10.0, places=6)
            want = expected_pair(entry, world.profile)
            self.assertEqual((entry['f_hz'], entry['s_max_mps']), (want.f_hz, want.s_max_mps))
        self.assertEqual([d['redecision'] for d in decisions], [False] + [True] * (len(decisions) - 1))
        for before, after in zip(decisions, decisions[1:]):
            self.assertGreaterEqual(after['t_s'] - before['t_s'], 1.0 - 0.05)
        last = decisions[-1]
        world.wait_applied(last['f_hz'], last['s_max_mps'])

    def test_05_a_new_goal_preempts_the_task_in_progress(self):
        world = self.world
        world.reconfigure(mode='pecc0')
        world.move_base.send_goal('g5')
        world.wait_decision('g5')
        time.sleep(0.3)
        # move_base preempts g5 for g6 (g5's result comes later); g6's plan (8 m) arrives before the status
        # array says g6 is ACTIVE, and ending g5 clears g5's plan: g6 must still get its own.
        world.move_base.send_goal('g6', plan_length_m=8.0, active_after_s=0.5)
        status = world.wait_decision('g6')
        self.assertAlmostEqual(status.remaining_distance_m, 8.0, places=6)
        world.move_base.finish('g5', GoalStatus.PREEMPTED)
        records = world.wait_ledger(5)
        self.assertEqual((records[-1]['task_id'], records[-1]['outcome']), ('g5', 'preempted'))
        time.sleep(0.5)
        self.assertEqual(world.observer.status.task_id, 'g6', 'the late result of g5 must not end g6')
        # Its result lost, g6 ends by the status array alone.
        world.move_base.finish('g6', GoalStatus.SUCCEEDED, send_result=False)
        records = world.wait_ledger(6)
        self.assertEqual((records[-1]['task_id'], records[-1]['outcome']), ('g6', 'succeeded'))

    def test_06_mode_off_restores_and_then_touches_nothing(self):
        world = self.world
        world.reconfigure(mode='off')
        world.assert_found_state(self)
        updates = world.observer.dwa_updates
        world.move_base.send_goal('g7')
        fx.wait_for(lambda: world.observer.status.task_id == 'g7', 5.0, 'task g7')
        time.sleep(1.5)
        status = world.observer.status
        self.assertTrue(math.isnan(status.f_hz) and math.isnan(status.s_max_mps))
        self.assertGreater(status.energy_consumed_j, 0.5 * fx.TOTAL_POWER_W, 'off still meters')
        self.assertEqual(world.observer.dwa_updates, updates, 'off writes nothing to DWA')
        self.assertEqual(fx.policy_files(world.cpu_root, 'scaling_governor'), ['schedutil'] * 4)
        world.move_base.finish('g7', GoalStatus.SUCCEEDED)
        self.assertEqual(world.wait_ledger(7)[-1]['decisions'], [])

    def test_07_restore_at_task_end(self):
        world = self.world
        world.reconfigure(mode='pecc0', restore_at_task_end=True)
        world.move_base.send_goal('g8')
        status = world.wait_decision('g8')
        world.wait_applied(status.f_hz, status.s_max_mps)
        world.move_base.finish('g8', GoalStatus.SUCCEEDED)
        world.assert_found_state(self)
        world.reconfigure(restore_at_task_end=False)

    def test_08_sigint_mid_task_closes_the_task_and_restores(self):
        world = self.world
        world.move_base.send_goal('g9')
        status = world.wait_decision('g9')
        world.wait_applied(status.f_hz, status.s_max_mps)
        world.node.signal(signal.SIGINT)
        self.assertEqual(world.node.wait(15.0), 0, world.node.output())
        record = world.wait_ledger(9)[-1]
        self.assertEqual((record['task_id'], record['outcome']), ('g9', 'shutdown'))
        world.assert_found_state(self)


class TestAutoPose(unittest.TestCase):
    """~pose_source auto: move_base's feedback while it is fresh, the tf listener paused meanwhile; tf
    again (its listener resumed) once the feedback stops."""

    def setUp(self):
        self.world = World(use_tf=True)

    def tearDown(self):
        self.world.close()

    def tf_subscribed(self):
        return fx.NODE in dict(rosgraph.Master('/test').getSystemState()[1]).get('/tf', [])

    def remaining_m(self):
        return self.world.observer.status.remaining_distance_m

    def test_the_feedback_first_and_tf_paused_while_it_is_fresh(self):
        world = self.world
        # tf says the robot is at the plan's start (d_r = 10 m); feedback says 5 m further.
        world.pose.xy, world.pose.feedback_xy = (0.0, 0.0), (5.0, 0.0)
        world.move_base.send_goal('a1')
        world.wait_decision('a1')
        fx.wait_for(lambda: fx.close(self.remaining_m(), 5.0, 1e-3), 5.0, 'd_r from the feedback (5 m)')
        fx.wait_for(lambda: not self.tf_subscribed(), 5.0, 'the tf listener paused (/tf not subscribed)')
        world.pose.feedback_enabled = False  # move_base stops sending: tf must take over
        fx.wait_for(self.tf_subscribed, 5.0, 'the tf listener resumed')
        fx.wait_for(lambda: fx.close(self.remaining_m(), 10.0, 1e-3), 10.0, 'd_r from tf (10 m)')
        fx.wait_for(lambda: (world.observer.diagnostic('Plan and pose') or (0, '', {}))[2].get('pose source') == 'tf',
                    5.0, "'pose source' tf in the diagnostics")
        world.move_base.finish('a1', GoalStatus.SUCCEEDED)
        self.assertEqual(world.wait_ledger(1)[-1]['outcome'], 'succeeded')


class TestShutdown(unittest.TestCase):
    """SIGTERM and rosnode kill restore as SIGINT does (a fresh node each)."""

    def run_and_stop(self, stop):
        world = World()
        try:
            world.move_base.send_goal('t1')
            status = world.wait_decision('t1')
            world.wait_applied(status.f_hz, status.s_max_mps)
            stop(world)
            self.assertEqual(world.node.wait(15.0), 0, world.node.output())
            self.assertEqual(world.wait_ledger(1)[-1]['outcome'], 'shutdown')
            world.assert_found_state(self)
        finally:
            world.close()

    def test_sigterm(self):
        self.run_and_stop(lambda world: world.node.signal(signal.SIGTERM))

    def test_rosnode_kill(self):
        self.run_and_stop(lambda world: fx.shutdown_via_xmlrpc())


class TestNvpmodel(unittest.TestCase):
    def test_nvpmodel_backend_switches_modes_and_restores_the_mode_found(self):
        tmp = tempfile.mkdtemp(prefix='pecc_rostest_')
        cpu_root = fx.make_cpufreq_tree(tmp)
        conf = fs.write_xavier_nvpmodel_conf(os.path.join(tmp, 'nvpmodel.conf'))
        script = fs.make_fake_nvpmodel(os.path.join(tmp, 'bin'), conf, cpu_root=cpu_root, initial_mode=2)
        world = World(frequency_backend='nvpmodel', nvpmodel_conf=conf, nvpmodel_command=script,
                      nvpmodel_modes=[[1200000000.0, 3], [2265600000.0, 0]], cpufreq_root=cpu_root)
        try:
            world.move_base.send_goal('n1')
            status = world.wait_decision('n1')
            mode = 3 if status.f_hz <= 1200000000.0 else 0  # the mode with the smallest cap >= f
            fx.wait_for(lambda: fs.fake_nvpmodel_mode(script) == mode, 10.0, 'nvpmodel -m %d' % mode)
            self.assertIn(['-m', str(mode), '-f', conf], fs.fake_nvpmodel_calls(script))
            # ~status: the mode the robot runs, its cores online and the measured frequency (not the cap).
            modes = {power_mode.mode_id: power_mode for power_mode in load_nvpmodel_conf(conf)[0]}
            fx.wait_for(lambda: world.observer.status.nvpmodel_mode_id == mode, 10.0, 'mode %d in ~status' % mode)
            status = world.observer.status
            self.assertEqual(status.nvpmodel_mode, modes[mode].name)
            self.assertEqual(status.cpu_cores_online, modes[mode].online_cores)
            measured_khz = fx.read_policy(cpu_root, 'policy0', 'scaling_cur_freq')
            self.assertEqual(status.cpu_cur_freq_hz, float(measured_khz) * 1e3)
            world.node.signal(signal.SIGINT)
            self.assertEqual(world.node.wait(15.0), 0, world.node.output())
            self.assertEqual(fs.fake_nvpmodel_mode(script), 2, 'the mode found at start')
        finally:
            world.close()
            shutil.rmtree(tmp, ignore_errors=True)


if __name__ == '__main__':
    rospy.init_node('pecc_test')
    rostest.rosrun('pecc_ros1', 'pecc_node', '__main__')
