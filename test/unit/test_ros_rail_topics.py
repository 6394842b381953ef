"""pecc_node's rail topics: which topics it subscribes for ~rails, and the samples each message gives."""
import math
import struct
import types

import pytest
import rospy
from hypothesis import given
from hypothesis import strategies as st

from pecc_ros1.param_checks import ConfigError, parse_rails
from pecc_ros1.ros.robot.rail_topics import RailMessageError, rail_topics

MULTI = '/ina_publisher/rails'


def header(stamp_s):
    return types.SimpleNamespace(stamp=types.SimpleNamespace(to_sec=lambda: stamp_s))


def rail_powers(names, powers_w, stamp_s=12.5):
    return types.SimpleNamespace(header=header(stamp_s), names=names, power_w=powers_w)


def topics_of(entries):
    return rail_topics(parse_rails(entries))


def test_railpowers_rails_share_one_subscription_and_take_their_own_names():
    [topic] = topics_of([{'name': 'CPU', 'topic': MULTI, 'type': 'RailPowers'},
                         {'name': 'MOTORS', 'topic': MULTI, 'type': 'pecc_ros1/RailPowers'}])
    assert (topic.topic, topic.msg_type, topic.names) == (MULTI, 'RailPowers', ['CPU', 'MOTORS'])
    # GPU is not metered (not in ~rails); a rail left out of a message (MOTORS: its read failed) has no sample.
    assert topic.read(rail_powers(['GPU', 'CPU'], [9.0, 4.5])) == [('CPU', 12.5, 4.5)]
    assert topic.read(rail_powers(['MOTORS', 'CPU'], [20.0, 4.0], stamp_s=0.0)) == [('MOTORS', None, 20.0),
                                                                                    ('CPU', None, 4.0)]
    # Names in another case are the same rails (ina_publisher names them as its sensors do).
    assert topic.read(rail_powers(['cpu', 'Motors'], [4.0, 20.0])) == [('CPU', 12.5, 4.0), ('MOTORS', 12.5, 20.0)]


def test_a_railpowers_message_whose_lists_differ_is_an_error_naming_the_topic():
    [topic] = topics_of([{'name': 'CPU', 'topic': MULTI, 'type': 'RailPowers'},
                         {'name': 'GPU', 'topic': MULTI, 'type': 'RailPowers'}])
    with pytest.raises(RailMessageError, match=r'/ina_publisher/rails: 2 names but 1 powers'):
        topic.read(rail_powers(['CPU', 'GPU'], [4.0]))
    invalid = topic.invalid()
    assert [name for name, _, _ in invalid] == ['CPU', 'GPU'] and all(math.isnan(w) for _, _, w in invalid)


def test_one_rail_topics_keep_one_subscription_each_in_the_order_of_the_rails():
    topics = topics_of([{'name': 'CPU', 'topic': '/cpu', 'type': 'Float64'},
                        {'name': 'BATT', 'topic': '/battery', 'type': 'BatteryState'},
                        {'name': 'GPU', 'topic': MULTI, 'type': 'RailPowers'}])
    assert [(topic.topic, topic.names) for topic in topics] == [('/cpu', ['CPU']), ('/battery', ['BATT']),
                                                               (MULTI, ['GPU'])]
    assert topics[0].read(types.SimpleNamespace(data=3.5)) == [('CPU', None, 3.5)]
    battery = types.SimpleNamespace(header=header(7.0), voltage=36.0, current=-2.0)
    assert topics[1].read(battery) == [('BATT', 7.0, 72.0)]
    with pytest.raises(RailMessageError, match='/cpu'):
        topics[0].read(types.SimpleNamespace(data='not a number'))


@pytest.mark.parametrize('types_', [('Float64', 'Float64'), ('Float64', 'RailPowers'), ('BatteryState', 'RailPowers')])
def test_only_railpowers_rails_may_share_a_topic(types_):
    entries = [{'name': 'CPU', 'topic': '/shared', 'type': types_[0]},
               {'name': 'GPU', 'topic': '/shared', 'type': types_[1]}]
    with pytest.raises(ConfigError, match=r'~rails: rails CPU, GPU share topic /shared, but a \w+ topic carries one '
                                          r'rail \(only RailPowers topics carry several\)'):
        parse_rails(entries)


@given(names=st.lists(st.one_of(st.text(max_size=8), st.sampled_from(['CPU', 'cpu', 'GPU']))),
       powers_w=st.lists(st.floats(allow_nan=True, allow_infinity=True)),
       stamp_s=st.floats(allow_nan=False, allow_infinity=False))
def test_any_railpowers_content_gives_samples_of_the_configured_rails_or_a_reading_error(names, powers_w, stamp_s):
    [topic] = topics_of([{'name': 'CPU', 'topic': MULTI, 'type': 'RailPowers'},
                         {'name': 'GPU', 'topic': MULTI, 'type': 'RailPowers'}])
    try:
        samples = topic.read(rail_powers(names, powers_w, stamp_s))
    except RailMessageError as error:
        assert len(names) != len(powers_w) and str(error).startswith(MULTI)
        return
    assert len(samples) == sum(1 for name in names if name.lower() in ('cpu', 'gpu'))
    for name, stamp, power_w in samples:
        assert name in ('CPU', 'GPU') and isinstance(power_w, float)
        assert stamp == (stamp_s if stamp_s > 0.0 else None)


# ---------------------------------------------------------------------- RailPowers read from its bytes
def serialized(names, powers_w, secs=12, nsecs=500000000, frame_id='', seq=0):
    """A pecc_ros1/RailPowers as genpy serializes it (Header, string[] names, float64[] power_w)."""
    frame = frame_id.encode('utf-8')
    out = struct.pack('<3II', seq, secs, nsecs, len(frame)) + frame + struct.pack('<I', len(names))
    for name in names:
        raw = name.encode('utf-8')
        out += struct.pack('<I', len(raw)) + raw
    return out + struct.pack('<I%dd' % len(powers_w), len(powers_w), *powers_w)


def any_msg(buff, msg_type='pecc_ros1/RailPowers'):
    """What a rospy.AnyMsg subscription hands the callback: the bytes and the connection header."""
    return types.SimpleNamespace(_buff=buff, _connection_header={'type': msg_type})


def cpu_and_gpu():
    [topic] = topics_of([{'name': 'CPU', 'topic': MULTI, 'type': 'RailPowers'},
                         {'name': 'GPU', 'topic': MULTI, 'type': 'RailPowers'}])
    return topic


def test_railpowers_is_subscribed_serialized_and_read_from_its_bytes():
    topic = cpu_and_gpu()
    assert topic.message_class is rospy.AnyMsg
    assert topic.read(any_msg(serialized(['MOTORS', 'cpu', 'GPU'], [20.0, 4.5, 9.0], frame_id='ina'))) == [
        ('CPU', 12.5, 4.5), ('GPU', 12.5, 9.0)]
    # New names (a rail's read failed this cycle) are matched again; an unstamped message is stamped on arrival.
    assert topic.read(any_msg(serialized(['GPU'], [8.0], secs=0, nsecs=0))) == [('GPU', None, 8.0)]
    assert topic.read(any_msg(serialized(['MOTORS', 'cpu', 'GPU'], [21.0, 4.0, 9.5]))) == [
        ('CPU', 12.5, 4.0), ('GPU', 12.5, 9.5)]


@pytest.mark.parametrize('buff, message', [
    (serialized(['CPU', 'GPU'], [4.0]), r'2 names but 1 powers'),
    (serialized(['CPU'], [4.0])[:-3], r'ending at byte'),
    (serialized(['CPU'], [4.0]) + b'\x00', r'ending at byte'),
    (b'\x01\x02', r'not a RailPowers'),
])
def test_a_serialized_railpowers_that_cannot_be_read_is_an_error_naming_the_topic(buff, message):
    with pytest.raises(RailMessageError, match=MULTI + ': .*' + message):
        cpu_and_gpu().read(any_msg(buff))


def test_another_message_type_on_the_railpowers_topic_is_an_error():
    with pytest.raises(RailMessageError, match='a std_msgs/Float64 message, not pecc_ros1/RailPowers'):
        cpu_and_gpu().read(any_msg(struct.pack('<d', 4.0), 'std_msgs/Float64'))


@given(names=st.lists(st.one_of(st.text(max_size=8), st.sampled_from(['CPU', 'cpu', 'GPU']))),
       powers_w=st.lists(st.floats(allow_nan=True, allow_infinity=True)),
       secs=st.integers(0, 2 ** 32 - 1), nsecs=st.integers(0, 999999999))
def test_the_bytes_give_what_the_deserialized_message_gives(names, powers_w, secs, nsecs):
    from_bytes, from_message = cpu_and_gpu(), cpu_and_gpu()
    stamp_s = secs + 1e-9 * nsecs
    try:
        expected = from_message.read(rail_powers(names, powers_w, stamp_s))
    except RailMessageError as error:
        with pytest.raises(RailMessageError, match=str(error)):
            from_bytes.read(any_msg(serialized(names, powers_w, secs, nsecs)))
        return
    got = from_bytes.read(any_msg(serialized(names, powers_w, secs, nsecs)))
    assert [(name, stamp) for name, stamp, _ in got] == [(name, stamp) for name, stamp, _ in expected]
    assert all(a == b or (math.isnan(a) and math.isnan(b)) for (_, _, a), (_, _, b) in zip(got, expected))


@given(buff=st.binary(max_size=200))
def test_any_bytes_give_samples_or_a_reading_error(buff):
    try:
        samples = cpu_and_gpu().read(any_msg(buff))
    except RailMessageError:
        return
    assert all(name in ('CPU', 'GPU') and isinstance(power_w, float) for name, _, power_w in samples)
