"""latency_monitor's ROS-time rules on top of the core LatencyTracker (no ROS master).

The rostest (test/ros/test_latency_monitor.py) runs the whole node on sim time.
"""
import pytest

pytest.importorskip('rospy')
from pecc_ros1.ros.robot.latency_monitor import ScanCommandLatency  # noqa: E402


def test_zero_times_are_unset_not_stamps():
    latency = ScanCommandLatency(window=10, max_latency_s=5.0)
    latency.on_scan(0.0)  # header.stamp never set
    assert latency.dropped == 1
    assert latency.on_command(0.5) is None  # nothing pending
    latency.on_scan(3.0)
    assert latency.on_command(0.0) is None  # the ROS clock has not started: not a command time
    assert latency.clock_resets == 0  # and not a clock going back either
    assert latency.on_command(3.2) == pytest.approx(0.2)


def test_clock_resets_come_from_the_core_tracker():
    latency = ScanCommandLatency(window=10, max_latency_s=5.0)
    latency.on_scan(100.0)
    assert latency.on_command(100.1) == pytest.approx(0.1)
    latency.on_scan(100.5)
    latency.on_scan(10.0)  # bag loop
    assert latency.on_command(10.3) == pytest.approx(0.3)
    assert latency.clock_resets == 1 and list(latency.latencies_s) == pytest.approx([0.1, 0.3])
