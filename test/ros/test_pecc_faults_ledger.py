#!/usr/bin/env python3
"""rostest: the ledger's disk faults.

A directory as ~ledger_path stops the node at start, saying so. Garbage lines in an existing ledger are
moved to .bad at start and the ledger reads again. A ledger that blocks (a FIFO in its place, as a hung
disk) never holds the node: ~status goes on, ledger_error and /diagnostics ERROR "ledger not written: N
task(s) pending" say it, and SIGINT ends the node in time with every task in the fallback file beside
ROS_HOME's log, whose path the log names. A ledger read-only for 2 s loses nothing: what was kept in
memory goes to disk with the next record (within 1 s of it), or at the retry, in task order, once each.
"""
import os
import signal
import tempfile
import threading
import time
import unittest

import rospkg
import rospy
import rostest
from actionlib_msgs.msg import GoalStatus

import pecc_fixtures as fx
from pecc_ros1.ledger import read_ledger

FALLBACK = os.path.join(rospkg.get_log_dir(), 'pecc_ledger_unwritten.jsonl')
LEDGER_RETRY_S = 5.0  # LedgerWriter's retry_s, as pecc_node makes it


class TestLedgerFaults(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix='pecc_rostest_')
        self.ledger_path = os.path.join(self.tmp, 'ledger.jsonl')
        self.observer = fx.Observer()
        self.processes = []
        self.parts = []

    def tearDown(self):
        if os.path.exists(self.ledger_path) and not os.path.isfile(self.ledger_path):
            threading.Thread(target=lambda: open(self.ledger_path, 'rb').read(), daemon=True).start()
        fx.close_world(self.parts, self.processes, self.observer, self.tmp)

    def test_a_directory_as_ledger_path_is_refused_at_start(self):
        os.mkdir(self.ledger_path)
        process = fx.start_pecc_node(fx.node_params(self.tmp), wait=False)
        code = process.wait(30.0)
        output = process.output()
        process.stop()
        self.assertIsNotNone(code, output)
        self.assertNotEqual(code, 0, output)
        self.assertIn('pecc_node cannot start: ~ledger_path %s: is a directory' % self.ledger_path, output)

    def start_world(self, **params):
        self.processes.append(fx.start_dwa_standin())
        node = fx.start_pecc_node(fx.node_params(self.tmp, pose_source='feedback', mode='fixed', fixed_f_hz=0.0,
                                                 fixed_s_max_mps=1.0, ledger_path=self.ledger_path, **params))
        self.processes.insert(0, node)
        self.parts = [fx.RailPublisher(), fx.PosePublisher(), fx.FakeMoveBase()]
        return node, self.parts[2]

    def run_task(self, move_base, goal_id, finish=True):
        move_base.send_goal(goal_id)
        fx.wait_for(lambda: self.observer.status and self.observer.status.task_id == goal_id, 5.0, goal_id)
        time.sleep(0.3)
        if finish:
            move_base.finish(goal_id, GoalStatus.SUCCEEDED)
            fx.wait_for(lambda: self.observer.status and not self.observer.status.task_active, 5.0, 'its end')

    def test_garbage_is_set_aside_and_a_blocking_ledger_never_holds_the_node(self):
        with open(self.ledger_path, 'w') as stream:
            stream.write('{"task_id": "old"}\nan editor was here\n')
        node, move_base = self.start_world()
        self.assertEqual(open(self.ledger_path + '.bad').read(), 'an editor was here\n')
        self.run_task(move_base, 'l1')
        fx.wait_for(lambda: [r['task_id'] for r in read_ledger(self.ledger_path)] == ['old', 'l1'], 5.0,
                    'l1 in the ledger')
        os.remove(self.ledger_path)
        os.mkfifo(self.ledger_path)  # every write from now on blocks in open(), as on a hung disk
        if os.path.exists(FALLBACK):
            os.remove(FALLBACK)
        self.run_task(move_base, 'l2')
        fx.wait_for(lambda: self.observer.status.ledger_error, 10.0, 'ledger_error')
        level, message, values = fx.wait_for(
            lambda: self.observer.diagnostic('Ledger') and self.observer.diagnostic('Ledger')[0] == 2
            and self.observer.diagnostic('Ledger'), 5.0, 'the Ledger ERROR')
        self.assertIn('ledger not written: 1 task(s) pending', message)
        statuses = self.observer.statuses
        self.run_task(move_base, 'l3', finish=False)  # the node goes on: a task starts and is metered
        fx.wait_for(lambda: self.observer.statuses > statuses + 5, 5.0, '~status going on')
        started = time.monotonic()
        node.signal(signal.SIGINT)
        self.assertIsNotNone(node.wait(20.0), 'SIGINT ends the node with the ledger blocked')
        self.assertLess(time.monotonic() - started, 12.0)
        self.assertIn(FALLBACK, node.output())
        saved = read_ledger(FALLBACK)
        self.assertEqual([(r['task_id'], r['outcome']) for r in saved], [('l2', 'succeeded'), ('l3', 'shutdown')])

    def ledger_ids(self):
        return [r['task_id'] for r in read_ledger(self.ledger_path)] if os.path.exists(self.ledger_path) else []

    def test_a_ledger_read_only_for_2_s_takes_the_kept_records_at_the_next_one_or_the_retry(self):
        directory = os.path.join(self.tmp, 'ledger_dir')
        os.mkdir(directory)
        self.ledger_path = os.path.join(directory, 'ledger.jsonl')
        node, move_base = self.start_world()
        self.run_task(move_base, 'k1')
        fx.wait_for(lambda: self.ledger_ids() == ['k1'], 5.0, 'k1 in the ledger')
        read_only = fx.ReadOnly(directory)
        read_only.set()  # the ledger's disk remounted read-only
        started = time.monotonic()
        self.run_task(move_base, 'k2')
        fx.wait_for(lambda: self.observer.status.ledger_error, 5.0, 'ledger_error')
        self.run_task(move_base, 'k3')
        time.sleep(max(0.0, 2.0 - (time.monotonic() - started)))  # the fault lasts 2 s
        self.assertEqual(self.ledger_ids(), ['k1'])
        read_only.clear()
        self.run_task(move_base, 'k4')  # the next record: everything kept goes with it, at once
        fx.wait_for(lambda: self.ledger_ids() == ['k1', 'k2', 'k3', 'k4'], 1.0, 'k2, k3 and k4 on disk')
        last = read_ledger(self.ledger_path)[-1]
        # Within 1 s of the record (its end stamp, wall time here), not at the 5 s retry: the file says when.
        self.assertLess(os.stat(self.ledger_path).st_mtime - last['end_stamp_s'], 1.0)
        fx.wait_for(lambda: not self.observer.status.ledger_error, 5.0, 'ledger_error cleared')
        self.assertTrue(self.observer.rosout_lines(containing='3 record(s) kept in memory are on disk now'))
        # No next record: the retry takes what was kept, LEDGER_RETRY_S after the failed write.
        read_only.set()
        self.run_task(move_base, 'k5')
        fx.wait_for(lambda: self.observer.status.ledger_error, 5.0, 'ledger_error again')
        read_only.clear()
        fx.wait_for(lambda: self.ledger_ids() == ['k1', 'k2', 'k3', 'k4', 'k5'], LEDGER_RETRY_S + 1.0, 'k5 on disk')
        last = read_ledger(self.ledger_path)[-1]
        self.assertLess(os.stat(self.ledger_path).st_mtime - last['end_stamp_s'], LEDGER_RETRY_S + 1.0)
        level, message, values = fx.wait_for(
            lambda: self.observer.diagnostic('Ledger') and self.observer.diagnostic('Ledger')[0] == 0
            and self.observer.diagnostic('Ledger'), 5.0, 'the Ledger OK again')
        self.assertIn('5 task(s) written', message)
        node.signal(signal.SIGINT)
        self.assertIsNotNone(node.wait(20.0))
        self.assertEqual(self.ledger_ids(), ['k1', 'k2', 'k3', 'k4', 'k5'], 'none written twice')


if __name__ == '__main__':
    rospy.init_node('pecc_test')
    rostest.rosrun('pecc_ros1', 'pecc_faults_ledger', TestLedgerFaults)
