"""ina_publisher's DeadlineSampler with fake rails (no master: rospy's log functions work without one):
a rail that blocks stops no other, is not waited on twice, and comes back; out-of-range readings drop."""
import threading
import time

import pytest

pytest.importorskip('rospy')
from pecc_ros1.hardware.ina import SysfsRailReader  # noqa: E402
from pecc_ros1.ros.robot.rail_sampler import DeadlineSampler  # noqa: E402


class FakeRail(object):
    def __init__(self, name, power_w, gate=None):
        self.name = name
        self.power_w = power_w
        self.gate = gate

    def read_w(self):
        if self.gate is not None:
            self.gate.wait()
        return self.power_w


class FakeReader(SysfsRailReader):
    def __init__(self, rails):
        SysfsRailReader.__init__(self, rails, 'fake')


def test_a_blocking_rail_stops_no_other_and_comes_back():
    gate = threading.Event()
    reader = FakeReader([FakeRail('CPU', 3.0), FakeRail('GPU', 2.0, gate), FakeRail('SOC', 1.0)])
    sampler = DeadlineSampler(reader, timeout_s=0.5)
    values, errors = sampler.read_each()
    assert values == {'CPU': 3.0, 'SOC': 1.0} and len(errors) == 1 and 'GPU' in str(errors[0])
    started = time.monotonic()
    values, errors = sampler.read_each()
    assert time.monotonic() - started < 0.4, 'a stuck rail is waited on once, not every cycle'
    assert values == {'CPU': 3.0, 'SOC': 1.0} and sampler.stuck_reads == 2
    gate.set()
    deadline = time.monotonic() + 5.0
    while 'GPU' not in values and time.monotonic() < deadline:  # until its thread has come back
        time.sleep(0.01)
        values, errors = sampler.read_each()
    assert values == {'CPU': 3.0, 'GPU': 2.0, 'SOC': 1.0} and errors == []
    sampler.close()


@pytest.mark.parametrize('reading_w', [-5.0, 1e27, float('nan')])
def test_readings_out_of_range_are_dropped_and_counted(reading_w):
    sampler = DeadlineSampler(FakeReader([FakeRail('CPU', reading_w), FakeRail('SOC', 1.0)]), max_rail_w=1000.0)
    values, errors = sampler.read_each()
    assert values == {'SOC': 1.0} and sampler.out_of_range == 1 and 'outside what the sensor' in str(errors[0])
    sampler.close()
