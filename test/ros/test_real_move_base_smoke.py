#!/usr/bin/env python3
"""rostest: the real move_base starts from launch/move_base.launch with each pair of planners
(NavfnROS or GlobalPlanner, DWAPlannerROS or TrajectoryPlannerROS) and answers make_plan.

The test is the world: it latches a small OccupancyGrid on /map (8 x 6 m, 0.1 m, a wall across the
middle with a gap at its top), publishes /clock and tf map -> odom -> base_link with the robot standing at
(1, 1). A plan from there to (7, 1) must go round the wall through the gap, so it shows the static layer and
the inflation at work, and it must arrive on the chosen planner's own plan topic."""
import math
import time
import unittest

import rospy
import rostest
import tf2_ros
from dynamic_reconfigure.client import Client
from geometry_msgs.msg import PoseStamped, TransformStamped
from nav_msgs.msg import OccupancyGrid, Path
from nav_msgs.srv import GetPlan
from rosgraph_msgs.msg import Clock

from pecc_fixtures import Repeater
from waiting import TIMEOUT_SCALE, wait_for

RESOLUTION_M = 0.1
WIDTH_CELLS, HEIGHT_CELLS = 80, 60
WALL_X_M, GAP_FROM_Y_M = 4.0, 4.2    # the wall spans y = 0 .. 4.2 m; the gap above it is 1.7 m wide
START_XY_M, GOAL_XY_M = (1.0, 1.0), (7.0, 1.0)
ROBOT_RADIUS_M = 0.3
# (namespace, global planner (its plan topic's namespace), local planner (its server's))
PAIRS = [('navfn_dwa', 'NavfnROS', 'DWAPlannerROS'),
         ('navfn_trajectory', 'NavfnROS', 'TrajectoryPlannerROS'),
         ('global_planner_dwa', 'GlobalPlanner', 'DWAPlannerROS'),
         ('global_planner_trajectory', 'GlobalPlanner', 'TrajectoryPlannerROS')]


def occupancy_grid():
    grid = OccupancyGrid()
    grid.header.frame_id = 'map'
    grid.info.resolution = RESOLUTION_M
    grid.info.width, grid.info.height = WIDTH_CELLS, HEIGHT_CELLS
    grid.info.origin.orientation.w = 1.0
    cells = []
    for row in range(HEIGHT_CELLS):
        for column in range(WIDTH_CELLS):
            border = row in (0, HEIGHT_CELLS - 1) or column in (0, WIDTH_CELLS - 1)
            wall = column == int(WALL_X_M / RESOLUTION_M) and row * RESOLUTION_M < GAP_FROM_Y_M
            cells.append(100 if border or wall else 0)
    grid.data = cells
    return grid


def transform(parent, child, x_m, y_m, stamp):
    message = TransformStamped()
    message.header.stamp = stamp
    message.header.frame_id = parent
    message.child_frame_id = child
    message.transform.translation.x = x_m
    message.transform.translation.y = y_m
    message.transform.rotation.w = 1.0
    return message


def pose(x_m, y_m):
    message = PoseStamped()
    message.header.frame_id = 'map'
    message.pose.position.x = x_m
    message.pose.position.y = y_m
    message.pose.orientation.w = 1.0
    return message


class StaticWorld(object):
    """/clock at wall speed and the standing robot's tf every 50 ms of wall time: the clock source paces
    itself on wall time, since sim time is what it makes."""

    def __init__(self):
        self.clock = rospy.Publisher('/clock', Clock, queue_size=1)
        self.tf = tf2_ros.TransformBroadcaster()
        self.map = rospy.Publisher('/map', OccupancyGrid, queue_size=1, latch=True)
        self.map.publish(occupancy_grid())
        self.start_wall_s = time.time()
        self.repeater = Repeater(0.05, self._tick)

    def _tick(self):
        now = rospy.Time.from_sec(1.0 + time.time() - self.start_wall_s)
        self.clock.publish(Clock(clock=now))
        self.tf.sendTransform([transform('map', 'odom', 0.0, 0.0, now),
                               transform('odom', 'base_link', START_XY_M[0], START_XY_M[1], now)])


class PlanRecorder(object):
    def __init__(self, topic):
        self.plans = []
        self.subscriber = rospy.Subscriber(topic, Path, self.plans.append)


def path_length_m(path):
    points = [(p.pose.position.x, p.pose.position.y) for p in path.poses]
    return sum(math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in zip(points, points[1:]))


class TestRealMoveBaseLoads(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.world = StaticWorld()

    @classmethod
    def tearDownClass(cls):
        cls.world.repeater.stop()

    def _check_pair(self, namespace, global_planner, local_planner):
        node = '/%s/move_base' % namespace
        recorder = PlanRecorder('%s/%s/plan' % (node, global_planner))
        # move_base offers make_plan once its costmaps have the map and the robot's pose, and its planner
        # (hence the plan's publisher) exists by then.
        rospy.wait_for_service(node + '/make_plan', timeout=60.0 * TIMEOUT_SCALE)
        wait_for(lambda: recorder.subscriber.get_num_connections(), 10.0,
                 'a connection to %s' % recorder.subscriber.name)
        answer = rospy.ServiceProxy(node + '/make_plan', GetPlan)(
            start=pose(*START_XY_M), goal=pose(*GOAL_XY_M), tolerance=0.0)
        poses = answer.plan.poses
        self.assertGreater(len(poses), 10, 'no plan from %s/make_plan' % node)
        end = poses[-1].pose.position
        self.assertLess(math.hypot(end.x - GOAL_XY_M[0], end.y - GOAL_XY_M[1]), 0.15)
        # Round the wall: through the gap, clear of its end by the robot's radius.
        self.assertGreater(max(p.pose.position.y for p in poses), GAP_FROM_Y_M + ROBOT_RADIUS_M)
        self.assertGreater(path_length_m(answer.plan), 1.5 * math.hypot(GOAL_XY_M[0] - START_XY_M[0],
                                                                        GOAL_XY_M[1] - START_XY_M[1]))
        wait_for(lambda: recorder.plans, 10.0, 'a plan on %s' % recorder.subscriber.name)
        # The local planner's server holds config/move_base's limits, not its cfg's defaults.
        limits = Client('%s/%s' % (node, local_planner), timeout=30.0 * TIMEOUT_SCALE).get_configuration()
        self.assertAlmostEqual(limits['max_vel_x'], 1.0)
        self.assertAlmostEqual(limits['acc_lim_x'], 1.5)
        if local_planner == 'DWAPlannerROS':
            self.assertAlmostEqual(limits['max_vel_trans'], 1.0)
        else:
            self.assertNotIn('max_vel_trans', limits)

    def test_navfn_with_dwa(self):
        self._check_pair(*PAIRS[0])

    def test_navfn_with_trajectory_planner(self):
        self._check_pair(*PAIRS[1])

    def test_global_planner_with_dwa(self):
        self._check_pair(*PAIRS[2])

    def test_global_planner_with_trajectory_planner(self):
        self._check_pair(*PAIRS[3])


if __name__ == '__main__':
    rospy.init_node('smoke_world')
    rostest.rosrun('pecc_ros1', 'real_move_base_smoke', TestRealMoveBaseLoads)
