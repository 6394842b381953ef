"""pecc_node's ~markers (visualization_msgs/MarkerArray): the plan's predicted energy on RViz.

Three markers in ~global_frame, published at the status rate and only while someone subscribes:
- ns plan_energy: the remaining plan as a line strip, each point coloured by the predicted cumulative
  energy at the pair in force against E_avail (pecc_ros1.plan_energy: green -> yellow, red past it);
- ns run_out: a red sphere where the budget would run out at this pair (deleted when it would not);
- ns status: a text at the robot: E_consumed / E_b, the forecast EBU, the pair.
Between tasks the markers are deleted. The plan is the one the node gave the controller (on_plan), so
the plan topic is deserialized once, by the node.
"""
import math
from typing import List, Tuple

import rospy
from geometry_msgs.msg import Point
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from pecc_ros1.plan_energy import colours, cumulative_fractions, plan_tail, run_out_point

LINE_WIDTH_M = 0.25
RUN_OUT_DIAMETER_M = 0.6
TEXT_HEIGHT_M = 1.2
TEXT_ABOVE_M = 2.0


def _colour(rgb, alpha=1.0):
    return ColorRGBA(rgb[0], rgb[1], rgb[2], alpha)


class PlanMarkers(object):
    """The ~markers of a PeccNode (its lock, controller and config: global_frame)."""

    def __init__(self, node):
        self.node = node
        self.publisher = rospy.Publisher('~markers', MarkerArray, queue_size=1)
        self.published = 0
        self._shown = False
        self._plan_xy = None  # the task's plan, as the node gave it to the controller (which keeps only d_r)

    def on_plan(self, points_xy):
        # type: (List[Tuple[float, float]]) -> None
        """The plan the controller now follows (called by the node with its lock held)."""
        self._plan_xy = points_xy

    def maybe_publish(self):
        """Publish when subscribed (called from the status timer)."""
        if self.publisher.get_num_connections() == 0:
            return
        array = self.build()
        if array is not None:
            self.publisher.publish(array)
            self.published += 1

    def build(self):
        """The MarkerArray now; None between tasks once the markers were deleted."""
        node = self.node
        with node.lock:
            controller = node.controller
            status = controller.status(rospy.get_time())
            pose = controller.last_pose
            plan_xy = self._plan_xy
            per_metre = controller.forecast_j_per_m()
        if not status['task_active'] or pose is None or plan_xy is None \
                or not math.isfinite(status['remaining_distance_m']):
            if not self._shown:
                return None
            self._shown = False
            return MarkerArray([self._marker(ns, Marker.DELETE) for ns in ('plan_energy', 'run_out', 'status')])
        self._shown = True
        tail = plan_tail(plan_xy, status['remaining_distance_m'])
        fractions = cumulative_fractions(tail, per_metre, status['energy_available_j'])
        return MarkerArray([self._plan_marker(tail, fractions), self._run_out_marker(tail, fractions),
                            self._text_marker(pose, status)])

    def _marker(self, ns, action, marker_type=Marker.LINE_STRIP):
        marker = Marker()
        marker.header.frame_id = self.node.config.global_frame
        marker.header.stamp = rospy.Time.now()
        marker.ns = ns
        marker.id = 0
        marker.type = marker_type
        marker.action = action
        marker.pose.orientation.w = 1.0
        return marker

    def _plan_marker(self, tail, fractions):
        marker = self._marker('plan_energy', Marker.ADD)
        marker.scale.x = LINE_WIDTH_M
        marker.points = [Point(float(x), float(y), 0.05) for x, y in tail]
        marker.colors = [_colour(rgb) for rgb in colours(fractions, len(tail))]
        marker.color = _colour((1.0, 1.0, 1.0))
        return marker

    def _run_out_marker(self, tail, fractions):
        point = run_out_point(tail, fractions)
        if point is None:
            return self._marker('run_out', Marker.DELETE, Marker.SPHERE)
        marker = self._marker('run_out', Marker.ADD, Marker.SPHERE)
        marker.pose.position.x, marker.pose.position.y, marker.pose.position.z = point[0], point[1], 0.1
        marker.scale.x = marker.scale.y = marker.scale.z = RUN_OUT_DIAMETER_M
        marker.color = _colour((1.0, 0.0, 0.0))
        return marker

    def _text_marker(self, pose, status):
        marker = self._marker('status', Marker.ADD, Marker.TEXT_VIEW_FACING)
        marker.pose.position.x, marker.pose.position.y, marker.pose.position.z = pose[0], pose[1], TEXT_ABOVE_M
        marker.scale.z = TEXT_HEIGHT_M
        marker.color = _colour((1.0, 1.0, 1.0))
        marker.text = status_text(status)
        return marker


def status_text(status):
    """E_consumed / E_b, the forecast EBU and the pair, for the text marker."""
    ebu = status['forecast_ebu']
    pair = ('no pair' if not math.isfinite(status['f_hz'])
            else '%.3g GHz %.2f m/s' % (status['f_hz'] / 1e9, status['s_max_mps']))
    return '%.0f / %.0f J\nforecast EBU %s\n%s' % (
        status['energy_consumed_j'], status['budget_j'], '-' if not math.isfinite(ebu) else '%.2f' % ebu, pair)
