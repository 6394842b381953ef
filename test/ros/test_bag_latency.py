#!/usr/bin/env python3
"""rostest: latency_monitor on test/bags/sim_rs.bag (bag_latency.test).

The bag holds /scan (stamped with each planning cycle's scan time), /cmd_vel at the sim time each
cycle's command went out, /odom, and sim_agr's summary of the task (its own mean e2e latency). The
monitor's latencies are compared with
- the same pairing rule (pecc_ros1.latency.LatencyTracker) run over the bag's record times: within the
  playback clock's step (rate / hz), since a command's time is its arrival on the played clock;
- the simulator's mean latency for the task: within 3 %.
"""
import os
import sys
import threading
import time
import unittest

import rospy
import rostest
from std_msgs.msg import Float64, String

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from test_bag_pecc import BagFacts, wait_for  # noqa: E402
from pecc_ros1.latency import LatencyTracker  # noqa: E402


def bag_latencies_s(facts):
    """What the pairing rule gives on the bag's own times (scans by header stamp, commands by record time)."""
    tracker = LatencyTracker(window=100000)
    events = [(t, 0, stamp) for t, stamp in facts.scans] + [(t, 1, t) for t in facts.cmd_s]
    for _t, kind, value in sorted(events):
        if kind == 0:
            tracker.on_scan(value)
        else:
            tracker.on_command(value)
    return list(tracker.latencies_s)


class TestLatencyOnBag(unittest.TestCase):
    def test_measured_latency_is_the_bags_and_the_sims(self):
        facts = BagFacts(rospy.get_param('~bag'))
        rate, hz = float(rospy.get_param('~rate')), float(rospy.get_param('~hz'))
        lock = threading.Lock()
        measured = []

        def on_latency(msg):
            with lock:
                measured.append(msg.data)
        rospy.Subscriber('/latency_monitor/latency_s', Float64, on_latency, queue_size=1000)
        # The bag's topics latency_monitor does not take (rosbag play waits for a subscriber on each).
        rospy.Subscriber('/sim_agr/last_task', String, lambda _msg: None, queue_size=2)
        expected = bag_latencies_s(facts)
        self.assertGreater(len(expected), 50, 'the bag holds too few planning cycles')
        wait_for(lambda: rospy.get_time() > 0.0, 60.0, 'the bag\'s clock')
        wait_for(lambda: rospy.get_time() >= facts.end_s - 0.05, (facts.end_s - facts.start_s) / rate + 60.0,
                 'the end of the bag')
        time.sleep(1.0)
        with lock:
            got = list(measured)
        step_s = rate / hz
        mean_got, mean_bag = sum(got) / len(got), sum(expected) / len(expected)
        sim = facts.sim_tasks[-1]
        print('latency: monitor %.4f s over %d cycles, bag %.4f s over %d, sim %.4f s (clock step %.4f s)'
              % (mean_got, len(got), mean_bag, len(expected), sim['latency_mean_s'], step_s))
        self.assertGreaterEqual(len(got), 0.95 * len(expected))
        self.assertLessEqual(len(got), len(expected) + 2)
        # A command's time is the played clock at its arrival: up to one clock step behind its record time,
        # plus what the monitor's receive threads wait (5 ms of wall time allowed, x the playback rate).
        self.assertLess(abs(mean_got - mean_bag), step_s + 0.002 + 0.005 * rate)
        self.assertAlmostEqual(mean_got / sim['latency_mean_s'], 1.0, delta=0.03)


if __name__ == '__main__':
    rospy.init_node('bag_latency_test')
    rostest.rosrun('pecc_ros1', 'bag_latency', TestLatencyOnBag)
