#!/usr/bin/env python3
"""rostest: `rosrun pecc_ros1 profile_sweep --backend ros` against the simulated AGR (sweep_sim_agr.test).

The command a user runs (README, "Profiling: profile_sweep", ros backend), with the route file the
README names (config/routes/sim_profiling.yaml), over a two-pair grid x 1 run. Its CSV is checked
against sim_agr's ground truth for each run (/sim_agr/last_task: the pair the sim actually drove at,
its true energy, distance, duration, mean e2e latency and RD), and against the route's length.
"""
import json
import math
import os
import shutil
import subprocess
import tempfile
import threading
import time
import unittest

import rospkg
import rospy
import rostest
from std_msgs.msg import String

from pecc_ros1.sim import compute
from pecc_ros1.sim.routes import get_route
from pecc_ros1.sweep_log import rail_column, read_runs
import waiting

SIM = '/sim_agr'
F_LOW_HZ = 1113.6e6
F_MAX_HZ = 2265.6e6
S_MAX_MPS = 2.0
PAIRS = [(F_LOW_HZ, S_MAX_MPS), (F_MAX_HZ, S_MAX_MPS)]  # the grid {F_LOW, F_MAX} x {S_MAX}
ROUTE = 'profiling'
MOTOR_RAIL = compute.MOTOR_RAIL
# The sweep meters from its goal's send to its result's arrival, the sim from the goal's acceptance to
# the goal: the idle power over that gap (longer on a loaded machine) and the rails' sensor noise are
# all that may differ, except on the motor rail: the energy meter drops negative samples (README, Known
# limits), so the motors' regeneration is not subtracted (measured: +6.7 % at 2.27 GHz, 2.0 m/s).
RAIL_TOLERANCE = 0.015
MOTOR_TOLERANCE = (0.015, 0.10)   # below, above the sim's net motor energy (fraction of it)
ENERGY_TOLERANCE = (0.015, 0.035)
DURATION_TOLERANCE_S = 1.0
DISTANCE_TOLERANCE_M = 0.5
LATENCY_TOLERANCE = 0.02   # the sweep pairs scans and commands from outside, the sim from inside
# /cmd_vel carries no stamp: the sweep stamps each command on arrival, so a receive thread that waits for
# the GIL adds its wait, times the sim's speed-up, to the latency it measures (never takes any away).
DELIVERY_LAG_WALL_S = 0.005
RECEIVE_STALL_WALL_S = 0.05  # the largest latency can come from one such wait: allowed once, for the max
SWEEP_TIMEOUT_S = 120.0    # wall; the .test's time-limit is 150 s


def route_tasks(summaries):
    """The sim's summaries of driven routes (not the start poses the sweep goes back to), by pair."""
    tasks = {}
    for summary in summaries:
        if summary['kind'] == 'route':
            tasks.setdefault((summary['f_hz'], summary['s_max_mps']), []).append(summary)
    return tasks


class TestSweepSimAgr(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node('sweep_sim_agr_probe')
        cls.tmp = tempfile.mkdtemp(prefix='pecc_sweep_sim_agr_')
        cls.lock = threading.Lock()
        cls.summaries = []
        rospy.Subscriber(SIM + '/last_task', String, cls._on_task, queue_size=10)
        cls.cpu_root = waiting.wait_for(lambda: rospy.get_param(SIM + '/cpufreq_root', ''), 30.0,
                                        SIM + '/cpufreq_root (sim_agr up)')

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    @classmethod
    def _on_task(cls, message):
        with cls.lock:
            cls.summaries.append(json.loads(message.data))

    def sweep(self, out):
        goals = os.path.join(rospkg.RosPack().get_path('pecc_ros1'), 'config', 'routes', 'sim_profiling.yaml')
        command = ['rosrun', 'pecc_ros1', 'profile_sweep', '--backend', 'ros', '--goals', goals, '--out', out,
                   '--cpufreq-root', self.cpu_root, '--f-hz', ','.join('%.0f' % f for f in (F_LOW_HZ, F_MAX_HZ)),
                   '--s-max-list', '%.1f' % S_MAX_MPS, '--runs', '1', '--settle-s', '0.2', '--quiet']
        started = time.monotonic()
        done = subprocess.run(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                              timeout=SWEEP_TIMEOUT_S)
        rospy.loginfo('profile_sweep took %.1f s of wall time', time.monotonic() - started)
        return done.returncode, done.stdout.decode(errors='replace')

    def test_sweep_of_the_profiling_route(self):
        out = os.path.join(self.tmp, 'sweep.csv')
        returncode, output = self.sweep(out)
        self.assertEqual(returncode, 0, output)
        self.assertIn('2 runs recorded now (0 failed)', output)
        runs = read_runs(out)
        # the sim's summary of the last run is latched: it may reach us after the sweep's result
        waiting.wait_for(lambda: sum(map(len, route_tasks(self.snapshot()).values())) >= len(PAIRS), 10.0,
                         'the sim\'s summaries of both routes driven')
        tasks = route_tasks(self.snapshot())
        self.assertEqual(sorted((run['f_hz'], run['s_max_mps']) for run in runs), sorted(PAIRS), output)
        self.assertEqual(sorted(tasks), sorted(PAIRS), 'the pairs the sim drove at')
        route_length_m = get_route(ROUTE).length_m
        speedup = rospy.get_param(SIM + '/speedup')
        delivery_lag_s = DELIVERY_LAG_WALL_S * speedup
        for run in runs:
            where = 'f %.4g GHz, s_max %.1f m/s' % (run['f_hz'] / 1e9, run['s_max_mps'])
            self.assertEqual(len(tasks[(run['f_hz'], run['s_max_mps'])]), 1, where)
            truth = tasks[(run['f_hz'], run['s_max_mps'])][0]
            rospy.loginfo('%s: sweep row %r; sim summary %r', where, run, truth)
            self.assertEqual(run['run'], 0, where)
            self.assertEqual(run['route'], ROUTE, where)
            self.assertTrue(run['succeeded'], where)
            self.assertEqual(truth['outcome'], 'succeeded', where)
            self.assertFalse(truth['teleported'], where + ': the sweep drives to the start pose itself')
            for rail in compute.RAILS:
                column = rail_column(rail.lower())
                self.assertIn(column, run, where)
                self.assertTrue(math.isfinite(run[column]), '%s: %s' % (where, column))
                true_j = truth['rail_energy_j'][rail]
                below, above = MOTOR_TOLERANCE if rail == MOTOR_RAIL else (RAIL_TOLERANCE, RAIL_TOLERANCE)
                self.assertWithin(run[column] * run['duration_s'], true_j, below * true_j + 0.5,
                                  above * true_j + 0.5, '%s: %s energy' % (where, rail))
            self.assertAlmostEqual(run['power_w'], sum(run[rail_column(r.lower())] for r in compute.RAILS),
                                   places=6, msg=where)
            self.assertAlmostEqual(run['energy_j'], run['power_w'] * run['duration_s'], places=6, msg=where)
            self.assertWithin(run['energy_j'], truth['true_energy_j'], ENERGY_TOLERANCE[0] * truth['true_energy_j'],
                              ENERGY_TOLERANCE[1] * truth['true_energy_j'], where + ': energy')
            self.assertAlmostEqual(run['duration_s'], truth['duration_s'], delta=DURATION_TOLERANCE_S, msg=where)
            self.assertAlmostEqual(run['distance_m'], truth['distance_m'], delta=DISTANCE_TOLERANCE_M, msg=where)
            self.assertAlmostEqual(run['distance_m'], route_length_m, delta=0.02 * route_length_m, msg=where)
            self.assertAlmostEqual(run['avg_speed_mps'], run['distance_m'] / run['duration_s'], places=6, msg=where)
            self.assertLessEqual(run['avg_speed_mps'], S_MAX_MPS, where)
            for column in ('latency_mean_s', 'latency_p95_s', 'latency_max_s', 'rd_m'):
                self.assertTrue(math.isfinite(run[column]) and run[column] > 0.0, '%s: %s' % (where, column))
            self.assertLessEqual(run['latency_mean_s'], run['latency_p95_s'], where)
            self.assertLessEqual(run['latency_p95_s'], run['latency_max_s'], where)
            for column in ('latency_mean_s', 'latency_p95_s'):
                self.assertWithin(run[column], truth[column], LATENCY_TOLERANCE * truth[column],
                                  LATENCY_TOLERANCE * truth[column] + delivery_lag_s, '%s: %s' % (where, column))
            # no latency spanning the idle time before the run (a scan left over from the previous goal)
            self.assertLess(run['latency_max_s'], 1.5 * truth['latency_p95_s'] + RECEIVE_STALL_WALL_S * speedup, where)
            rd_lag_m = truth['rd_m'] * delivery_lag_s / truth['latency_mean_s']
            self.assertWithin(run['rd_m'], truth['rd_m'], 0.03 * truth['rd_m'], 0.03 * truth['rd_m'] + rd_lag_m,
                              where + ': RD')
        by_f = dict((run['f_hz'], run) for run in runs)
        # the frequency reached the sim's planning loop: slower CPU, longer e2e latency
        self.assertGreater(by_f[F_LOW_HZ]['latency_mean_s'], 1.2 * by_f[F_MAX_HZ]['latency_mean_s'])

    def assertWithin(self, value, expected, below, above, what):
        self.assertTrue(expected - below <= value <= expected + above, '%s: %r not in [%r - %r, %r + %r]'
                        % (what, value, expected, below, expected, above))

    def snapshot(self):
        with self.lock:
            return list(self.summaries)


if __name__ == '__main__':
    rostest.rosrun('pecc_ros1', 'sweep_sim_agr', TestSweepSimAgr)
