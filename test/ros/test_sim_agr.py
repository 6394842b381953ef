#!/usr/bin/env python3
"""rostest: sim_agr's ROS face (test/ros/sim_agr.test: route RS, seed 9 with two blocking obstacles).

The move_base action (succeeded with feedback, preempted on cancel, aborted on a foreign frame), the
global plan (twice per plan, longer after a detour), odom and tf, the DWA cap, the cpufreq tree as the
sim's frequency (seen in the e2e latency from /scan to /cmd_vel), the rails' rate, the sim clock.
"""
import functools
import json
import math
import threading
import time
import unittest

import actionlib
import numpy as np
import rospy
import rostest
from actionlib_msgs.msg import GoalStatus
from dynamic_reconfigure.client import Client
from geometry_msgs.msg import PoseStamped, Twist
from move_base_msgs.msg import MoveBaseAction, MoveBaseGoal
from nav_msgs.msg import Odometry, Path
from sensor_msgs.msg import LaserScan
from std_msgs.msg import Float64, String
from tf2_msgs.msg import TFMessage

from pecc_ros1.hardware.cpufreq import CpuFreq
from pecc_ros1.route import PlanTracker, polyline_length_m
from pecc_ros1.sim import compute
from pecc_ros1.sim.routes import get_route, unknown_obstacles
import waiting

SIM = '/sim_agr'
DWA = '/move_base/DWAPlannerROS'
ROUTE = 'RS'
SEED = 9
F_LOW_HZ = 1113.6e6
F_MAX_HZ = 2265.6e6
RAIL_TOPICS = ['/ina_publisher/%s' % rail.lower() for rail in compute.RAILS]
LATENCY_SCANS = 12  # scans a frequency's median latency is taken over (~5 s of its 0.4-0.55 s planning cycles)


wait_for = functools.partial(waiting.wait_for, period_s=0.02)


def sim_sleep(duration_s):
    """Sleep duration_s of sim time."""
    end_s = rospy.get_time() + duration_s
    wait_for(lambda: rospy.get_time() >= end_s, 30.0 + duration_s, '%.1f s of sim time' % duration_s)


class Recorder(object):
    """Everything sim_agr publishes that the tests look at, with the sim time of arrival."""

    def __init__(self):
        self.lock = threading.Lock()
        self.plans = []      # (arrival s, [(x, y)], frame)
        self.odom = []       # (stamp s, x, y, speed)
        self.scans = []      # stamp s
        self.commands = []   # arrival s
        self.tf_pairs = set()
        self.rails = dict((topic, []) for topic in RAIL_TOPICS + ['/ina_publisher/total'])
        self.tasks = {}      # task id -> ~last_task summary
        self.energy = []
        self.subscribers = [
            rospy.Subscriber('/move_base/NavfnROS/plan', Path, self._on_plan, queue_size=20),
            rospy.Subscriber('/odom', Odometry, self._on_odom, queue_size=50),
            rospy.Subscriber('/scan', LaserScan, self._on_scan, queue_size=50),
            rospy.Subscriber('/cmd_vel', Twist, self._on_cmd, queue_size=50),
            rospy.Subscriber('/tf', TFMessage, self._on_tf, queue_size=50),
            rospy.Subscriber(SIM + '/last_task', String, self._on_task, queue_size=10),
            rospy.Subscriber(SIM + '/true_energy_j', Float64, self._append(self.energy), queue_size=50)]
        for topic in self.rails:
            # No queue limit: rospy drops the oldest of a bigger batch than queue_size read at once.
            self.subscribers.append(rospy.Subscriber(topic, Float64, self._on_rail, callback_args=topic))

    def connected(self):
        """Every subscription has its publisher: a message published from now on is recorded (a plan
        published before its connection was up would be lost, and a test count one short)."""
        return all(subscriber.get_num_connections() > 0 for subscriber in self.subscribers)

    def _append(self, values):
        def callback(message):
            with self.lock:
                values.append((rospy.get_time(), message.data))
        return callback

    def _on_plan(self, message):
        with self.lock:
            self.plans.append((rospy.get_time(), [(p.pose.position.x, p.pose.position.y) for p in message.poses],
                               message.header.frame_id))

    def _on_odom(self, message):
        with self.lock:
            self.odom.append((message.header.stamp.to_sec(), message.pose.pose.position.x,
                              message.pose.pose.position.y, message.twist.twist.linear.x))

    def _on_scan(self, message):
        with self.lock:
            self.scans.append(message.header.stamp.to_sec())

    def _on_cmd(self, _message):
        with self.lock:
            self.commands.append(rospy.get_time())

    def _on_tf(self, message):
        with self.lock:
            for transform in message.transforms:
                self.tf_pairs.add((transform.header.frame_id, transform.child_frame_id))

    def _on_task(self, message):
        task = json.loads(message.data)
        with self.lock:
            self.tasks[task['task_id']] = task

    def _on_rail(self, message, topic):
        with self.lock:
            self.rails[topic].append((rospy.get_time(), message.data))

    def pose(self):
        with self.lock:
            return self.odom[-1][1:3]

    def odom_since(self, start):
        """The odometry recorded from index start of self.odom on."""
        with self.lock:
            return self.odom[start:]

    def scans_between(self, start_s, end_s):
        with self.lock:
            return len([stamp for stamp in self.scans if start_s <= stamp <= end_s])

    def latencies_between(self, start_s, end_s):
        """Scan stamp -> first command after it, for scans stamped in [start_s, end_s]."""
        with self.lock:
            scans, commands = list(self.scans), list(self.commands)
        latencies = []
        for stamp in scans:
            if start_s <= stamp <= end_s:
                after = [t for t in commands if t > stamp + 1e-3]  # the previous cycle's command is at the stamp
                if after:
                    latencies.append(min(after) - stamp)
        return latencies


class SimAgrTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.rec = Recorder()
        wait_for(lambda: rospy.get_time() > 0.0, 30.0, 'the sim clock')
        cls.move_base = actionlib.SimpleActionClient('move_base', MoveBaseAction)
        assert cls.move_base.wait_for_server(rospy.Duration(30.0)), 'move_base action server'
        cls.dwa = Client(DWA, timeout=30.0)
        cls.cpu_root = wait_for(lambda: rospy.get_param(SIM + '/cpufreq_root', ''), 10.0, '~cpufreq_root')
        wait_for(lambda: cls.rec.odom, 10.0, 'odometry')
        wait_for(cls.rec.connected, 10.0, 'every subscription connected to sim_agr')

    def setUp(self):
        self.set_cap(1.6)

    def set_cap(self, cap_mps):
        # The stand-in sets the sim's cap in its reconfigure callback, before the service answers: the
        # answer is the event (the configuration the callback returned), nothing to wait for after it.
        config = self.dwa.update_configuration({'max_vel_x': cap_mps, 'max_vel_trans': cap_mps})
        self.assertAlmostEqual(min(config['max_vel_x'], config['max_vel_trans']), cap_mps)

    def send(self, x_m, y_m, frame='map', feedback=None):
        goal = MoveBaseGoal()
        goal.target_pose.header.frame_id = frame
        goal.target_pose.header.stamp = rospy.Time.now()
        goal.target_pose.pose.position.x, goal.target_pose.pose.position.y = x_m, y_m
        goal.target_pose.pose.orientation.w = 1.0
        self.move_base.send_goal(goal, feedback_cb=feedback)
        return self.move_base.gh.comm_state_machine.action_goal.goal_id.id

    def finish(self, goal_id, timeout_s=300.0):
        self.assertTrue(self.move_base.wait_for_result(rospy.Duration(timeout_s)), 'no result')
        task = wait_for(lambda: self.rec.tasks.get(goal_id), 10.0, 'the ~last_task of %s' % goal_id)
        return self.move_base.get_state(), task

    def leg(self, dx_m, dy_m):
        x_m, y_m = self.rec.pose()
        return x_m + dx_m, y_m + dy_m

    def wait_driven(self, start, distance_m):
        """Until the odometry from index start on has the robot distance_m away from its first pose there."""
        def driven_m():
            odom = self.rec.odom_since(start)
            return math.hypot(odom[-1][1] - odom[0][1], odom[-1][2] - odom[0][2]) if odom else 0.0
        wait_for(lambda: driven_m() >= distance_m, 60.0, 'the robot %.1f m along its leg' % distance_m)

    def latencies_from(self, start_s, scans, what):
        """Scan -> command latencies of the first `scans` scans stamped from start_s on, once the last of
        them is 1.5 s of sim time old (its command has arrived)."""
        wait_for(lambda: self.rec.scans_between(start_s, rospy.get_time() - 1.5) >= scans, 30.0,
                 '%d scans %s' % (scans, what))
        return self.rec.latencies_between(start_s, rospy.get_time() - 1.5)

    # ------------------------------------------------------------------ the route, the plan, odom, tf
    def test_a_route_goal_succeeds_with_feedback_growing_plans_odom_tf_and_true_energy(self):
        feedback = []
        start_s = rospy.get_time()
        with self.rec.lock:
            first_plan = len(self.rec.plans)
        goal_xy = tuple(get_route(ROUTE).waypoints_xy_m[-1])
        goal_id = self.send(goal_xy[0], goal_xy[1], feedback=lambda f: feedback.append(
            (rospy.get_time(), f.base_position.header.frame_id, f.base_position.pose.position.x,
             f.base_position.pose.position.y)))
        state, task = self.finish(goal_id)
        self.assertEqual(state, GoalStatus.SUCCEEDED)
        self.assertEqual((task['route'], task['seed'], task['outcome']), (ROUTE, SEED, 'succeeded'))
        # feedback: base_position in the map frame every control cycle (20 Hz), ending at the goal
        self.assertGreater(len(feedback), 0.8 * 20.0 * task['duration_s'])
        self.assertEqual(set(frame for _, frame, _, _ in feedback), {'map'})
        self.assertLess(math.hypot(feedback[-1][2] - goal_xy[0], feedback[-1][3] - goal_xy[1]), 0.5)
        # plans: each twice, back to back, the second with the goal pose appended (as NavfnROS's); one more
        # per unknown obstacle; a detour makes the plan longer than what was left of the previous one
        # The last plan's copies may still be on their way when the result arrives: wait for them, not a while.
        expected = 2 * task['plan_version']

        def plans_since():
            with self.rec.lock:
                return self.rec.plans[first_plan:]
        wait_for(lambda: len(plans_since()) >= expected, 10.0, '%d plan messages' % expected)
        plans = plans_since()
        self.assertEqual(len(plans), expected)
        self.assertEqual(task['plan_version'], 1 + len(unknown_obstacles(ROUTE, SEED)))
        distinct = plans[::2]
        self.assertEqual([p[1][:-1] for p in plans[1::2]], [p[1] for p in distinct])
        self.assertEqual([p[1][-1] for p in plans[1::2]], [p[1][-1] for p in distinct])
        self.assertEqual(set(p[2] for p in plans), {'map'})
        self.assertGreater(len(distinct[0][1]), 1000)   # dense, like NavfnROS (0.05 m)
        for old, new in zip(distinct[:-1], distinct[1:]):
            tracker = PlanTracker()
            tracker.set_plan(old[1])
            left_m = tracker.remaining_distance_m(*new[1][0])
            self.assertGreater(polyline_length_m(new[1]), left_m + 1.0)
        # odom moved at most at the cap; tf map->odom->base_link
        with self.rec.lock:
            speeds = [speed for stamp, _, _, speed in self.rec.odom if stamp >= start_s]
            pairs = set(self.rec.tf_pairs)
            energy = [value for stamp, value in self.rec.energy if stamp >= start_s]
        self.assertLessEqual(max(speeds), 1.6 + 1e-6)
        self.assertGreater(max(speeds), 1.2)
        self.assertTrue({('map', 'odom'), ('odom', 'base_link')} <= pairs)
        # ground truth: growing with the task (regenerative braking takes a little back), ending at the
        # task's energy (~28 W)
        self.assertGreater(len(energy), 10.0 * task['duration_s'])
        self.assertTrue(all(b >= a - 5.0 for a, b in zip(energy[:-1], energy[1:])))
        self.assertAlmostEqual(energy[-1], task['true_energy_j'], delta=1e-6 * task['true_energy_j'])
        self.assertGreater(task['true_energy_j'] / task['duration_s'], 20.0)

    # ------------------------------------------------------------------ DWA
    def test_the_dwa_cap_caps_the_speed_at_once_and_when_raised(self):
        self.set_cap(0.4)
        with self.rec.lock:
            first = len(self.rec.odom)
        goal_id = self.send(*self.leg(0.0, 14.0))
        # Cruising: reaching 0.4 m/s takes centimetres; an uncapped robot would be far faster 2 m on.
        self.wait_driven(first, 2.0)
        slow = [speed for _, _, _, speed in self.rec.odom_since(first)]
        self.assertLessEqual(max(slow), 0.4 + 1e-6)
        self.assertGreater(max(slow), 0.35)
        config = self.dwa.update_configuration({'max_vel_x': 1.2})   # max_vel_trans still 0.4: min() holds
        self.assertAlmostEqual(min(config['max_vel_x'], config['max_vel_trans']), 0.4)
        raised_s = rospy.get_time()
        sim_sleep(2.0)  # a negative check: the robot must NOT speed up, which only a span of time can show
        with self.rec.lock:
            held = [speed for stamp, _, _, speed in self.rec.odom if stamp >= raised_s]
        self.assertGreater(len(held), 10)
        self.assertLessEqual(max(held), 0.4 + 1e-6)
        self.dwa.update_configuration({'max_vel_trans': 1.2})
        state, task = self.finish(goal_id)
        self.assertEqual(state, GoalStatus.SUCCEEDED)
        self.assertEqual(task['kind'], 'straight')
        self.assertAlmostEqual(task['s_max_mps'], 1.2)
        with self.rec.lock:
            fast = [speed for stamp, _, _, speed in self.rec.odom if stamp >= task['end_stamp_s'] - 5.0]
        self.assertGreater(max(fast), 1.0)

    # ------------------------------------------------------------------ cpufreq
    def test_writing_the_cpufreq_tree_changes_the_sims_frequency_and_its_latency(self):
        self.set_cap(1.0)
        cpufreq = CpuFreq(self.cpu_root)
        snapshot = cpufreq.snapshot()
        self.assertAlmostEqual(cpufreq.current_frequency_hz(), F_MAX_HZ)
        try:
            goal_id = self.send(*self.leg(-25.0, 0.0))
            start_s = rospy.get_time()
            fast = self.latencies_from(start_s + 1.0, LATENCY_SCANS, 'at the high frequency')
            cpufreq.set_frequency(F_LOW_HZ)
            switch_s = rospy.get_time()
            slow = self.latencies_from(switch_s + 1.5, LATENCY_SCANS, 'at the low frequency')
            state, _task = self.finish(goal_id)
            self.assertEqual(state, GoalStatus.SUCCEEDED)
            # the kernel's part: scaling_cur_freq follows what was written
            wait_for(lambda: abs(cpufreq.current_frequency_hz() - F_LOW_HZ) < 1.0, 5.0, 'scaling_cur_freq')
        finally:
            cpufreq.restore(snapshot)
        self.assertGreater(len(fast), 8)
        self.assertGreater(len(slow), 5)
        # /cmd_vel is stamped on arrival: a receive thread behind adds its wait x the speed-up (5 ms of
        # wall time allowed), one behind /clock takes up to a clock step away.
        lag_s, step_s = 0.005 * rospy.get_param(SIM + '/speedup'), 1.0 / 50.0
        for latencies, f_hz, tolerance_s in ((fast, F_MAX_HZ, 0.05 * 0.5), (slow, F_LOW_HZ, 0.05 * 0.55)):
            nominal_s = compute.nominal_latency_s(f_hz, 1.0)
            self.assertGreaterEqual(np.median(latencies), nominal_s - tolerance_s - step_s, f_hz)
            self.assertLessEqual(np.median(latencies), nominal_s + tolerance_s + lag_s, f_hz)

    # ------------------------------------------------------------------ rails, clock
    def test_rails_publish_at_50_hz_of_sim_time_with_their_total(self):
        # Float64 rails carry no stamp: the recorder stamps them on arrival, and one topic's receive
        # thread can wait ~50 ms of wall time (0.5 s of sim time at speed-up 10) for the GIL behind the
        # others. So the rate is counted over everything recorded since setUpClass, where that lag is
        # small beside the span, and the means over the last 4 s only: 4 s of every rail from this test.
        start_s = rospy.get_time()

        def recorded():
            with self.rec.lock:
                return min(len([t for t, _ in values if t >= start_s]) for values in self.rec.rails.values())
        wait_for(lambda: recorded() >= 4.0 * 50.0, 30.0, '4 s of every rail at 50 Hz')
        end_s = rospy.get_time()
        with self.rec.lock:
            # Messages that arrived before this process had the clock are stamped 0: not counted.
            first_s = max(min([t for t, _ in values if t > 0.0] or [end_s]) for values in self.rec.rails.values())
            rates_hz = dict((topic, len([t for t, _ in values if first_s + 1.0 <= t <= end_s - 1.0])
                             / (end_s - first_s - 2.0)) for topic, values in self.rec.rails.items())
            last_w = dict((topic, [w for t, w in values if end_s - 4.0 <= t <= end_s - 0.5])
                          for topic, values in self.rec.rails.items())
        rospy.loginfo('rails over %.1f s of sim time: %s', end_s - first_s - 2.0,
                      ', '.join('%s %.2f Hz' % item for item in sorted(rates_hz.items())))
        self.assertGreater(end_s - first_s, 6.0)
        for topic, rate_hz in rates_hz.items():
            self.assertAlmostEqual(rate_hz, 50.0, delta=2.0, msg=topic)
        rails_w = sum(np.mean(last_w[topic]) for topic in RAIL_TOPICS)
        self.assertAlmostEqual(np.mean(last_w['/ina_publisher/total']), rails_w, delta=0.01 * rails_w)
        self.assertGreater(rails_w, 10.0)

    def test_the_clock_runs_faster_than_wall_time(self):
        wall0, sim0 = time.time(), rospy.get_time()
        time.sleep(2.0)
        factor = (rospy.get_time() - sim0) / (time.time() - wall0)
        speedup = rospy.get_param(SIM + '/speedup')
        self.assertGreater(factor, 0.4 * speedup)  # a loaded machine re-bases the pacer
        self.assertLess(factor, 1.1 * speedup)

    # ------------------------------------------------------------------ cancel, bad goals, simple goal
    def test_cancel_preempts_and_the_robot_stops(self):
        with self.rec.lock:
            first = len(self.rec.odom)
        goal_id = self.send(*self.leg(30.0, 0.0))
        self.wait_driven(first, 1.5)
        self.move_base.cancel_goal()
        state, task = self.finish(goal_id, timeout_s=20.0)
        self.assertEqual(state, GoalStatus.PREEMPTED)
        self.assertEqual(task['outcome'], 'preempted')
        self.assertGreater(task['distance_m'], 1.0)

        def after_end():
            with self.rec.lock:
                return [speed for stamp, _, _, speed in self.rec.odom if stamp > task['end_stamp_s']]
        stopped = wait_for(after_end, 10.0, 'odometry from after the preemption')
        self.assertEqual(set(stopped), {0.0})

    def test_a_goal_in_an_unknown_frame_is_aborted(self):
        self.send(*self.leg(5.0, 0.0), frame='base_footprint')
        self.assertTrue(self.move_base.wait_for_result(rospy.Duration(20.0)))
        self.assertEqual(self.move_base.get_state(), GoalStatus.ABORTED)
        self.assertIn('frame', self.move_base.get_goal_status_text())

    def test_move_base_simple_goal_is_driven_as_an_action_goal(self):
        publisher = rospy.Publisher('/move_base_simple/goal', PoseStamped, queue_size=1)
        wait_for(lambda: publisher.get_num_connections() > 0, 10.0, 'sim_agr on /move_base_simple/goal')
        target = PoseStamped()
        target.header.frame_id = 'map'
        target.pose.position.x, target.pose.position.y = self.leg(0.0, -4.0)
        target.pose.orientation.w = 1.0
        publisher.publish(target)
        task = wait_for(lambda: next((t for i, t in list(self.rec.tasks.items()) if 'simple' in i), None), 60.0,
                        'the task of the simple goal')
        self.assertEqual((task['outcome'], task['kind']), ('succeeded', 'straight'))
        self.assertAlmostEqual(task['distance_m'], 4.0, delta=0.2)


if __name__ == '__main__':
    rospy.init_node('sim_agr_test')
    rostest.rosrun('pecc_ros1', 'sim_agr', SimAgrTest)
