"""pecc_node's plan subscription off the wire (ros.robot.plan_topic): NavfnROS's two copies of one planning
cycle (the second with the goal pose appended, the same stamp) have one key read from the serialized
bytes, a new cycle another; what is not a stamped plan has none; decode_plan gives the Path or a
ValueError, never another exception, and reads the frame and points as genpy's deserialize does.
"""
import copy
import io

import pytest

rospy = pytest.importorskip('rospy')
nav_msgs = pytest.importorskip('nav_msgs.msg')
geometry_msgs = pytest.importorskip('geometry_msgs.msg')

from pecc_ros1.ros.robot.plan_topic import decode_plan, plan_key  # noqa: E402


def plan(n_poses=800, stamp_s=12.5, frame='map', x0_m=1.0, pose_frame='map'):
    path = nav_msgs.Path()
    path.header.seq = 7
    path.header.frame_id = frame
    path.header.stamp = rospy.Time.from_sec(stamp_s)
    for k in range(n_poses):
        pose = geometry_msgs.PoseStamped()
        pose.header.frame_id = pose_frame
        pose.header.stamp = path.header.stamp
        pose.pose.position.x = x0_m + 0.025 * k
        pose.pose.position.y = -0.5
        pose.pose.orientation.w = 1.0
        path.poses.append(pose)
    return path


def with_goal_appended(path):
    second = copy.deepcopy(path)
    goal = copy.deepcopy(path.poses[-1])
    goal.pose.position.x += 0.02
    second.poses.append(goal)
    return second


def wire(msg):
    buff = io.BytesIO()
    msg.serialize(buff)
    return buff.getvalue()


def any_msg(msg, md5sum=None, type_name='nav_msgs/Path'):
    raw = rospy.AnyMsg().deserialize(wire(msg))
    raw._connection_header = {'md5sum': md5sum or msg._md5sum, 'type': type_name}
    return raw


def test_the_key_holds_the_stamp_frame_and_first_pose():
    assert plan_key(wire(plan())) == (12, 500000000, b'map', 1.0, -0.5)


def test_both_copies_of_a_planning_cycle_have_one_key():
    first = plan()
    assert plan_key(wire(first)) == plan_key(wire(with_goal_appended(first)))


@pytest.mark.parametrize('other', [
    plan(stamp_s=13.0),           # the next planning cycle
    plan(x0_m=1.1),               # another start, same stamp
    plan(frame='odom'),           # another frame
])
def test_another_cycle_has_another_key(other):
    assert plan_key(wire(other)) != plan_key(wire(plan()))


def test_a_longer_pose_frame_is_skipped_to_read_the_first_position():
    assert plan_key(wire(plan(pose_frame='a/much/longer/frame')))[3:] == (1.0, -0.5)


@pytest.mark.parametrize('msg', [plan(n_poses=0), plan(stamp_s=0.0)], ids=['empty', 'unstamped'])
def test_an_empty_or_unstamped_plan_has_no_key(msg):
    assert plan_key(wire(msg)) is None


@pytest.mark.parametrize('cut', [0, 3, 11, 15, 19, 22, 40, 57])  # the first pose's x, y end at byte 58
def test_bytes_too_short_to_tell_have_no_key(cut):
    assert plan_key(wire(plan())[:cut]) is None
    assert plan_key(wire(plan())[:58]) is not None


def genpy_points(buff):
    """What rospy's typed subscription would give: the genpy Path's poses."""
    path = nav_msgs.Path().deserialize(buff)
    return path.header.frame_id, [(pose.pose.position.x, pose.pose.position.y) for pose in path.poses]


def test_decode_reads_the_frame_and_points_as_genpy_does():
    path = plan(n_poses=50, frame='world')
    for k, pose in enumerate(path.poses):  # frame_ids of every length shift where each position is
        pose.header.frame_id = 'f' * (k % 7)
        pose.pose.position.y = -0.5 + 0.001 * k
        pose.pose.orientation.z = 0.3
    frame, points = decode_plan(any_msg(path))
    assert (frame, points) == genpy_points(wire(path))
    assert frame == 'world' and len(points) == 50 and points[3] == (1.075, -0.497)


def test_decode_of_an_empty_plan_has_no_points():
    assert decode_plan(any_msg(plan(n_poses=0))) == ('map', [])


def test_decode_without_a_connection_header_takes_the_bytes_as_a_path():
    assert decode_plan(rospy.AnyMsg().deserialize(wire(plan(n_poses=2))))[1] == [(1.0, -0.5), (1.025, -0.5)]


def test_decode_refuses_another_type():
    with pytest.raises(ValueError, match='std_msgs/String'):
        decode_plan(any_msg(plan(n_poses=1), md5sum='992ce8a1687cec8c8bd883ec73ca41d1', type_name='std_msgs/String'))


@pytest.mark.parametrize('cut', [1, 8, 56, 100])  # within the last orientation, position, header; the first pose
def test_decode_of_cut_bytes_is_a_value_error(cut):
    raw = rospy.AnyMsg().deserialize(wire(plan(n_poses=2))[:-cut])
    with pytest.raises(ValueError, match='does not deserialize'):
        decode_plan(raw)


def test_decode_of_bytes_past_the_last_pose_is_a_value_error():
    raw = rospy.AnyMsg().deserialize(wire(plan(n_poses=2)) + b'\0' * 4)
    with pytest.raises(ValueError, match='does not deserialize'):
        decode_plan(raw)
