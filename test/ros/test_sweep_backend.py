#!/usr/bin/env python3
"""rostest: profile_sweep's ros backend sets each pair through pecc_node's actuators (DWA cap by
dynamic_reconfigure, CPU frequency by cpufreq), drives the route's goals through move_base, records the
rails' mean power, e2e latency, distance, speed and RD per run, records an unreachable goal as a failed
run, restores DWA and cpufreq at the end, and its command line resumes a log (the fake robot:
sweep_fake_robot.py, whose rails, latency and speed are known functions of the pair)."""
import io
import math
import os
import shutil
import subprocess
import sys
import tempfile
import threading
import time
import unittest

import rospkg
import rospy
import rostest
from dynamic_reconfigure.client import Client
from std_msgs.msg import Float64

from pecc_ros1.profiling import cli, grid, sweep
from pecc_ros1.testing import fake_sysfs
from pecc_ros1.ros.tools import sweep_backend
from pecc_ros1.sweep_log import SweepLog, read_runs

F_MAX_HZ = 2265.6e6
F_LOW_HZ = 1113.6e6
BASE_LATENCY_S = 0.04
ROUTE_LENGTH_M = 1.2
ROUTE_YAML = """name: fake_L
frame_id: map
start: {x: 0.0, y: 0.0, yaw: 0.0}
goals:
  - {x: 0.8, y: 0.0, yaw: 0.0}
  - {x: 0.8, y: 0.4, yaw: 1.5708}
"""
UNREACHABLE_YAML = """name: fake_L
start: {x: 0.0, y: 0.0}
goals:
  - {x: 0.4, y: 0.0}
  - {x: 99.0, y: 0.0}
"""


def cpu_power_w(f_hz):  # as sweep_fake_robot.py
    return 1.0 + 2.0 * f_hz / F_MAX_HZ


class TestSweepBackend(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node('sweep_probe')
        cls.tmp = tempfile.mkdtemp(prefix='pecc_sweep_test_')
        cls.cpu_root = fake_sysfs.cpu_root_of(rospy.get_param('~sysfs_root'))
        deadline = time.monotonic() + 30.0
        while not os.path.isdir(cls.cpu_root) and time.monotonic() < deadline:
            time.sleep(0.1)
        cls.route_file = cls.write('route.yaml', ROUTE_YAML)
        cls.unreachable_file = cls.write('unreachable.yaml', UNREACHABLE_YAML)

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    @classmethod
    def write(cls, name, text):
        path = os.path.join(cls.tmp, name)
        with io.open(path, 'w') as stream:
            stream.write(text)
        return path

    def arguments(self, out, route_file, *extra):
        return ['--backend', 'ros', '--out', out, '--goals', route_file, '--rails-ns', '/fake_ina',
                '--cpufreq-root', self.cpu_root, '--settle-s', '0.2', '--connect-timeout-s', '20'] + list(extra)

    def backend(self, out, route_file, *extra):
        args = cli.build_parser(sweep_backend.add_ros_arguments).parse_args(self.arguments(out, route_file, *extra))
        return sweep_backend.backend_from_args(args)

    def governor(self):
        with io.open(os.path.join(self.cpu_root, 'cpufreq', 'policy0', 'scaling_governor')) as stream:
            return stream.read().strip()

    def dwa_max_vel_x(self):
        client = Client('/move_base/DWAPlannerROS', timeout=10)
        try:
            return client.get_configuration(timeout=10)['max_vel_x']
        finally:
            client.close()

    def test_1_small_grid_in_process(self):
        out = os.path.join(self.tmp, 'sweep.csv')
        backend = self.backend(out, self.route_file)
        self.assertEqual(backend.rail_names(), ['cpu', 'motors'])  # ~total is the sum, not a rail
        plan = grid.sweep_plan([F_LOW_HZ, F_MAX_HZ], [0.8, 1.6], 1)
        try:
            result = sweep.run_sweep(backend, SweepLog(out), plan, progress=False)
        finally:
            backend.close()
        self.assertEqual((result.recorded, result.failed), (4, 0))
        runs = read_runs(out)
        self.assertEqual(len(runs), 4)
        for run in runs:
            where = 'f %.4g GHz, s_max %.1f' % (run['f_hz'] / 1e9, run['s_max_mps'])
            latency_s = BASE_LATENCY_S * F_MAX_HZ / run['f_hz']
            self.assertTrue(run['succeeded'], where)
            self.assertEqual(run['route'], 'fake_L')
            self.assertAlmostEqual(run['distance_m'], ROUTE_LENGTH_M, delta=0.03, msg=where)
            self.assertAlmostEqual(run['power_cpu_w'], cpu_power_w(run['f_hz']), delta=0.02, msg=where)
            self.assertAlmostEqual(run['latency_mean_s'], latency_s, delta=0.015, msg=where)
            self.assertLessEqual(run['latency_mean_s'], run['latency_p95_s'])
            self.assertLessEqual(run['latency_p95_s'], run['latency_max_s'])
            self.assertAlmostEqual(run['rd_m'], run['s_max_mps'] * run['latency_mean_s'], delta=0.01, msg=where)
            self.assertGreater(run['avg_speed_mps'], 0.6 * run['s_max_mps'], where)
            self.assertLessEqual(run['avg_speed_mps'], run['s_max_mps'] * 1.02, where)
            # the motors draw 5 W per m/s while moving: their mean is 5 x the average speed
            self.assertAlmostEqual(run['power_motors_w'], 5.0 * run['avg_speed_mps'],
                                   delta=0.15 * run['power_motors_w'])
            self.assertAlmostEqual(run['energy_j'], run['power_w'] * run['duration_s'], places=6)
            self.assertAlmostEqual(run['power_w'], run['power_cpu_w'] + run['power_motors_w'], places=6)
        by_pair = dict(((r['f_hz'], r['s_max_mps']), r) for r in runs)
        self.assertLess(by_pair[(F_MAX_HZ, 1.6)]['duration_s'], by_pair[(F_MAX_HZ, 0.8)]['duration_s'])
        self.assertGreater(by_pair[(F_LOW_HZ, 0.8)]['latency_mean_s'], by_pair[(F_MAX_HZ, 0.8)]['latency_mean_s'])
        # restored: DWA's cap and the cpufreq governor found at start
        self.assertAlmostEqual(self.dwa_max_vel_x(), 0.55, places=6)
        self.assertEqual(self.governor(), 'schedutil')

    def test_2_unreachable_goal_is_a_failed_run(self):
        backend = self.backend(os.path.join(self.tmp, 'unused.csv'), self.unreachable_file)
        try:
            record = backend.run_pair(F_MAX_HZ, 1.6, 0)
        finally:
            backend.close()
        self.assertFalse(record['succeeded'])
        self.assertAlmostEqual(record['distance_m'], 0.4, delta=0.03)  # the reachable goal was driven
        self.assertAlmostEqual(self.dwa_max_vel_x(), 0.55, places=6)

    def test_3_command_line_sweeps_and_resumes(self):
        out = os.path.join(self.tmp, 'cli.csv')
        script = os.path.join(rospkg.RosPack().get_path('pecc_ros1'), 'scripts', 'profile_sweep')
        command = [sys.executable, script] + self.arguments(out, self.route_file, '--f-hz', '%.0f' % F_MAX_HZ,
                                                            '--s-max-list', '1.6,0.8', '--runs', '1', '--quiet')
        first = subprocess.run(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, timeout=120)
        self.assertEqual(first.returncode, 0, first.stdout.decode())
        self.assertEqual(len(read_runs(out)), 2)
        again = subprocess.run(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, timeout=120)
        self.assertEqual(again.returncode, 0, again.stdout.decode())
        self.assertIn('0 runs recorded now (0 failed), 2 were already done', again.stdout.decode())
        self.assertEqual(len(read_runs(out)), 2)
        self.assertEqual(self.governor(), 'schedutil')

    def test_4_missing_move_base_stops_with_a_message(self):
        out = os.path.join(self.tmp, 'none.csv')
        args = cli.build_parser(sweep_backend.add_ros_arguments).parse_args(
            self.arguments(out, self.route_file, '--move-base', '/nowhere', '--connect-timeout-s', '1',
                           '--f-hz', '%.0f' % F_MAX_HZ, '--s-max-list', '0.8', '--runs', '1', '--quiet'))
        stream = io.StringIO()
        self.assertEqual(cli.run_cli(args, sweep_backend.backend_from_args(args), stream), 1)
        self.assertIn('move_base action server /nowhere not available', stream.getvalue())
        self.assertFalse(os.path.exists(out))
        self.assertEqual(self.governor(), 'schedutil')

    def test_5_dwa_cap_range_comes_from_the_server_descriptions(self):
        # cfg/DWAPlanner.cfg, as DWA's own: max_vel_x has no range, max_vel_trans 0..inf
        self.assertEqual(sweep_backend.dwa_cap_range('/move_base/DWAPlannerROS', 10.0), (0.0, math.inf))

    def advertise_later(self, topic, delay_s):
        """A rail publisher that registers delay_s from now, as a second INA chip found later would."""
        publishers = []
        timer = threading.Timer(delay_s, lambda: publishers.append(rospy.Publisher(topic, Float64, queue_size=1)))
        timer.start()
        self.addCleanup(timer.cancel)
        self.addCleanup(lambda: [publisher.unregister() for publisher in publishers])

    def test_6_a_rail_advertised_late_is_still_in_the_sweep(self):
        first = rospy.Publisher('/late_ina/cpu', Float64, queue_size=1)
        self.addCleanup(first.unregister)
        self.advertise_later('/late_ina/motors', 1.0)
        rails = sweep_backend.discover_rails('/late_ina', 20.0)
        self.assertEqual(sorted(rails), ['cpu', 'motors'])

    def test_7_discovery_waits_for_every_rail_ina_publisher_names(self):
        rospy.set_param('/named_ina/rails', ['CPU', 'MOTORS', 'GPU'])
        self.addCleanup(rospy.delete_param, '/named_ina/rails')
        first = rospy.Publisher('/named_ina/cpu', Float64, queue_size=1)
        self.addCleanup(first.unregister)
        self.advertise_later('/named_ina/motors', sweep_backend.RAILS_STABLE_S + 1.0)  # beyond the stable wait
        with self.assertRaises(sweep_backend.BackendError) as caught:
            sweep_backend.discover_rails('/named_ina', sweep_backend.RAILS_STABLE_S + 3.0)
        self.assertIn('/named_ina/rails names cpu, gpu, motors, but /named_ina/gpu is not advertised',
                      str(caught.exception))
        self.advertise_later('/named_ina/gpu', 0.5)
        self.assertEqual(sorted(sweep_backend.discover_rails('/named_ina', 20.0)), ['cpu', 'gpu', 'motors'])

    def test_8_a_log_recorded_with_other_rails_is_refused_before_the_sweep(self):
        out = os.path.join(self.tmp, 'other_rails.csv')
        log = SweepLog(out)
        record = dict((name, 1.0) for name in ('duration_s', 'distance_m', 'energy_j', 'power_w', 'latency_mean_s',
                                               'latency_p95_s', 'latency_max_s', 'avg_speed_mps', 'rd_m'))
        record.update(f_hz=F_MAX_HZ, s_max_mps=0.8, run=0, route='fake_L', succeeded=True, power_cpu_w=1.0)
        log.append(record)
        script = os.path.join(rospkg.RosPack().get_path('pecc_ros1'), 'scripts', 'profile_sweep')
        command = [sys.executable, script] + self.arguments(out, self.route_file, '--f-hz', '%.0f' % F_MAX_HZ,
                                                            '--s-max-list', '0.8', '--runs', '2', '--quiet')
        result = subprocess.run(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, timeout=120,
                                universal_newlines=True)
        self.assertEqual(result.returncode, 2, result.stderr)
        self.assertIn('profile_sweep: rails: cpu (/fake_ina/cpu), motors (/fake_ina/motors)\n', result.stderr)
        self.assertIn('%s was recorded with the rails power_cpu_w; this sweep meters power_cpu_w, power_motors_w '
                      '(not metered now: none; new: power_motors_w)' % out, result.stderr)
        self.assertEqual(len(read_runs(out)), 1)
        self.assertEqual(self.governor(), 'schedutil')


if __name__ == '__main__':
    rostest.rosrun('pecc_ros1', 'sweep_backend', TestSweepBackend)
