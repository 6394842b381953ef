#!/usr/bin/env python3
"""rostest: pecc_node's markers as a real RViz draws them (pecc_markers_rviz.test, under Xvfb).

Mid-task (a third of the budget spent), a screenshot of the display (ImageMagick's import) must show
the markers' green (the plan the budget covers) and red (past where it would run out) as RViz renders
them. Skipped, with the reason, without a display (run under xvfb-run), RViz or ImageMagick.

Every wait is for what the screen shows: RViz can take longer to come up on a loaded machine than the
robot takes to spend a third of its budget, so the test first waits for RViz's 3D view on screen, then
takes screenshots until the colours are drawn (or the task ends), never sleeping a fixed time. RViz
sometimes dies in its first seconds under Xvfb (pecc_markers_rviz.test respawns it); a screenshot taken
just before such a death shows the 3D view, which is why the colours are waited for on later ones.
"""
import functools
import os
import shutil
import subprocess
import threading
import unittest

import numpy as np
import rospy
import rostest
from visualization_msgs.msg import MarkerArray

from pecc_ros1.msg import PeccStatus
import waiting

wait_for = functools.partial(waiting.wait_for, period_s=0.1)
MIN_PIXELS = 40           # the strip is ~2 px wide on screen: a few metres of it
BACKGROUND_RGB = (40, 40, 40)  # rviz/pecc.rviz's background: where it is, is the 3D view


def missing():
    """Why the check cannot run here, or ''."""
    if not os.environ.get('DISPLAY'):
        return 'no DISPLAY: run under xvfb-run -a -s "-screen 0 1280x900x24" rostest pecc_ros1 pecc_markers_rviz.test'
    for tool, package in (('rviz', 'rviz'), ('import', 'imagemagick')):
        if shutil.which(tool) is None:
            return '%s not installed (apt-get install %s)' % (tool, package)
    return ''


def render_area(image):
    """The 3D view of a screenshot: the bounding box of the background colour (the panels, their green
    and red icons included, lie outside it)."""
    rows, columns = np.nonzero(np.all(image == BACKGROUND_RGB, axis=2))
    if rows.size == 0:
        return image[:0, :0]
    return image[rows.min():rows.max() + 1, columns.min():columns.max() + 1]


def colour_pixels(image):
    """(green, red) pixel counts of the 3D view of an RGB uint8 image: the markers' colours, not the grey,
    blue or cyan of the grid, the plan, the scan and the robot."""
    view = render_area(image)
    r, g, b = (view[:, :, channel].astype(int) for channel in range(3))
    green = np.count_nonzero((g > 180) & (r < 110) & (b < 90))
    red = np.count_nonzero((r > 170) & (g < 70) & (b < 70))
    return green, red


class RvizMarkersTest(unittest.TestCase):
    def setUp(self):
        reason = missing()
        if reason:
            rospy.logwarn('pecc_markers_rviz skipped: %s', reason)  # rosunit's XML drops the skip's reason
            self.skipTest(reason)
        self.lock = threading.Lock()
        self.status = None
        self.markers = 0
        rospy.Subscriber('/pecc/status', PeccStatus, self._on_status, queue_size=5)
        rospy.Subscriber('/pecc/markers', MarkerArray, self._on_markers, queue_size=5)

    def _on_status(self, msg):
        with self.lock:
            self.status = msg

    def _on_markers(self, msg):
        with self.lock:
            self.markers += 1

    def _screenshot(self):
        """The display as an RGB array, and where it was saved."""
        from PIL import Image
        path = rospy.get_param('~screenshot')
        os.makedirs(os.path.dirname(path), exist_ok=True)
        subprocess.check_call(['import', '-window', 'root', path], timeout=60)
        return np.asarray(Image.open(path).convert('RGB')), path

    def _task_active(self):
        with self.lock:
            return self.status is not None and self.status.task_active

    def test_the_marker_colours_are_on_screen_mid_task(self):
        wait_for(lambda: render_area(self._screenshot()[0]).size > 0, 120.0, "RViz's 3D view on screen",
                 period_s=1.0)
        wait_for(lambda: self.status is not None and self.status.task_active and self.status.mode == 'pecc_cal'
                 and self.status.energy_consumed_j > self.status.budget_j / 3.0 and self.markers > 3,
                 180.0, 'a third of the budget spent, with markers')
        seen = []

        def colours_drawn():
            image, path = self._screenshot()
            seen[:] = [colour_pixels(image), path, self._task_active()]
            (green, red), _, active = seen
            return not active or (green > MIN_PIXELS and red > MIN_PIXELS)

        wait_for(colours_drawn, 30.0, 'the markers drawn by RViz', period_s=0.5)
        (green, red), path, active = seen
        rospy.loginfo('screenshot %s: %d green, %d red pixels', path, green, red)
        self.assertTrue(active, 'the task ended before RViz drew the markers (%s)' % path)
        self.assertGreater(green, MIN_PIXELS, 'green of the markers on screen (%s)' % path)
        self.assertGreater(red, MIN_PIXELS, 'red of the markers on screen (%s)' % path)


if __name__ == '__main__':
    rospy.init_node('test_pecc_markers_rviz')
    rostest.rosrun('pecc_ros1', 'pecc_markers_rviz', RvizMarkersTest)
