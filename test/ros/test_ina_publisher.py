#!/usr/bin/env python3
"""rostest: ina_publisher (launch/ina_publisher.launch) publishes every rail of a fake sysfs tree [W], the
INA260 as /ina_publisher/motors, all of them in one ~rails message a cycle (what the robot rails YAML has
pecc_node meter), and their total; follows new readings, survives a bad read (the other rails go on, the
total pauses) and honours ~rails and ~ina260_rail."""
import os
import shutil
import time
import unittest

import rospy
import rostest
import yaml
from std_msgs.msg import Float64

import pecc_fixtures as fx
from pecc_ros1.msg import RailPowers
from pecc_ros1.testing import fake_sysfs as fs

INA260_W = 6.5
RAILS_W = dict(fs.XAVIER_RAILS_W)


def build_tree(sysfs_root):
    """Build in a staging directory and rename it into place, so the publishers never see half a tree."""
    staging = sysfs_root + '.staging'
    shutil.rmtree(staging, ignore_errors=True)
    fs.make_ina3221_iio_tree(staging)
    fs.make_ina260_hwmon_tree(staging, power_w=INA260_W)
    os.rename(staging, sysfs_root)


class TestInaPublisher(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.sysfs_root = rospy.get_param('~sysfs_root')
        build_tree(cls.sysfs_root)
        topics = ['/ina_publisher/%s' % rail.lower() for rail in RAILS_W] + ['/ina_publisher/motors',
                                                                            '/ina_publisher/total']
        cls.recorder = fx.Float64Recorder(topics)
        ready = cls.recorder.wait_for(lambda: all(cls.recorder.latest(t) is not None for t in topics), 30.0)
        assert ready, 'no message on some of %s' % topics

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.sysfs_root, ignore_errors=True)

    def test_every_rail_and_the_total_in_watts(self):
        for rail, power_w in RAILS_W.items():
            self.assertAlmostEqual(self.recorder.latest('/ina_publisher/%s' % rail.lower()), power_w, places=9)
        self.assertAlmostEqual(self.recorder.latest('/ina_publisher/motors'), INA260_W, places=9)
        self.assertAlmostEqual(self.recorder.latest('/ina_publisher/total'), sum(RAILS_W.values()) + INA260_W,
                               places=9)

    def test_publishes_at_about_the_configured_rate(self):
        start = time.monotonic()
        time.sleep(2.0)
        rate_hz = self.recorder.count_since('/ina_publisher/total', start) / 2.0
        self.assertGreater(rate_hz, 20.0)      # 50 Hz configured; loose for a loaded test machine
        self.assertLess(rate_hz, 60.0)

    def test_new_readings_are_published(self):
        try:
            fs.set_ina3221_iio_rails(self.sysfs_root, {'CPU': 3.75})
            self.assertTrue(self.recorder.wait_for(lambda: self.recorder.latest('/ina_publisher/cpu') == 3.75, 5.0))
            expected_total = sum(RAILS_W.values()) - RAILS_W['CPU'] + 3.75 + INA260_W
            self.assertTrue(self.recorder.wait_for(
                lambda: abs(self.recorder.latest('/ina_publisher/total') - expected_total) < 1e-9, 5.0))
        finally:
            fs.set_ina3221_iio_rails(self.sysfs_root, {'CPU': RAILS_W['CPU']})

    def test_a_bad_read_pauses_the_total_but_not_the_other_rails(self):
        path = os.path.join(self.sysfs_root, 'bus', 'i2c', 'drivers', 'ina3221x', '1-0040', 'iio:device0',
                            'in_power0_input')
        with open(path, 'w') as handle:
            handle.write('garbage\n')
        try:
            start = self.recorder.wait_quiet(['/ina_publisher/gpu', '/ina_publisher/total'])
            time.sleep(1.0)
            self.assertEqual(self.recorder.count_since('/ina_publisher/gpu', start), 0)
            self.assertEqual(self.recorder.count_since('/ina_publisher/total', start), 0)
            self.assertGreater(self.recorder.count_since('/ina_publisher/cpu', start), 10)
            self.assertGreater(self.recorder.count_since('/ina_publisher/motors', start), 10)
            # ~rails goes on too, without the rail it could not read.
            message = rospy.wait_for_message('/ina_publisher/rails', RailPowers, timeout=5.0)
            self.assertNotIn('GPU', message.names)
            self.assertTrue({'CPU', 'MOTORS'} <= set(message.names), message.names)
        finally:
            fs.set_ina3221_iio_rails(self.sysfs_root, {'GPU': RAILS_W['GPU']})
        resumed = time.monotonic()
        self.assertTrue(self.recorder.wait_for(
            lambda: self.recorder.count_since('/ina_publisher/total', resumed) > 5, 5.0))

    def test_rails_parameter_selects_the_topics(self):
        def selected():
            return sorted(name for name, _ in rospy.get_published_topics('/ina_selected'))
        expected = ['/ina_selected/base', '/ina_selected/cpu', '/ina_selected/rails', '/ina_selected/total']
        self.assertTrue(self.recorder.wait_for(lambda: selected() == expected, 10.0), selected())
        message = rospy.wait_for_message('/ina_selected/total', Float64, timeout=5.0)
        self.assertAlmostEqual(message.data, RAILS_W['CPU'] + INA260_W, places=9)

    def test_publishes_the_robot_rails_yaml_in_one_message_a_cycle_and_each_rail_on_its_own(self):
        with open(rospy.get_param('~rails_yaml')) as handle:
            rails = yaml.safe_load(handle)['rails']
        # pecc_node meters the YAML's rails out of ~rails, one RailPowers message a cycle.
        self.assertEqual(sorted(set((rail['topic'], rail['type']) for rail in rails)),
                         [('/ina_publisher/rails', 'RailPowers')])
        message = rospy.wait_for_message('/ina_publisher/rails', RailPowers, timeout=5.0)
        self.assertEqual(sorted(message.names), sorted(rail['name'] for rail in rails))
        powers_w = dict(zip(message.names, message.power_w))
        for rail, power_w in RAILS_W.items():
            self.assertAlmostEqual(powers_w[rail], power_w, places=9)
        self.assertAlmostEqual(powers_w['MOTORS'], INA260_W, places=9)
        self.assertGreater(message.header.stamp.to_sec(), 0.0)
        # Each rail on a Float64 topic of its own too (profile_sweep --rails-ns reads those), and the total.
        expected = sorted(['/ina_publisher/%s' % rail['name'].lower() for rail in rails] + ['/ina_publisher/total'])

        def topics():
            return sorted(name for name, kind in rospy.get_published_topics('/ina_publisher')
                          if kind == 'std_msgs/Float64')
        self.assertTrue(self.recorder.wait_for(lambda: topics() == expected, 10.0), topics())


if __name__ == '__main__':
    rospy.init_node('ina_probe')
    rostest.rosrun('pecc_ros1', 'ina_publisher', TestInaPublisher)
