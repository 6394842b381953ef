#!/usr/bin/env python3
"""rostest: pecc_node's ~markers (pecc_markers.test).

During a task on RS: the line strip is the remaining plan (from the robot to the goal), coloured green
-> yellow by the predicted cumulative energy against E_avail and red past it, with the run-out sphere
on the plan where the energy reaches E_avail; the text at the robot says E_consumed / E_b, the forecast
EBU and the pair. A budget that covers the rest turns the strip green-yellow and removes the sphere;
the task's end deletes the markers.
"""
import functools
import math
import threading
import unittest

import actionlib
import rospy
import rostest
from move_base_msgs.msg import MoveBaseAction, MoveBaseGoal
from visualization_msgs.msg import Marker, MarkerArray

from pecc_ros1.msg import PeccStatus
from pecc_ros1.ros.sim.demo_client import wait_until_metering
from pecc_ros1.sim.routes import get_route
from pecc_ros1.sim.session import route_goal_xy
from pecc_ros1.srv import SetBudget
import pecc_fixtures as fx
import waiting

wait_for = functools.partial(waiting.wait_for, period_s=0.05)
GOAL_XY = route_goal_xy(get_route('RS'))


class MarkersTest(unittest.TestCase):
    def setUp(self):
        self.lock = threading.Lock()
        self.arrays = []
        self.status = None
        wait_for(lambda: rospy.get_time() > 0.0, 30.0, 'the sim clock')
        rospy.Subscriber('/pecc/status', PeccStatus, self._on_status, queue_size=10)
        rospy.Subscriber('/pecc/markers', MarkerArray, self._on_markers, queue_size=10)
        self.move_base = actionlib.SimpleActionClient('move_base', MoveBaseAction)
        self.assertTrue(self.move_base.wait_for_server(rospy.Duration(30.0)))
        self.set_budget = rospy.ServiceProxy('/pecc/set_budget', SetBudget)
        rospy.wait_for_service('/pecc/set_budget', timeout=60.0)
        wait_until_metering('/pecc', 60.0)

    def _on_status(self, msg):
        with self.lock:
            self.status = msg

    def _on_markers(self, msg):
        with self.lock:
            self.arrays.append((rospy.get_time(), dict((marker.ns, marker) for marker in msg.markers)))

    def next_markers(self, predicate, what):
        """The first MarkerArray after now for which predicate(markers by ns) holds."""
        after_s = rospy.get_time()

        def found():
            with self.lock:
                for stamp_s, markers in self.arrays:
                    if stamp_s > after_s and predicate(markers):
                        return markers
            return None
        try:
            return wait_for(found, 30.0, what)
        except AssertionError:
            with self.lock:
                last = self.arrays[-1][1] if self.arrays else None
            raise AssertionError('%s: %d array(s), the last %r' % (what, len(self.arrays), last))

    def test_markers_follow_the_task(self):
        self.assertTrue(self.set_budget(1000.0).success)  # RS needs ~2300 J: the budget runs out on the way
        self.move_base.send_goal(MoveBaseGoal(target_pose=fx.pose_stamped(*GOAL_XY)))
        markers = self.next_markers(lambda m: m.get('plan_energy') is not None and m['plan_energy'].action == Marker.ADD
                                    and self.status is not None and self.status.energy_consumed_j > 100.0,
                                    'markers 100 J into the task')
        plan, text, run_out = markers['plan_energy'], markers['status'], markers['run_out']
        self.assertEqual(plan.type, Marker.LINE_STRIP)
        self.assertEqual(plan.header.frame_id, 'map')
        self.assertEqual(len(plan.colors), len(plan.points))
        end = plan.points[-1]
        self.assertAlmostEqual(end.x, GOAL_XY[0], delta=0.1)
        self.assertAlmostEqual(end.y, GOAL_XY[1], delta=0.1)
        self.assertAlmostEqual(math.hypot(plan.points[0].x - text.pose.position.x,
                                          plan.points[0].y - text.pose.position.y), 0.0, delta=1.0)
        first, last = plan.colors[0], plan.colors[-1]
        self.assertEqual((first.r, first.g, first.b), (0.0, 1.0, 0.0))  # green at the robot
        self.assertEqual((last.r, last.g, last.b), (1.0, 0.0, 0.0))     # red past the run-out point
        greens = [c.r for c in plan.colors if c.g == 1.0]
        self.assertEqual(greens, sorted(greens))                           # yellower along the plan
        self.assertEqual(run_out.action, Marker.ADD)
        self.assertEqual(run_out.type, Marker.SPHERE)
        self.assertTrue(any(math.hypot(p.x - run_out.pose.position.x, p.y - run_out.pose.position.y) < 1.0
                            for p in plan.points))
        self.assertEqual(text.type, Marker.TEXT_VIEW_FACING)
        self.assertRegex(text.text, r'^\d+ / 1000 J\nforecast EBU (\d+\.\d\d|-)\n(\d[\d.]* GHz \d\.\d\d m/s|no pair)$')

        self.assertTrue(self.set_budget(1e6).success)
        markers = self.next_markers(lambda m: m.get('run_out') is not None and m['run_out'].action == Marker.DELETE,
                                    'the run-out sphere deleted')
        self.assertTrue(all(c.r < 0.1 and c.g == 1.0 for c in markers['plan_energy'].colors))
        self.assertIn(' / 1000000 J\n', markers['status'].text)

        self.move_base.cancel_all_goals()
        markers = self.next_markers(lambda m: m.get('plan_energy') is not None
                                    and m['plan_energy'].action == Marker.DELETE, 'the markers deleted')
        self.assertEqual(markers['status'].action, Marker.DELETE)


if __name__ == '__main__':
    rospy.init_node('test_pecc_markers')
    rostest.rosrun('pecc_ros1', 'pecc_markers', MarkersTest)
