#!/usr/bin/env python3
"""rostest of `pecc_evaluate --through-ros 1` (eval_through_ros.test): the real CLI, the real ROS graph.

The CLI runs in a subprocess on the grid the README measured (RS, RD_des 0.5 m, one budget of 1.15 x EE's
mean energy over seeds 0-1); ros_eval replays PECC-0 on seed 0 through sim_agr + pecc_node. Checked: the
exit status, the comparison in summary.json against its in-process twin in runs.csv (time and energy
within 1 %, as the README reports), the ROS run's own records (pecc_node's ledger and the sim's task log
in OUT/ros_graph), ros_runs.csv and report.md, and that the graph's own master is gone afterwards.

PECC-0 and not PECC-cal: PECC-0 decides once, so the twins can differ only by what the graph itself adds
(sim time on ROS timers, rail samples at 50 Hz). PECC-cal re-decides every 2.5 s on what it has measured
so far; a decision a tick later can take the neighbouring pair, and the twins then drift apart by more than
1 % (1.04 % in time once) without anything being wrong. PECC-cal through ROS is sim_demo.test's.
"""
import csv
import json
import os
import re
import shutil
import signal
import subprocess
import tempfile
import unittest

import rosgraph
import rospy
import rostest

import waiting

GRID_FLAGS = ['--routes', 'RS', '--rd-des', '0.5', '--budget-factors', '1.15', '--seeds', '2',
              '--controllers', 'pecc0', '--jobs', '1', '--no-plots', '--quiet']
SETUP = {'controller': 'PECC-0', 'route': 'RS', 'rd_des_m': 0.5, 'budget_level': 'x1.15', 'seed': 0}
# README "Evaluation": the ROS runs of this grid were within 0.4 % of their twins (time), 0.2 % (energy)
RELATIVE_TOLERANCE = 0.01
METERED_TOLERANCE = 0.02        # pecc_node's energy from the sim's noisy rails vs the sim's truth
CLI_TIMEOUT_S = 90.0            # ~30 s measured; scaled by PECC_TEST_TIMEOUT_SCALE
ANSI = re.compile(r'\x1b\[[0-9;]*m')


def read_json_lines(path):
    with open(path) as handle:
        return [json.loads(line) for line in handle if line.strip()]


def master_uri_in(roslaunch_log):
    """The ROS_MASTER_URI roslaunch announced when it started its master."""
    with open(roslaunch_log) as handle:
        text = ANSI.sub('', handle.read())
    found = re.search(r'^ROS_MASTER_URI=(\S+)', text, re.MULTILINE)
    return found.group(1) if found else None


def master_answers(uri):
    try:
        rosgraph.Master('/eval_through_ros_probe', master_uri=uri).getPid()
        return True
    except Exception:  # refused, unreachable: no master there
        return False


class EvalThroughRosTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.out_dir = tempfile.mkdtemp(prefix='pecc_eval_through_ros_')
        command = ['rosrun', 'pecc_ros1', 'pecc_evaluate', '--out', cls.out_dir, '--through-ros', '1'] + GRID_FLAGS
        process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                   universal_newlines=True, preexec_fn=os.setsid)
        try:
            cls.output, _ = process.communicate(timeout=CLI_TIMEOUT_S * waiting.TIMEOUT_SCALE)
        except subprocess.TimeoutExpired:
            os.killpg(process.pid, signal.SIGINT)   # ros_eval stops its roslaunch on the way out
            cls.output, _ = process.communicate(timeout=30.0)
            cls.output += '\n(killed after the timeout)'
        cls.status = process.returncode
        rospy.loginfo('pecc_evaluate --through-ros 1 exited %s:\n%s', cls.status, cls.output)
        summary_path = os.path.join(cls.out_dir, 'summary.json')
        cls.summary = None
        if os.path.exists(summary_path):
            with open(summary_path) as handle:
                cls.summary = json.load(handle)

    def setUp(self):
        self.assertIsNotNone(self.summary, 'pecc_evaluate wrote no summary.json:\n' + self.output)

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.out_dir, ignore_errors=True)

    def test_the_cli_succeeds_and_reports_one_comparison(self):
        self.assertEqual(self.status, 0, self.output)
        through_ros = self.summary['through_ros']
        self.assertNotIn('error', through_ros)
        self.assertEqual(through_ros['setups'], 1)
        comparison = through_ros['comparison']
        self.assertEqual((comparison['compared'], comparison['unmatched']), (1, []))
        self.assertIn('through ROS: 1 run(s) compared', self.output)

    def test_the_ros_run_is_within_one_percent_of_its_in_process_twin(self):
        run = self.summary['through_ros']['comparison']['runs'][0]
        self.assertEqual(dict((key, run[key]) for key in SETUP), SETUP, 'PECC-0 is replayed first')
        with open(os.path.join(self.out_dir, 'runs.csv')) as handle:
            twin = next(row for row in csv.DictReader(handle)
                        if row['controller'] == SETUP['controller'] and row['seed'] == str(SETUP['seed']))
        self.assertAlmostEqual(run['duration_s_in_process'], float(twin['duration_s']), places=6)
        self.assertAlmostEqual(run['energy_j_in_process'], float(twin['energy_j']), places=6)
        for field in ('duration_s', 'energy_j', 'ebu'):
            difference = run[field + '_rel_diff']
            self.assertAlmostEqual(difference, (run[field + '_ros'] - run[field + '_in_process'])
                                   / run[field + '_in_process'], places=9)
            self.assertLessEqual(abs(difference), RELATIVE_TOLERANCE, '%s differs by %.2f %% (%s / %s)' % (
                field, 100 * difference, run[field + '_in_process'], run[field + '_ros']))

    def test_the_run_went_through_sim_agr_and_pecc_node(self):
        row = self.summary['through_ros']['ros_rows'][0]
        graph_dir = os.path.join(self.out_dir, 'ros_graph')
        ledger = read_json_lines(os.path.join(graph_dir, 'pecc_ledger.jsonl'))
        tasks = read_json_lines(os.path.join(graph_dir, 'sim_tasks.jsonl'))
        self.assertEqual(len(ledger), 1)
        self.assertEqual(len(tasks), 1)
        record, task = ledger[0], tasks[0]
        self.assertEqual(record['task_id'], task['task_id'])
        # pecc_node ran the setup's mode with its budget; the sim drove the setup's route and seed
        self.assertEqual((record['mode'], record['outcome']), ('pecc0', 'succeeded'))
        self.assertAlmostEqual(record['budget_j'], row['budget_j'], delta=1e-6 * row['budget_j'])
        self.assertEqual(len(record['decisions']), 1, 'PECC-0 decides once per task')
        self.assertEqual((task['route'], task['seed'], task['outcome']), ('RS', 0, 'succeeded'))
        self.assertAlmostEqual(row['energy_j'], task['true_energy_j'], places=6)
        self.assertAlmostEqual(row['duration_s'], task['duration_s'], places=6)
        self.assertAlmostEqual(row['metered_energy_j'], record['energy_j'], places=6)
        self.assertAlmostEqual(record['energy_j'], task['true_energy_j'],
                               delta=METERED_TOLERANCE * task['true_energy_j'])
        with open(os.path.join(self.out_dir, 'ros_runs.csv')) as handle:
            self.assertEqual(len(list(csv.DictReader(handle))), 1)
        with open(os.path.join(self.out_dir, 'report.md')) as handle:
            self.assertIn('## Through ROS', handle.read())

    def test_the_graph_had_its_own_master_and_is_gone(self):
        uri = master_uri_in(os.path.join(self.out_dir, 'ros_graph', 'roslaunch.log'))
        self.assertIsNotNone(uri, 'roslaunch started no master of its own')
        self.assertNotEqual(uri.rstrip('/'), rosgraph.get_master_uri().rstrip('/'))
        self.assertFalse(master_answers(uri), 'the graph\'s master %s still runs' % uri)


if __name__ == '__main__':
    rospy.init_node('eval_through_ros_test')
    rostest.rosrun('pecc_ros1', 'eval_through_ros', EvalThroughRosTest)
