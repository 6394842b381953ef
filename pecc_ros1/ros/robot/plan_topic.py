"""The global plan as pecc_node takes it off the wire, serialized (a rospy.AnyMsg subscription).

NavfnROS publishes each plan twice per planning cycle, the second copy with the goal pose appended and
the same header stamp, and deserializing an ~800-pose nav_msgs/Path into genpy objects costs more than
all of the node's other callbacks: plan_key tells a repeat from the first bytes of the serialized
message, and a new cycle's frame and points are read straight from the bytes (decode_plan) without
building the genpy objects, as no other field of the poses is used.
"""
import struct
from typing import Any, List, Optional, Tuple

from nav_msgs.msg import Path

_HEADER = struct.Struct('<3I')  # std_msgs/Header's seq, stamp.secs, stamp.nsecs (then string frame_id)
_LENGTH = struct.Struct('<I')  # a string's or an array's length
_XY = struct.Struct('<2d')  # geometry_msgs/Point's x, y
_POSE_SIZE = 7 * 8  # geometry_msgs/Pose: Point (3 float64) and Quaternion (4 float64)


def plan_key(buff):
    # type: (bytes) -> Optional[tuple]
    """(stamp secs, nsecs, frame_id, first pose's x, y) of a serialized nav_msgs/Path: the same for both
    copies of a planning cycle. The layout: std_msgs/Header (uint32 seq, secs, nsecs, string frame_id),
    uint32 pose count, then each geometry_msgs/PoseStamped (a Header, then position x, y, z, ...).
    None for an unstamped or empty plan (always read) or bytes too short to tell."""
    try:
        _seq, secs, nsecs = _HEADER.unpack_from(buff, 0)
        frame_end = _HEADER.size + _LENGTH.size + _LENGTH.unpack_from(buff, _HEADER.size)[0]
        (count,) = _LENGTH.unpack_from(buff, frame_end)
        if count == 0 or (secs == 0 and nsecs == 0):
            return None
        first = frame_end + _LENGTH.size + _HEADER.size  # the first pose's frame_id length
        first_xy = _XY.unpack_from(buff, first + _LENGTH.size + _LENGTH.unpack_from(buff, first)[0])
    except struct.error:
        return None
    return (secs, nsecs, bytes(buff[_HEADER.size + _LENGTH.size:frame_end])) + first_xy


def decode_plan(raw):
    # type: (Any) -> Tuple[str, List[Tuple[float, float]]]
    """The header's frame_id and the poses' (x, y) of the nav_msgs/Path in a rospy.AnyMsg. ValueError
    when the publisher's type is another (the subscription takes any) or the bytes are not a Path."""
    header = getattr(raw, '_connection_header', None) or {}
    if header.get('md5sum', Path._md5sum) != Path._md5sum:
        raise ValueError('a %s message ignored (not nav_msgs/Path)' % header.get('type', '?'))
    buff = raw._buff
    try:
        frame_id, points, end = _read_path(buff)
    except (struct.error, UnicodeDecodeError) as error:
        raise ValueError('a plan that does not deserialize ignored: %s' % error)
    if end != len(buff):
        raise ValueError('a plan that does not deserialize ignored: %d byte(s), its poses end at byte %d'
                         % (len(buff), end))
    return frame_id, points


def _read_path(buff):
    # type: (bytes) -> Tuple[str, List[Tuple[float, float]], int]
    """(frame_id, points, where the last pose ends) of a serialized nav_msgs/Path; struct.error when cut
    before the last pose's position."""
    length = _LENGTH.unpack_from
    xy = _XY.unpack_from
    offset = _HEADER.size + _LENGTH.size + length(buff, _HEADER.size)[0]
    frame_id = buff[_HEADER.size + _LENGTH.size:offset].decode('utf-8')
    (count,) = length(buff, offset)
    offset += _LENGTH.size
    points = []
    for _ in range(count):
        offset += _HEADER.size  # the pose's seq and stamp
        offset += _LENGTH.size + length(buff, offset)[0]  # its frame_id
        points.append(xy(buff, offset))
        offset += _POSE_SIZE
    return frame_id, points, offset
