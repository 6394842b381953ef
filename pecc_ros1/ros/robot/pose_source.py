"""The robot's pose for pecc_node: tf global_frame -> base_frame, or move_base's feedback base_position.

tf2's Python bindings are often broken on Melodic with Python 3 (tf2_py built for Python 2: importing
tf2_ros fails with "PyInit__tf2"), so ~pose_source auto takes /move_base/feedback alone when tf2_ros
cannot be used.

With auto the feedback comes first while move_base sends it (a goal runs), and the tf listener is
paused meanwhile: a Python tf listener deserializes every /tf message into a tf2 buffer, about a tenth
of pecc_node's CPU beside move_base here (docs/results.md), more on a robot whose /tf carries its
joints. It is resumed once the feedback is older than TF_PAUSE_FRESH_S (at most half ~pose_timeout_s),
so tf has the pose again before the feedback counts as lost: between tasks (~estimate plans from that
pose) and when move_base stops sending. Pausing and resuming talk to the master, so a thread of their
own does it, never the control loop.

A pose older than ~pose_timeout_s counts as no pose: tf at Time(0) returns the last transform however
old it is, and the feedback subscriber keeps its last message, so without an age limit a pose lost
mid-task would freeze d_r and the control loop would keep deciding on it. The age is that of the
transform's stamp (tf), of base_position's stamp (feedback; the receive time when it is unstamped).
"""
import threading
from typing import Optional, Tuple

import rospy
from move_base_msgs.msg import MoveBaseActionFeedback

from pecc_ros1.param_checks import ConfigError

DEFAULT_POSE_TIMEOUT_S = 3.0
TF_PAUSE_FRESH_S = 0.5  # auto: feedback at most this old pauses the tf listener, older resumes it
TF_PAUSED = "paused while move_base's feedback is fresh"


class PoseSource(object):
    """The robot's (x, y) in the global frame: tf global_frame->base_frame (mode tf), the base_position
    of move_base's feedback (feedback), or (auto) the feedback while it is fresh and tf when it is not or
    tf2_ros is unusable; None when none is fresher than timeout_s."""

    def __init__(self, mode, global_frame, base_frame, feedback_topic, timeout_s=DEFAULT_POSE_TIMEOUT_S):
        # type: (str, str, str, str, float) -> None
        self.mode = mode
        self.global_frame = global_frame
        self.base_frame = base_frame
        self.feedback_topic = feedback_topic
        self.timeout_s = float(timeout_s)
        self.in_use = None  # type: Optional[str]  # 'tf' or 'feedback': the source of the last fresh pose
        self.tf_error = None  # type: Optional[str]
        # While the pose is lost (seen before, none fresh now): (the newest one's age [s], its source).
        self.lost = None  # type: Optional[Tuple[float, str]]
        self._lock = threading.Lock()
        self._feedback = None  # type: Optional[Tuple[float, float, float]]  # (x, y, stamp [s])
        self._frame_warned = False
        self._buffer = None
        self._listener = None
        self._tf_exceptions = ()  # type: tuple
        self._tf_toggle = threading.Lock()  # one pause or resume at a time (module doc)
        self._tf_wanted = True  # auto: whether the tf listener should run
        if mode in ('tf', 'auto'):
            self._start_tf()
        self._subscriber = None
        if mode in ('feedback', 'auto'):
            self._subscriber = rospy.Subscriber(feedback_topic, MoveBaseActionFeedback, self._on_feedback,
                                                queue_size=1)

    def _start_tf(self):
        try:
            import tf2_ros
            self._buffer = tf2_ros.Buffer()
            self._listener = tf2_ros.TransformListener(self._buffer)
            self._tf_exceptions = (tf2_ros.LookupException, tf2_ros.ConnectivityException,
                                   tf2_ros.ExtrapolationException, tf2_ros.InvalidArgumentException)
        except Exception as error:  # ImportError, or "PyInit__tf2" from a tf2_py built for Python 2
            self._buffer = None
            if self.mode == 'tf':
                raise ConfigError('~pose_source tf: tf2_ros does not work here (%s); use feedback or auto' % error)
            self.tf_error = 'tf2_ros unusable: %s' % error
            rospy.logwarn('tf2_ros is not usable here (%s): the pose comes from %s', error, self.feedback_topic)

    def _on_feedback(self, msg):
        pose = msg.feedback.base_position
        frame = pose.header.frame_id.lstrip('/')
        if frame and frame != self.global_frame.lstrip('/') and not self._frame_warned:
            self._frame_warned = True
            rospy.logwarn('%s: base_position is in frame %s, not ~global_frame %s (used as is)',
                          self.feedback_topic, frame, self.global_frame)
        stamp_s = pose.header.stamp.to_sec()
        if stamp_s <= 0.0:
            stamp_s = rospy.get_time()
        with self._lock:
            self._feedback = (pose.pose.position.x, pose.pose.position.y, stamp_s)

    def current(self, now_s):
        # type: (float) -> Optional[Tuple[float, float]]
        """The first usable pose at now_s [s, ROS time], tf first (auto: the feedback first, the tf
        listener paused while it is fresh); None when none is known or every one is older than timeout_s
        (or stamped more than timeout_s ahead: from before a clock restart)."""
        sources = (('tf', self._tf_pose), ('feedback', self._feedback_pose))
        if self.mode == 'auto' and self._buffer is not None:
            feedback = self._feedback_pose()
            pause_s = min(TF_PAUSE_FRESH_S, 0.5 * self.timeout_s)  # tf back before the feedback is lost
            self._want_tf(feedback is None or abs(now_s - feedback[2]) > pause_s)
            sources = sources[::-1]
        newest = None  # type: Optional[Tuple[float, str]]  # (age, source) of the least old stale pose
        for source, read in sources:
            found = read()
            if found is None:
                continue
            x_m, y_m, stamp_s = found
            age_s = 0.0 if stamp_s is None else now_s - stamp_s
            if abs(age_s) <= self.timeout_s:
                self._fresh(source)
                return x_m, y_m
            if source == 'tf':
                self.tf_error = '%s -> %s is %.1f s old (~pose_timeout_s %.1f s)' % (
                    self.global_frame, self.base_frame, age_s, self.timeout_s)
            if newest is None or abs(age_s) < abs(newest[0]):
                newest = (age_s, source)
        if newest is not None:
            self._lost(*newest)
        return None

    def _want_tf(self, wanted):
        # type: (bool) -> None
        """auto: resume or pause the tf listener, in a thread of its own (module doc)."""
        if wanted == self._tf_wanted:
            return
        self._tf_wanted = wanted
        worker = threading.Thread(target=self._toggle_tf, name='pose_tf_toggle')
        worker.daemon = True
        worker.start()

    def _toggle_tf(self):
        with self._tf_toggle:
            wanted = self._tf_wanted  # the latest wish, if several came while a toggle ran
            try:
                if wanted and self._listener is None:
                    import tf2_ros
                    self._listener = tf2_ros.TransformListener(self._buffer)
                    self.tf_error = None  # the next read says how tf is
                elif not wanted and self._listener is not None:
                    self._listener.unregister()
                    self._listener = None
                    self.tf_error = TF_PAUSED
            except Exception as error:  # rospy shutting down, the master gone
                rospy.logwarn('pose: cannot %s the tf listener: %s', 'resume' if wanted else 'pause', error)

    def _tf_pose(self):
        # type: () -> Optional[Tuple[float, float, Optional[float]]]
        """(x, y, stamp [s]; None for a chain of static transforms, which never ages) or None."""
        if self._buffer is None:
            return None
        try:
            transform = self._buffer.lookup_transform(self.global_frame, self.base_frame, rospy.Time(0))
        except self._tf_exceptions as error:
            self.tf_error = str(error)
            return None
        self.tf_error = None
        stamp_s = transform.header.stamp.to_sec()
        translation = transform.transform.translation
        return translation.x, translation.y, (stamp_s if stamp_s > 0.0 else None)

    def _feedback_pose(self):
        # type: () -> Optional[Tuple[float, float, float]]
        with self._lock:
            return self._feedback

    def _fresh(self, source):
        # type: (str) -> None
        if self.lost is not None:
            rospy.loginfo('pose back (from %s): decisions resume', source)
        self.lost = None
        self.in_use = source

    def _lost(self, age_s, source):
        # type: (float, str) -> None
        if self.lost is None:
            rospy.logwarn('pose lost: the newest (from %s) is %.1f s old, over ~pose_timeout_s %.1f s; '
                          'the current pair is held until a pose comes', source, age_s, self.timeout_s)
        self.lost = (age_s, source)
