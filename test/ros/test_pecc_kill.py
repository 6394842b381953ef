#!/usr/bin/env python3
"""rostest: pecc_node killed and restarted.

- SIGKILL mid-task, then a restart on the same ledger: every task finished before the kill is in it,
  the killed task is not (nothing ran to close it), and the file reads as valid JSON lines after the
  restarted node appends to it.
- SIGKILL right at a task's end, repeatedly (the kill may land during the ledger write): after each
  restart the ledger still reads, and a line a kill cut is set aside in <ledger>.cut.
- SIGTERM mid-task, with the RD guard's limit engaged and the CPU in userspace: DWA's speed values and
  every cpufreq policy's governor and limits are back as they were before the node started.
"""
import os
import shutil
import signal
import tempfile
import time
import unittest

import rospy
import rostest
from actionlib_msgs.msg import GoalStatus
from std_msgs.msg import Float64

import pecc_fixtures as fx

DWA_START = {'max_vel_x': 0.55, 'max_vel_trans': 0.55, 'min_vel_x': 0.45, 'min_vel_trans': 0.5}
ORIGINAL_SPEEDS = (0.55, 0.55, 0.45, 0.5)


class World(object):
    def __init__(self):
        self.tmp = tempfile.mkdtemp(prefix='pecc_rostest_kill_')
        self.cpu_root = fx.make_cpufreq_tree(self.tmp)
        self.observer = fx.Observer()
        self.standin = fx.start_dwa_standin(DWA_START)
        self.params = fx.node_params(self.tmp, frequency_backend='cpufreq', cpufreq_root=self.cpu_root,
                                     pose_source='feedback', mode='pecc_delta', delta=0.5, rd_des=0.5)
        self.node = fx.start_pecc_node(self.params)
        self.rails = fx.RailPublisher()
        self.pose = fx.PosePublisher()
        self.move_base = fx.FakeMoveBase()
        self.limit_pub = rospy.Publisher('/latency_monitor/speed_cap_mps', Float64, queue_size=1, latch=True)

    @property
    def ledger_path(self):
        return self.params['ledger_path']

    def restart(self):
        self.node = fx.start_pecc_node(self.params)
        fx.wait_for(lambda: all(pub.get_num_connections() > 0 for pub in (
            self.move_base.goal_pub, self.move_base.status_pub, self.move_base.result_pub)), 15.0,
            'the restarted node to subscribe to move_base')
        # Its first /rosout lines and statuses are new: forget the old node's.
        self.observer.status = None

    def wait_decision(self, goal_id):
        fx.wait_for(lambda: self.observer.status is not None and self.observer.status.task_id == goal_id
                    and fx.finite(self.observer.status.s_max_mps), 15.0, 'a decision for %s' % goal_id)

    def run_task(self, goal_id, seconds=0.6):
        self.move_base.send_goal(goal_id)
        self.wait_decision(goal_id)
        time.sleep(seconds)
        self.move_base.finish(goal_id, GoalStatus.SUCCEEDED)

    def wait_ledger(self, goal_ids):
        return fx.wait_for(lambda: [r['task_id'] for r in fx.read_ledger(self.ledger_path)] == goal_ids
                           if os.path.exists(self.ledger_path) else False, 10.0, 'ledger %s' % goal_ids)

    def kill(self):
        status = self.node.kill()
        self.node.stop()
        return status

    def close(self):
        for part in (self.move_base, self.pose, self.rails):
            part.stop()
        self.node.stop()
        self.standin.stop()
        self.observer.close()
        shutil.rmtree(self.tmp, ignore_errors=True)


class TestKill(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.world = World()

    @classmethod
    def tearDownClass(cls):
        cls.world.close()

    def ledger_ids(self):
        return [record['task_id'] for record in fx.read_ledger(self.world.ledger_path)]

    def test_1_sigkill_mid_task_keeps_every_finished_task(self):
        world = self.world
        for goal_id in ('k1', 'k2', 'k3'):
            world.run_task(goal_id)
        world.wait_ledger(['k1', 'k2', 'k3'])
        world.move_base.send_goal('k4')
        world.wait_decision('k4')
        time.sleep(1.2)  # a few pecc_delta decisions into the task
        self.assertEqual(world.kill(), -signal.SIGKILL)
        world.move_base.forget()
        self.assertEqual(self.ledger_ids(), ['k1', 'k2', 'k3'], 'the killed task cannot be closed')
        for record in fx.read_ledger(world.ledger_path):
            self.assertEqual(record['outcome'], 'succeeded')
            self.assertGreater(record['energy_j'], 0.0)
        world.restart()
        world.run_task('k5')
        world.wait_ledger(['k1', 'k2', 'k3', 'k5'])
        with open(world.ledger_path) as stream:
            self.assertTrue(stream.read().endswith('\n'))

    def test_2_sigkill_at_task_ends_never_breaks_the_ledger(self):
        world = self.world
        expected = self.ledger_ids()
        for round_ in range(3):
            goal_id = 'e%d' % round_
            world.move_base.send_goal(goal_id)
            world.wait_decision(goal_id)
            time.sleep(1.0)
            world.move_base.finish(goal_id, GoalStatus.SUCCEEDED)
            time.sleep(0.002 * round_)  # kill at slightly different points of the task's end
            world.kill()
            world.move_base.forget()
            ids = self.ledger_ids()  # raises LedgerError if a line in the middle is broken
            self.assertIn(ids, (expected, expected + [goal_id]))
            expected = ids
            world.restart()
            world.run_task('after-%s' % goal_id)
            expected = expected + ['after-%s' % goal_id]
            world.wait_ledger(expected)

    def test_3_a_line_cut_by_a_kill_is_set_aside_at_restart(self):
        world = self.world
        expected = self.ledger_ids()
        world.kill()
        with open(world.ledger_path, 'a') as stream:
            stream.write('{"task_id": "cut-by-a-kill", "energy_j": 1')
        world.restart()
        # Logged at start-up, before /rosout reaches any subscriber: read it from the node's output.
        fx.wait_for(lambda: 'its last line was cut' in world.node.output(), 10.0, 'the warning about the cut line')
        world.run_task('k6')
        world.wait_ledger(expected + ['k6'])
        with open(world.ledger_path + '.cut') as stream:
            self.assertEqual(stream.read(), '{"task_id": "cut-by-a-kill", "energy_j": 1\n')


class TestSigterm(unittest.TestCase):
    def test_sigterm_mid_task_under_a_guard_limit_restores_dwa_and_cpufreq(self):
        world = World()
        try:
            governors = fx.policy_files(world.cpu_root, 'scaling_governor')
            minima = fx.policy_files(world.cpu_root, 'scaling_min_freq')
            maxima = fx.policy_files(world.cpu_root, 'scaling_max_freq')
            world.move_base.send_goal('t1')
            world.wait_decision('t1')
            fx.wait_for(lambda: fx.policy_files(world.cpu_root, 'scaling_governor') == ['userspace'] * 4, 10.0,
                        'the userspace governor')
            world.limit_pub.publish(Float64(0.3))
            fx.wait_for(lambda: fx.dwa_values(world.observer)[:2] == (0.3, 0.3), 10.0, 'the guard\'s 0.3 m/s')
            world.node.signal(signal.SIGTERM)
            self.assertEqual(world.node.wait(15.0), 0, world.node.output())
            fx.wait_for(lambda: fx.dwa_values(world.observer) == ORIGINAL_SPEEDS, 10.0, 'DWA as found')
            self.assertEqual(fx.policy_files(world.cpu_root, 'scaling_governor'), governors)
            self.assertEqual(fx.policy_files(world.cpu_root, 'scaling_min_freq'), minima)
            self.assertEqual(fx.policy_files(world.cpu_root, 'scaling_max_freq'), maxima)
            record = fx.read_ledger(world.ledger_path)[-1]
            self.assertEqual((record['task_id'], record['outcome']), ('t1', 'shutdown'))
        finally:
            world.close()


if __name__ == '__main__':
    rospy.init_node('pecc_test')
    rostest.rosrun('pecc_ros1', 'pecc_kill', '__main__')
