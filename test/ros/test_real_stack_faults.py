#!/usr/bin/env python3
"""rostest on the real move_base when things go wrong (real_stack_faults.test; RS, seed 9, a wall across
the corridor at 50 m with no way around, move_base respawned by roslaunch).

1. A blocking obstacle the map lacks (seed 9's second, on RS's third leg): the plan grows around it; the
   ledger, d_r and the budget flags stay true through it.
2. The wall: recovery behaviours run, move_base aborts; the task ends in the ledger as aborted, with its
   measured energy (within 2 % of the simulator's truth).
3. move_base killed mid-task (SIGKILL) and respawned: pecc_node says so, the task is in the ledger (lost),
   and the next task's cap is applied again to the new DWA server.
4. SIGINT and SIGTERM to pecc_node (one each, started by the test) restore DWA's values and the CPU
   governors it found.
"""
import math
import os
import signal
import tempfile
import unittest
import xmlrpc.client

import psutil
import rosgraph
import rospy
import rostest
from diagnostic_msgs.msg import DiagnosticArray

from pecc_ros1.ros.sim.demo_client import read_ledger_record
from pecc_ros1.sim.routes import get_route
import pecc_fixtures as fx
import real_stack_fixtures as rs

ROUTE = get_route('RS')
CORNER_XY = tuple(float(value) for value in ROUTE.waypoints_xy_m[2])    # 29 m: past seed 9's first obstacle
# 47 m, before the wall: past seed 9's second blocking obstacle, on the straight third leg, where its detour
# (4 m aside) makes the path longer. The first one's, near the second corner, is no longer than the plan
# the map already gives.
THIRD_CORNER_XY = tuple(float(value) for value in ROUTE.waypoints_xy_m[3])
GOAL_XY = tuple(float(value) for value in ROUTE.waypoints_xy_m[-1])     # beyond the wall at 50 m
CAP_MPS = 0.88


def flags_true(status):
    """The status's budget flags agree with its own figures."""
    if not status.task_active or not math.isfinite(status.forecast_ebu):
        return True
    return status.budget_insufficient == (status.forecast_ebu > 1.0)


class RealStackFaultsTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.world = rs.RealStackObserver()
        cls.tmp = tempfile.mkdtemp(prefix='pecc_real_faults_')
        cls.cpu_root = rospy.get_param('/sim_agr/cpufreq_root')
        cls.ledger_path = os.path.join(cls.tmp, 'ledger.jsonl')
        cls.diagnostics = []
        rospy.Subscriber('/diagnostics', DiagnosticArray, cls._on_diagnostics)
        cls.node = cls.start_pecc()

    @classmethod
    def _on_diagnostics(cls, message):
        for status in message.status:
            cls.diagnostics.append((rospy.get_time(), status.name, status.level, status.message))

    @classmethod
    def start_pecc(cls, state_name='state.json'):
        """pecc_node as the test's child; a state file of its own, so it finds what is there now."""
        params = {'profile': rospy.get_param('~profile'), 'rails': rospy.get_param('~rails'),
                  'ledger_path': cls.ledger_path, 'state_path': os.path.join(cls.tmp, state_name),
                  'frequency_backend': 'cpufreq', 'cpufreq_root': cls.cpu_root, 'mode': 'fixed',
                  'fixed_f_hz': 1420.8e6, 'fixed_s_max_mps': CAP_MPS, 'budget': 1200.0, 'pose_source': 'feedback'}
        node = fx.start_pecc_node(params)
        rs.wait_for_pecc()
        return node

    @classmethod
    def tearDownClass(cls):
        if cls.node.popen.poll() is None:
            cls.node.stop()

    def ledger(self, task_id):
        fx.wait_for(lambda: read_ledger_record(self.ledger_path, task_id) is not None, 30.0, 'the ledger line')
        return read_ledger_record(self.ledger_path, task_id)

    def test_1_the_plan_grows_around_an_unknown_obstacle_and_the_figures_stay_true(self):
        world = self.world
        outcome, start_s, end_s = world.drive(THIRD_CORNER_XY)
        self.assertEqual(outcome, 'succeeded')
        truth = world.sim_task(start_s)
        record = self.ledger(truth['task_id'])
        lengths = [rs.path_length_m(points) for arrival, _stamp, points in world.plans if start_s <= arrival <= end_s]
        first = lengths[0]
        self.assertGreater(max(lengths[1:]) if len(lengths) > 1 else 0.0, 0.5 * first)
        driven_m = truth['distance_m']
        self.assertGreater(driven_m, first + 2.0, 'the detour made the path longer than the first plan')
        statuses = world.statuses_between(start_s, end_s)
        self.assertTrue(all(flags_true(status) for status in statuses))
        self.assertTrue(all(status.remaining_distance_m >= 0.0 for status in statuses
                            if status.task_active and math.isfinite(status.remaining_distance_m)))
        consumed = [status.energy_consumed_j for status in statuses if status.task_active]
        self.assertEqual(consumed, sorted(consumed), 'E_consumed never falls')
        self.assertAlmostEqual(record['energy_j'], truth['true_energy_j'], delta=0.02 * truth['true_energy_j'])
        self.assertAlmostEqual(record['distance_m'], driven_m, delta=0.03 * driven_m)

    def test_2_a_wall_with_no_way_around_recovery_then_abort_in_the_ledger(self):
        world = self.world
        outcome, start_s, end_s = world.drive(GOAL_XY, timeout_s=600.0)
        self.assertEqual(outcome, 'aborted')
        recoveries = (world.move_base_lines('recovery', start_s) + world.move_base_lines('Clearing', start_s)
                      + world.move_base_lines('clear', start_s))
        self.assertTrue(recoveries, 'move_base ran its recovery behaviours')
        # move_base's log reaches /rosout on a connection of its own: it may come after the result.
        fx.wait_for(lambda: world.move_base_lines('Aborting', start_s), 10.0, "move_base's 'Aborting' on /rosout")
        truth = world.sim_task(start_s)
        self.assertEqual(truth['outcome'], 'aborted')
        record = self.ledger(truth['task_id'])
        self.assertEqual(record['outcome'], 'aborted')
        self.assertAlmostEqual(record['energy_j'], truth['true_energy_j'], delta=0.02 * truth['true_energy_j'])
        statuses = world.statuses_between(start_s, end_s)
        self.assertTrue(all(flags_true(status) for status in statuses))

    def test_3_move_base_killed_mid_task_is_said_the_task_kept_the_cap_applied_again(self):
        world = self.world
        world.reset()
        start_s = world.send(CORNER_XY)
        fx.wait_for(lambda: any(s.task_active for s in world.statuses_between(start_s, 1e9)), 60.0, 'the task')
        old_uri, old_pid = rosgraph.Master('/test_real_stack_faults').lookupNode('/move_base'), move_base_pid()
        os.kill(old_pid, signal.SIGKILL)
        killed_s = rospy.get_time()
        # Dead, its port may go to a node of a rostest running beside this one, which the respawned
        # move_base's registration would then shut down: the master forgets the dead one first.
        fx.wait_for(lambda: not pid_alive(old_pid), 30.0, 'the killed move_base to be gone')
        fx.forget_killed_node('/move_base', old_uri)
        fx.wait_for(lambda: move_base_pid(default=old_pid) != old_pid, 120.0, 'roslaunch to respawn move_base')
        fx.wait_for(lambda: any(not s.task_active for s in world.statuses_between(killed_s, 1e9)), 60.0,
                    'pecc_node to close the task')
        fx.wait_for(lambda: [line for stamp, _name, _level, line in self.diagnostics
                             if stamp >= killed_s and 'move_base' in line], 30.0, 'a diagnostic naming move_base')
        task_id = [s.task_id for s in world.statuses_between(start_s, killed_s) if s.task_active][-1]
        self.assertEqual(self.ledger(task_id)['outcome'], 'lost')
        # The new move_base's DWA server starts at the YAML's 1.0 m/s; the next task's cap goes to it.
        self.assertTrue(world.move_base.wait_for_server(rospy.Duration(120.0)))
        outcome, _start_s, _end_s = world.drive(CORNER_XY)
        self.assertEqual(outcome, 'succeeded')
        config = world.planner().get_configuration(timeout=10.0)
        self.assertEqual((config['max_vel_x'], config['max_vel_trans']), (CAP_MPS, CAP_MPS))

    def test_4_sigint_and_sigterm_restore_what_pecc_node_found(self):
        planner = self.world.planner()
        for signum in (signal.SIGINT, signal.SIGTERM):
            if self.node.popen.poll() is None:
                self.node.stop()
            found = {'max_vel_x': 0.7, 'max_vel_trans': 0.75}
            planner.update_configuration(found)
            governors = fx.policy_files(self.cpu_root, 'scaling_governor')
            type(self).node = self.start_pecc('state-%d.json' % signum)
            outcome, _start_s, _end_s = self.world.drive(CORNER_XY)
            self.assertEqual(outcome, 'succeeded')
            self.assertEqual(planner.get_configuration(timeout=10.0)['max_vel_x'], CAP_MPS)
            self.node.signal(signum)
            self.assertIsNotNone(self.node.wait(30.0), 'pecc_node ended on signal %d' % signum)
            restored = planner.get_configuration(timeout=10.0)
            self.assertEqual((restored['max_vel_x'], restored['max_vel_trans']), (0.7, 0.75), signum)
            self.assertEqual(fx.policy_files(self.cpu_root, 'scaling_governor'), governors)


def pid_alive(pid):
    """pid runs (a zombie its parent has not reaped yet counts as gone)."""
    try:
        return psutil.Process(pid).status() != psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return False


def move_base_pid(default=None):
    try:
        uri = rosgraph.Master('/test_real_stack_faults').lookupNode('/move_base')
        _code, _message, pid = xmlrpc.client.ServerProxy(uri).getPid('/test_real_stack_faults')
        return pid
    except (rosgraph.MasterError, OSError, xmlrpc.client.Fault):
        return default


if __name__ == '__main__':
    rospy.init_node('test_real_stack_faults')
    rostest.rosrun('pecc_ros1', 'real_stack_faults', RealStackFaultsTest)
