"""The global plan as pecc_node takes it off the wire, serialized (a rospy.AnyMsg subscription).

NavfnROS publishes each plan twice per planning cycle, the second copy with the goal pose appended and
the same header stamp, and deserializing an ~800-pose nav_msgs/Path costs more than all of the node's
other callbacks: plan_key tells a repeat from the first bytes of the serialized message, so only a new
cycle is deserialized (decode_plan).
"""
import struct
from typing import Optional

import genpy
from nav_msgs.msg import Path

_HEADER = struct.Struct('<3I')  # std_msgs/Header's seq, stamp.secs, stamp.nsecs (then string frame_id)
_LENGTH = struct.Struct('<I')  # a string's or an array's length
_XY = struct.Struct('<2d')  # geometry_msgs/Point's x, y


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
    # type: (genpy.Message) -> Path
    """The nav_msgs/Path in a rospy.AnyMsg. ValueError when the publisher's type is another (the
    subscription takes any) or the bytes do not deserialize."""
    header = getattr(raw, '_connection_header', None) or {}
    if header.get('md5sum', Path._md5sum) != Path._md5sum:
        raise ValueError('a %s message ignored (not nav_msgs/Path)' % header.get('type', '?'))
    try:
        return Path().deserialize(raw._buff)
    except genpy.DeserializationError as error:
        raise ValueError('a plan that does not deserialize ignored: %s' % error)
