#!/usr/bin/env python3
"""rostest: move_base gone mid-task closes the task as lost, with a warning, and restore_at_task_end
puts DWA back. Its status silent past ~move_base_timeout_s (here 3 s), or its status publisher gone
from the graph (seen at once)."""
import time
import unittest

import rospy
import rostest

import pecc_fixtures as fx

ERROR_LEVEL_WARN = 4  # rosgraph_msgs/Log.WARN


class TestMoveBaseGone(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp, cls.observer, cls.standin, cls.node = fx.start_world(
            pose_source='feedback', mode='fixed', fixed_f_hz=0.0, fixed_s_max_mps=1.0, restore_at_task_end=True,
            move_base_timeout_s=3.0)
        cls.parts = [fx.RailPublisher(), fx.PosePublisher(), fx.FakeMoveBase()]
        cls.found = fx.wait_for(lambda: fx.dwa_values(cls.observer)[0] is not None and fx.dwa_values(cls.observer),
                                10.0, 'DWA values')

    @classmethod
    def tearDownClass(cls):
        fx.close_world(cls.parts, (cls.node, cls.standin), cls.observer, cls.tmp)

    def gone_lines(self):
        return self.observer.rosout_lines(level=ERROR_LEVEL_WARN, containing='move_base gone (')

    def drive(self, goal_id):
        move_base = self.parts[2]
        move_base.send_goal(goal_id)
        fx.wait_for(lambda: fx.close(fx.dwa_values(self.observer)[0], 1.0), 10.0, 'the cap of %s on DWA' % goal_id)
        return move_base

    def test_1_status_silent_past_the_timeout(self):
        move_base = self.drive('m1')
        move_base.stop()  # no status array any more; the publisher stays registered
        silent_s = time.monotonic()
        record = fx.wait_for(lambda: fx.ledger(self.tmp) and fx.ledger(self.tmp)[-1], 10.0, 'm1 closed')
        self.assertGreater(time.monotonic() - silent_s, 2.5, 'not before ~move_base_timeout_s')
        self.assertEqual((record['task_id'], record['outcome']), ('m1', 'lost'))
        line = self.gone_lines()[-1]
        self.assertIn('silent for', line)
        self.assertIn('task m1 closed as lost', line)
        fx.wait_for(lambda: fx.dwa_values(self.observer) == self.found, 5.0, 'DWA restored at the task end')
        self.assertFalse(self.observer.status.task_active)

    def test_2_status_publisher_gone(self):
        move_base = self.parts[2]
        move_base._repeater = fx.Repeater(0.1, move_base.publish_status)  # move_base is back
        self.drive('m2')
        move_base.stop()
        gone_s = time.monotonic()
        move_base.status_pub.unregister()  # move_base's node ended: its publisher leaves the graph
        record = fx.wait_for(lambda: len(fx.ledger(self.tmp)) == 2 and fx.ledger(self.tmp)[-1], 10.0, 'm2 closed')
        self.assertLess(time.monotonic() - gone_s, 2.5, 'at once, not after the timeout')
        self.assertEqual((record['task_id'], record['outcome']), ('m2', 'lost'))
        self.assertIn('no publisher of /move_base/status left', self.gone_lines()[-1])


if __name__ == '__main__':
    rospy.init_node('pecc_test')
    rostest.rosrun('pecc_ros1', 'pecc_faults_move_base', TestMoveBaseGone)
