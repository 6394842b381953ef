#!/usr/bin/env python3
"""rostest: one INA3221 rail file replaced by a FIFO (a read that blocks) stops no other rail: they go
on at the rate, the stuck rail is logged, ~total pauses (a partial sum would understate the power);
readings outside the sensor's range (-5000 mW, 1e27 W) are dropped, not published nor summed; SIGINT
ends the node within 2 s with the FIFO still blocking."""
import os
import shutil
import signal
import tempfile
import threading
import time
import unittest

import rospy
import rostest

import pecc_fixtures as fx
from pecc_ros1.testing import fake_sysfs as fs

RAILS_W = dict(fs.XAVIER_RAILS_W)


def channel_file(sysfs_root, rail):
    iio_dir, channel = fs._iio_channels(os.path.join(sysfs_root, 'bus', 'i2c', 'drivers', 'ina3221x'))[rail]
    return os.path.join(iio_dir, 'in_power%d_input' % channel)


class TestBlockedRail(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix='pecc_ina_blocked_')
        self.sysfs_root = os.path.join(self.tmp, 'sys')
        fs.make_ina3221_iio_tree(self.sysfs_root)
        topics = ['/ina_publisher/%s' % rail.lower() for rail in RAILS_W] + ['/ina_publisher/total']
        self.recorder = fx.Float64Recorder(topics)
        self.node = fx.Process('ina_publisher', ['__name:=ina_publisher', '_sysfs_root:=%s' % self.sysfs_root,
                                                 '_rate_hz:=50.0'])
        fx.wait_for(lambda: self.recorder.since('/ina_publisher/total', 0.0), 20.0, 'ina_publisher running')

    def tearDown(self):
        self.node.stop()
        fifo = channel_file(self.sysfs_root, 'GPU')
        if os.path.exists(fifo) and not os.path.isfile(fifo):
            threading.Thread(target=lambda: open(fifo, 'w').close(), daemon=True).start()
        shutil.rmtree(self.tmp, ignore_errors=True)

    def window(self, stopped, seconds=1.0):
        """A window of seconds that starts once the stopped topics have drained."""
        start = self.recorder.wait_quiet(['/ina_publisher/%s' % topic for topic in stopped])
        time.sleep(seconds)
        return start

    def test_a_blocking_file_out_of_range_readings_and_a_quick_exit(self):
        gpu = channel_file(self.sysfs_root, 'GPU')
        os.remove(gpu)
        os.mkfifo(gpu)  # opening it for reading blocks until someone writes: a driver that hangs
        start = self.window(['gpu', 'total'])
        self.assertGreater(len(self.recorder.since('/ina_publisher/cpu', start)), 20, 'the other rails go on')
        self.assertGreater(len(self.recorder.since('/ina_publisher/soc', start)), 20)
        self.assertEqual(self.recorder.since('/ina_publisher/gpu', start), [])
        self.assertEqual(self.recorder.since('/ina_publisher/total', start), [], 'no partial total')
        fx.wait_for(lambda: 'rail(s) GPU stuck' in self.node.output(), 5.0, 'the stuck rail in the log')
        cpu = channel_file(self.sysfs_root, 'CPU')
        for reading_mw in ('-5000', '1' + '0' * 30):  # -5 W, 1e27 W
            with open(cpu, 'w') as stream:
                stream.write(reading_mw + '\n')
            start = self.window(['cpu'])
            self.assertEqual(self.recorder.since('/ina_publisher/cpu', start), [], reading_mw)
            self.assertGreater(len(self.recorder.since('/ina_publisher/soc', start)), 20)
        started = time.monotonic()
        self.node.signal(signal.SIGINT)
        self.assertIsNotNone(self.node.wait(5.0), 'ina_publisher ends on SIGINT')
        self.assertLess(time.monotonic() - started, 2.0)
        self.assertIn('out of range', self.node.output())


if __name__ == '__main__':
    rospy.init_node('ina_blocked_test')
    rostest.rosrun('pecc_ros1', 'ina_publisher_blocked', TestBlockedRail)
