"""The power rails' messages: the topics pecc_node meters them on (one subscriber a topic, each message
read into rail samples), and the pecc_ros1/RailPowers that ina_publisher and the simulated AGR publish.

- std_msgs/Float32, Float64: one rail a topic, in W, stamped on arrival.
- sensor_msgs/BatteryState: one rail a topic, |voltage x current|, stamped by its header (0: on arrival).
- pecc_ros1/RailPowers: several rails a topic, one message a read cycle (ina_publisher ~rails), stamped by
  its header (0: on arrival). Each configured rail takes its own name's power (in any case) out of every
  message; a rail the message leaves out (its read failed that cycle) has no sample then, as when a one-rail topic
  misses a cycle, and names the configuration does not list are not metered.

A message that cannot be read (a RailPowers with names and power_w of different lengths) gives every
rail of its topic a NaN sample, so the meter counts it as invalid and the node can say why.

pecc_node takes RailPowers serialized (a rospy.AnyMsg subscription) and reads it from the bytes
(rail_powers_layout): genpy's deserializing of the names, a few strings 50 times a second that are the
same in every message, was over a tenth of the node's CPU. The names' bytes are decoded and matched to
the rails again only when they change. A deserialized RailPowers (a test's, a bag's) is read as well.
"""
import collections
import struct
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple

import rospy
from sensor_msgs.msg import BatteryState
from std_msgs.msg import Float32, Float64

from pecc_ros1.param_checks import MULTI_RAIL_TYPE, RailSpec

# (rail name, header stamp [s] or None for "on arrival", power [W])
Sample = Tuple[str, Optional[float], float]


def rail_powers_class():
    # type: () -> Any
    """pecc_ros1/RailPowers, imported when first needed: catkin generates it, and the unit tests import
    this module without the catkin workspace."""
    from pecc_ros1.msg import RailPowers
    return RailPowers


def rail_powers(stamp, values):
    # type: (rospy.Time, Dict[str, float]) -> Any
    """The ~rails message of one cycle's readings, in the readers' order."""
    msg = rail_powers_class()(names=list(values), power_w=[float(power_w) for power_w in values.values()])
    msg.header.stamp = stamp
    return msg


class RailMessageError(ValueError):
    """A rail message that cannot be read; the text says what is wrong with it."""


RAIL_POWERS_TYPE = 'pecc_ros1/RailPowers'
_UINT32 = struct.Struct('<I')
_STAMP = struct.Struct('<3I')  # std_msgs/Header's seq, stamp.secs, stamp.nsecs (then string frame_id)


def rail_powers_layout(buff):
    # type: (bytes) -> Tuple[Optional[float], int, int, int]
    """(header stamp [s] or None when 0, where the names start, where power_w's count is, its count) of a
    serialized pecc_ros1/RailPowers; RailMessageError when the bytes are not one. The layout: Header
    (uint32 seq, secs, nsecs, string frame_id), string[] names (uint32 count, each a uint32 length and
    its bytes), float64[] power_w (uint32 count, then the values)."""
    try:
        _seq, secs, nsecs = _STAMP.unpack_from(buff, 0)
        names_at = _STAMP.size + _UINT32.size + _UINT32.unpack_from(buff, _STAMP.size)[0]
        (count,) = _UINT32.unpack_from(buff, names_at)
        offset = names_at + _UINT32.size
        for _ in range(count):
            offset += _UINT32.size + _UINT32.unpack_from(buff, offset)[0]
        (power_count,) = _UINT32.unpack_from(buff, offset)
    except struct.error as error:
        raise RailMessageError('%d byte(s) that are not a RailPowers (%s)' % (len(buff), error))
    if offset + _UINT32.size + 8 * power_count != len(buff):
        raise RailMessageError('%d byte(s), but a RailPowers of %d power(s) ending at byte %d'
                               % (len(buff), power_count, offset + _UINT32.size + 8 * power_count))
    if count != power_count:
        raise RailMessageError('%d names but %d powers: the message is dropped' % (count, power_count))
    stamp_s = secs + 1e-9 * nsecs
    return (stamp_s if stamp_s > 0.0 else None), names_at, offset, power_count


def decode_names(buff, names_at, count):
    # type: (bytes, int, int) -> List[str]
    """The names of a serialized RailPowers whose names (their count first) start at names_at."""
    names = []
    offset = names_at + _UINT32.size
    for _ in range(count):
        (length,) = _UINT32.unpack_from(buff, offset)
        names.append(bytes(buff[offset + _UINT32.size:offset + _UINT32.size + length]).decode('utf-8', 'replace'))
        offset += _UINT32.size + length
    return names


def _stamp_s(header):
    # type: (object) -> Optional[float]
    stamp_s = header.stamp.to_sec()  # type: ignore[attr-defined]
    return stamp_s if stamp_s > 0.0 else None


class RailTopic(object):
    """One subscribed topic: its message class and the rails it carries."""

    def __init__(self, topic, msg_type, names):
        # type: (str, str, Sequence[str]) -> None
        self.topic = topic
        self.msg_type = msg_type
        self.names = list(names)
        # A RailPowers name matches whatever its case, as a one-rail topic (the rail's name lowercased) did.
        self._name_by_key = dict((name.lower(), name) for name in self.names)
        self._read = {'Float32': self._read_number, 'Float64': self._read_number,
                      'BatteryState': self._read_battery,
                      MULTI_RAIL_TYPE: self._read_rail_powers}[msg_type]  # type: Callable[[object], List[Sample]]
        # The last names' bytes seen on a serialized RailPowers, and which rail each name is (None: not metered).
        self._names_bytes = None  # type: Optional[bytes]
        self._rail_of_name = []  # type: List[Optional[str]]

    @property
    def message_class(self):
        # type: () -> Any
        if self.msg_type == MULTI_RAIL_TYPE:
            return rospy.AnyMsg  # read from its bytes (module doc)
        return {'Float32': Float32, 'Float64': Float64, 'BatteryState': BatteryState}[self.msg_type]

    def read(self, msg):
        # type: (object) -> List[Sample]
        """The message's samples; RailMessageError when it cannot be read."""
        try:
            return self._read(msg)
        except (TypeError, ValueError, AttributeError) as error:
            raise RailMessageError('%s: %s' % (self.topic, error))

    def invalid(self):
        # type: () -> List[Sample]
        """What an unreadable message counts as: a NaN sample for each of the topic's rails."""
        return [(name, None, float('nan')) for name in self.names]

    def _read_number(self, msg):
        return [(self.names[0], None, float(msg.data))]

    def _read_battery(self, msg):
        # sensor_msgs/BatteryState: current is negative while discharging; the rail's draw is |V x I|.
        return [(self.names[0], _stamp_s(msg.header), abs(float(msg.voltage) * float(msg.current)))]

    def _read_rail_powers(self, msg):
        buff = getattr(msg, '_buff', None)
        if buff is not None:
            return self._read_rail_powers_bytes(msg, buff)
        names, powers_w = msg.names, msg.power_w
        if len(names) != len(powers_w):
            raise RailMessageError('%d names but %d powers: the message is dropped' % (len(names), len(powers_w)))
        stamp_s = _stamp_s(msg.header)
        taken = ((self._name_by_key.get(str(name).lower()), power_w) for name, power_w in zip(names, powers_w))
        return [(name, stamp_s, float(power_w)) for name, power_w in taken if name is not None]

    def _read_rail_powers_bytes(self, msg, buff):
        # type: (Any, bytes) -> List[Sample]
        """A serialized RailPowers (a rospy.AnyMsg): the names matched to the rails once per new names."""
        header = getattr(msg, '_connection_header', None) or {}
        if header.get('type', RAIL_POWERS_TYPE) != RAIL_POWERS_TYPE:
            raise RailMessageError('a %s message, not %s' % (header['type'], RAIL_POWERS_TYPE))
        stamp_s, names_at, powers_at, count = rail_powers_layout(buff)
        names_bytes = bytes(buff[names_at:powers_at])
        if names_bytes != self._names_bytes:
            names = decode_names(buff, names_at, count)
            self._rail_of_name = [self._name_by_key.get(name.lower()) for name in names]
            self._names_bytes = names_bytes
        powers_w = struct.unpack_from('<%dd' % count, buff, powers_at + _UINT32.size)
        return [(name, stamp_s, power_w) for name, power_w in zip(self._rail_of_name, powers_w) if name is not None]


def rail_topics(rails):
    # type: (Sequence[RailSpec]) -> List[RailTopic]
    """The topics to subscribe, in the order of ~rails (parse_rails has checked that only RailPowers
    rails share a topic)."""
    by_topic = collections.OrderedDict()  # type: Dict[str, List[RailSpec]]
    for rail in rails:
        by_topic.setdefault(rail.topic, []).append(rail)
    return [RailTopic(topic, sharing[0].msg_type, [rail.name for rail in sharing])
            for topic, sharing in by_topic.items()]
