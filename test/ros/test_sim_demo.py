#!/usr/bin/env python3
"""rostest of the README's main job: launch/sim_demo.launch as shipped, demo_client's results (sim_demo.test).

The .test file includes sim_demo.launch (two controllers, route RS); this node waits for demo_client's
summary.json and checks it against the other records of the same runs: pecc_node's ledger (one line per
run, the budget it was given) and the simulator's task log (the true energy). It also runs
`rosrun pecc_ros1 sim_demo` with --help and with bad arguments, which must answer without launching.
"""
import functools
import json
import math
import os
import signal
import subprocess
import unittest
import xml.etree.ElementTree as ElementTree

import rosgraph
import rospkg
import rospy
import rostest

import waiting
from pecc_ros1.ros.tools.processes import free_port

ROUTE = 'RS'
SEED = 3                        # sim_demo.launch's default seed
RUN_DISTANCE_M = (65.0, 90.0)   # RS is 71 m; seed 3 adds one small detour
METERED_TOLERANCE = 0.02        # pecc_node's energy from the noisy 50 Hz rails vs the sim's truth
OVERRUN_EBU = 1.02              # the paper's overrun threshold

wait_for = functools.partial(waiting.wait_for, period_s=0.2)


def read_json_lines(path):
    with open(path) as handle:
        return [json.loads(line) for line in handle if line.strip()]


def node_registered(name):
    """Whether the master knows name (the node publishes, subscribes or serves something)."""
    publishers, subscribers, services = rosgraph.Master(rospy.get_name()).getSystemState()
    return any(name in nodes for _topic, nodes in publishers + subscribers + services)


def run_sim_demo(*arguments):
    """rosrun pecc_ros1 sim_demo ARGUMENTS: (exit status, stdout, stderr). Pointed at a master URI nobody
    serves, so that a runner which wrongly launched would not touch this test's graph; killed after 20 s."""
    env = dict(os.environ, ROS_MASTER_URI='http://localhost:%d' % free_port())
    process = subprocess.Popen(['rosrun', 'pecc_ros1', 'sim_demo'] + list(arguments), env=env,
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, universal_newlines=True,
                               preexec_fn=os.setsid)
    try:
        out, err = process.communicate(timeout=20.0 * waiting.TIMEOUT_SCALE)
    except subprocess.TimeoutExpired:
        os.killpg(process.pid, signal.SIGINT)
        out, err = process.communicate(timeout=30.0)
        raise AssertionError('sim_demo %s did not return at once (it launched?): %s' % (' '.join(arguments), err))
    return process.returncode, out, err


class SimDemoTest(unittest.TestCase):
    def setUp(self):
        self.work_dir = rospy.get_param('~work_dir')
        self.controllers = str(rospy.get_param('~controllers')).split()
        self.budget_factor = float(rospy.get_param('~budget_factor'))

    def _summary(self):
        path = os.path.join(self.work_dir, 'summary.json')
        if not os.path.exists(path):
            return None
        with open(path) as handle:
            return json.load(handle)   # written whole (renamed into place) by demo_client

    def test_demo_client_summary_matches_the_ledger_and_the_sim(self):
        summary = wait_for(self._summary, 60.0, "demo_client's summary.json in %s" % self.work_dir)
        # the client ended by itself once it had written the summary
        wait_for(lambda: not node_registered('/demo_client'), 15.0, 'demo_client to exit')
        runs = summary['runs']
        self.assertEqual([run['controller'] for run in runs], self.controllers)
        self.assertEqual(summary['route'], ROUTE)

        # the printed table: header, rule, one row per controller, each succeeded
        table = summary['table']
        self.assertEqual(table[0].split()[0], 'controller')
        rows = table[2:]
        self.assertEqual([row.split()[:2] for row in rows], [[name, 'succeeded'] for name in self.controllers])

        ledger = read_json_lines(os.path.join(self.work_dir, 'pecc_ledger.jsonl'))
        sim_tasks = dict((task['task_id'], task) for task in
                         read_json_lines(os.path.join(self.work_dir, 'sim_tasks.jsonl')))
        self.assertEqual([record['task_id'] for record in ledger], [run['goal_id'] for run in runs],
                         'one ledger line per run, in order')
        self.assertEqual(sorted(sim_tasks), sorted(run['goal_id'] for run in runs))
        for run, record in zip(runs, ledger):
            task = sim_tasks[run['goal_id']]
            name = run['controller']
            self.assertEqual(run['outcome'], 'succeeded', name)
            self.assertEqual((record['mode'], record['outcome']), (name, 'succeeded'))
            self.assertEqual((task['route'], task['seed'], task['outcome']), (ROUTE, SEED, 'succeeded'))
            self.assertGreater(run['energy_j'], 0.0, name)
            self.assertAlmostEqual(run['energy_j'], record['energy_j'], places=6)
            self.assertAlmostEqual(run['true_energy_j'], task['true_energy_j'], places=6)
            self.assertAlmostEqual(run['energy_j'], run['true_energy_j'],
                                   delta=METERED_TOLERANCE * run['true_energy_j'], msg=name)
            self.assertAlmostEqual(run['duration_s'], task['duration_s'], delta=0.5)
            self.assertTrue(RUN_DISTANCE_M[0] < run['distance_m'] < RUN_DISTANCE_M[1], run['distance_m'])
            self.assertGreaterEqual(len(run['pairs']), 1, name)
            # latency_monitor is wired: the run's planning cycles were measured
            self.assertTrue(0.1 < run['latency_mean_s'] < 2.0, run['latency_mean_s'])
            self.assertTrue(math.isfinite(run['observed_rd_max_m']) and run['observed_rd_max_m'] > 0.0)

        # the PECC runs' budget: budget_factor x the energy pecc_node measured on the EE run, given to pecc_node
        ee, pecc_runs = runs[0], runs[1:]
        self.assertTrue(summary['budget_from_ee'])
        self.assertAlmostEqual(summary['budget_factor'], self.budget_factor)
        budget_j = summary['budget_j']
        self.assertAlmostEqual(budget_j, self.budget_factor * ee['energy_j'], delta=1e-9 * budget_j)
        for run in pecc_runs:
            self.assertAlmostEqual(run['ledger_budget_j'], budget_j, delta=1e-6 * budget_j)
            # what the demo shows: PECC spends the budget EE leaves (without overrunning it) on speed
            ebu = run['energy_j'] / budget_j
            self.assertTrue(ee['energy_j'] / budget_j < ebu <= OVERRUN_EBU, '%s EBU %.3f' % (run['controller'], ebu))
            self.assertLess(run['duration_s'], ee['duration_s'], run['controller'])
        rospy.loginfo('sim_demo: %s', '; '.join('%s %.1f s %.1f J (true %.1f J)' % (
            run['controller'], run['duration_s'], run['energy_j'], run['true_energy_j']) for run in runs))

    def test_sim_demo_help_lists_the_launch_arguments(self):
        status, out, _err = run_sim_demo('--help')
        self.assertEqual(status, 0)
        launch = os.path.join(rospkg.RosPack().get_path('pecc_ros1'), 'launch', 'sim_demo.launch')
        # (an <arg value=...> is the launch file's own, not the caller's)
        names = [arg.get('name') for arg in ElementTree.parse(launch).getroot().findall('arg')
                 if arg.get('value') is None]
        listed = [line.split()[0] for line in out.splitlines() if line.startswith('  ')]
        self.assertEqual(listed, [name for name in names if name != 'demo_client_required'])

    def test_sim_demo_refuses_bad_arguments_without_launching(self):
        for arguments, named in ((['route:=PT', 'controlers:=ee'], "'controlers'"), (['route=PT'], "'route=PT'"),
                                 (['demo_client_required:=true'], 'demo_client_required')):
            status, _out, err = run_sim_demo(*arguments)
            self.assertEqual(status, 2, err)
            self.assertIn(named, err)


if __name__ == '__main__':
    rospy.init_node('sim_demo_test')
    rostest.rosrun('pecc_ros1', 'sim_demo', SimDemoTest)
