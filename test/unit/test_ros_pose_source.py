"""pecc_node's PoseSource without a master: auto's order (the feedback while it is fresh, with the tf
listener paused, then tf; the feedback alone when tf2_ros cannot be imported, as on Melodic with
Python 3) and the pose age limit (~pose_timeout_s).

rospy's Subscriber and tf2_ros' Buffer work without init_node, so the class is built as the node builds
it (what of tf2_ros needs a master left out); messages and transforms are handed to
it directly, and every time is given explicitly.
"""
import functools
import sys
import time

import pytest

rospy = pytest.importorskip('rospy')
move_base_msgs = pytest.importorskip('move_base_msgs.msg')

from pecc_ros1.param_checks import ConfigError  # noqa: E402
from pecc_ros1.ros.robot.pose_source import TF_PAUSED, PoseSource  # noqa: E402

TIMEOUT_S = 3.0


def feedback(x_m, y_m, stamp_s, frame='map'):
    msg = move_base_msgs.MoveBaseActionFeedback()
    msg.feedback.base_position.header.frame_id = frame
    msg.feedback.base_position.header.stamp = rospy.Time.from_sec(stamp_s)
    msg.feedback.base_position.pose.position.x = x_m
    msg.feedback.base_position.pose.position.y = y_m
    msg.feedback.base_position.pose.orientation.w = 1.0
    return msg


def transform(x_m, y_m, stamp_s):
    from geometry_msgs.msg import TransformStamped
    stamped = TransformStamped()
    stamped.header.frame_id = 'map'
    stamped.header.stamp = rospy.Time.from_sec(stamp_s)
    stamped.child_frame_id = 'base_link'
    stamped.transform.translation.x = x_m
    stamped.transform.translation.y = y_m
    stamped.transform.rotation.w = 1.0
    return stamped


def make(mode):
    return PoseSource(mode, 'map', 'base_link', '/move_base/feedback', timeout_s=TIMEOUT_S)


@pytest.fixture
def broken_tf2(tmp_path, monkeypatch):
    """A tf2_ros whose import fails as Melodic's does under Python 3 (tf2_py built for Python 2)."""
    package = tmp_path / 'tf2_ros'
    package.mkdir()
    (package / '__init__.py').write_text(
        'raise ImportError("dynamic module does not define module export function (PyInit__tf2)")\n')
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.delitem(sys.modules, 'tf2_ros', raising=False)


@pytest.fixture
def tf2_ros(monkeypatch):
    """The real tf2_ros without what needs a master: the listener (the tests fill the buffer themselves)
    and the buffer's ~tf2_frames debug service."""
    module = pytest.importorskip('tf2_ros')
    monkeypatch.setattr(module, 'TransformListener', lambda buffer: None)
    monkeypatch.setattr(module, 'Buffer', functools.partial(module.Buffer, debug=False))
    return module


def test_auto_falls_back_to_feedback_when_tf2_ros_cannot_be_imported(broken_tf2):
    source = make('auto')
    assert 'PyInit__tf2' in source.tf_error
    assert source.current(100.0) is None and source.lost is None  # nothing yet: no pose, not a lost one
    source._on_feedback(feedback(1.5, -2.0, 100.0))
    assert source.current(100.2) == (1.5, -2.0)
    assert source.in_use == 'feedback'


def test_pose_source_tf_refuses_to_start_without_tf2_ros(broken_tf2):
    with pytest.raises(ConfigError, match='~pose_source tf.*PyInit__tf2'):
        make('tf')


def test_auto_takes_the_feedback_while_it_is_fresh_then_tf(tf2_ros):
    source = make('auto')
    assert source.current(49.9) is None
    assert 'base_link' in source.tf_error or 'map' in source.tf_error  # no feedback yet: tf's own message
    source._on_feedback(feedback(4.0, 0.0, 50.0))
    source._buffer.set_transform(transform(4.2, 0.1, 50.0), 'test')
    assert source.current(50.1) == (4.0, 0.0)  # both fresh: the feedback
    assert source.in_use == 'feedback'
    source._buffer.set_transform(transform(4.5, 0.1, 53.4), 'test')
    assert source.current(53.5) == (4.5, 0.1)  # the feedback 3.5 s old: tf
    assert source.in_use == 'tf' and source.tf_error is None


class FakeListener(object):
    """tf2_ros.TransformListener without a master: counts the listeners made and unregistered."""
    made = 0
    unregistered = 0

    def __init__(self, buffer):
        FakeListener.made += 1

    def unregister(self):
        FakeListener.unregistered += 1


def wait_until(predicate, timeout_s=5.0):
    """The pause and the resume run in a thread of their own: wait for their effect."""
    deadline = time.monotonic() + timeout_s
    while not predicate():
        assert time.monotonic() < deadline, 'timed out'
        time.sleep(0.01)


def test_auto_pauses_the_tf_listener_while_the_feedback_is_fresh_and_resumes_it(tf2_ros, monkeypatch):
    monkeypatch.setattr(tf2_ros, 'TransformListener', FakeListener)
    monkeypatch.setattr(FakeListener, 'made', 0)
    monkeypatch.setattr(FakeListener, 'unregistered', 0)
    source = make('auto')
    assert FakeListener.made == 1  # tf from the start: no feedback yet
    source._on_feedback(feedback(1.0, 0.0, 10.0))
    assert source.current(10.2) == (1.0, 0.0)
    wait_until(lambda: FakeListener.unregistered == 1 and source.tf_error == TF_PAUSED)
    assert source.current(10.4) == (1.0, 0.0) and FakeListener.made == 1  # still fresh: still paused
    assert source.current(10.7) == (1.0, 0.0)  # 0.7 s old: still the pose, and tf resumes for what follows
    wait_until(lambda: FakeListener.made == 2 and source.tf_error is None)
    assert FakeListener.unregistered == 1


def test_auto_resumes_tf_before_a_short_timeout_loses_the_feedback(tf2_ros, monkeypatch):
    monkeypatch.setattr(tf2_ros, 'TransformListener', FakeListener)
    monkeypatch.setattr(FakeListener, 'made', 0)
    monkeypatch.setattr(FakeListener, 'unregistered', 0)
    source = PoseSource('auto', 'map', 'base_link', '/move_base/feedback', timeout_s=0.6)
    source._on_feedback(feedback(1.0, 0.0, 10.0))
    source.current(10.1)
    wait_until(lambda: FakeListener.unregistered == 1)
    source.current(10.4)  # 0.4 s old: past half the 0.6 s timeout
    wait_until(lambda: FakeListener.made == 2)


def test_a_transform_ages_by_its_stamp_and_feedback_takes_over(tf2_ros):
    source = make('auto')
    source._buffer.set_transform(transform(1.0, 2.0, 100.0), 'test')
    assert source.current(100.0 + TIMEOUT_S) == (1.0, 2.0)
    # tf at Time(0) still returns that transform, but it is too old: it is no pose.
    assert source.current(104.5) is None
    assert source.lost == (pytest.approx(4.5), 'tf')
    assert '4.5 s old' in source.tf_error
    source._on_feedback(feedback(3.0, 2.0, 104.4))
    assert source.current(104.6) == (3.0, 2.0)
    assert source.in_use == 'feedback' and source.lost is None


def test_a_static_transform_never_ages(tf2_ros):
    source = make('tf')
    source._buffer.set_transform_static(transform(7.0, 0.0, 0.0), 'test')
    assert source.current(1e6) == (7.0, 0.0)


def test_a_feedback_pose_older_than_the_timeout_is_lost_then_comes_back(broken_tf2):
    source = make('feedback')
    source._on_feedback(feedback(1.0, 1.0, 10.0))
    assert source.current(10.0 + TIMEOUT_S) == (1.0, 1.0)
    assert source.current(10.0 + TIMEOUT_S + 0.1) is None
    assert source.lost == (pytest.approx(TIMEOUT_S + 0.1), 'feedback')
    source._on_feedback(feedback(2.0, 1.0, 14.0))
    assert source.current(14.1) == (2.0, 1.0)
    assert source.lost is None


def test_a_pose_from_before_a_clock_restart_is_no_pose(broken_tf2):
    source = make('feedback')
    source._on_feedback(feedback(1.0, 1.0, 500.0))
    assert source.current(2.0) is None  # the clock went back to 2 s (a bag loop, a sim reset)
    assert source.lost[1] == 'feedback'


def test_an_unstamped_feedback_ages_from_its_arrival(broken_tf2, monkeypatch):
    source = make('feedback')
    monkeypatch.setattr(rospy, 'get_time', lambda: 20.0)
    source._on_feedback(feedback(1.0, 0.0, 0.0))
    assert source.current(22.0) == (1.0, 0.0)
    assert source.current(23.5) is None
