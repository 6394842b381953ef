"""ina_publisher: the robot's power rails as numbers, one std_msgs/Float64 [W] topic per rail.

ROS API
  Published topics
    ~<rail>  (std_msgs/Float64, W)  one per rail, the rail name lowercased: the INA3221 channels
                                    (/ina_publisher/gpu, cpu, soc, cv, vddrq, sys5v on a Xavier) and
                                    the INA260 on the motor supply (/ina_publisher/motors)
    ~total   (std_msgs/Float64, W)  the power of the published rails: VDD_IN (or POM_5V_IN), where
                                    present, plus the rails outside the module (its sub-rails are
                                    inside it), else their sum; never a *_REGEN rail
                                    (pecc_ros1.hardware.rail_sets); only for cycles where every rail
                                    was read (a partial sum would understate the power)
    ~rails   (pecc_ros1/RailPowers) every rail read in the cycle, in one message stamped with the
                                    read's time (a rail whose read failed is left out): pecc_node
                                    meters rails of type RailPowers from it, one message a cycle
  Parameters
    ~sysfs_root          (str, '/sys')   where to look for bus/i2c/drivers/{ina3221x,ina3221,ina2xx}
    ~i2c_bus             (int, 1)        I2C bus of a user-space INA260
    ~ina260_address      (int, none)     its 7-bit address (64 or '0x45'); none/''/-1 = no user-space INA260
    ~ina260_rail         (str, 'MOTORS') the INA260's rail name (its topic: the name lowercased), user-space
                                         or ina2xx hwmon; MOTORS is what config/rails_*.yaml and the sim use
    ~rate_hz             (float, 50.0)   read-and-publish rate [Hz]
    ~rails               (list, [])      rails to publish, case-insensitive; empty = all found. Names, or
                                         pecc_node's {name, topic, type} list (load the same rails YAML
                                         here): then each topic must be the one this node publishes the
                                         rail on and the type Float64, else the node refuses to start.
                                         The name <ina260_rail>_REGEN (MOTORS_REGEN) adds the power the
                                         INA260 sees flowing back while braking (W >= 0; docs/rails.md)
    ~discovery_timeout_s (float, 0.0)    keep looking for the sensors this long at start-up [s]
    ~max_rail_w          (float, 1000.0) a reading outside [0, this] W is not a measurement: dropped, counted

Reading is done by pecc_ros1.hardware.ina; this node only maps readers to topics. Every read has a
deadline (ros.robot.rail_sampler: a sensor file that blocks stops no other rail, and is logged). A bad
read is counted and logged (throttled) and the node keeps going; no sensor, or a requested rail missing, at
start-up (after ~discovery_timeout_s) is a fatal error.
"""
import re
import sys
import time
from typing import Callable, Dict, List, NamedTuple, Optional

import rospy
from std_msgs.msg import Float64

from pecc_ros1.hardware import rail_sets
from pecc_ros1.hardware.ina import INA260_RAIL_NAME, InaDeviceError, InaError, open_rail_reader
from pecc_ros1.param_checks import (MULTI_RAIL_TYPE, ConfigError, check_int, check_non_negative, check_positive,
                                    check_text)
from pecc_ros1.param_checks import parse_rails as parse_rail_specs
from pecc_ros1.ros import params
from pecc_ros1.ros.robot.rail_sampler import DeadlineSampler
from pecc_ros1.ros.robot.rail_topics import rail_powers, rail_powers_class
from pecc_ros1.ros.rosconsole import route_core_logging

NODE_NAME = 'ina_publisher'
TOTAL_TOPIC = 'total'
RAILS_TOPIC = 'rails'
LOG_THROTTLE_S = 5.0


def topic_name_for(rail_name):
    # type: (str) -> str
    """A valid ROS name from a rail name: lowercase, other characters as '_', never starting with a digit."""
    name = re.sub(r'[^a-z0-9_]', '_', rail_name.lower())
    return name if re.match(r'^[a-z]', name) else 'rail_' + name


def parse_address(value, param='~ina260_address'):
    # type: (object, str) -> Optional[int]
    """~ina260_address: an int, '0x40'/'64', or none/''/-1 for no user-space INA260."""
    if value is None or (isinstance(value, str) and value.strip().lower() in ('', 'none', 'null', 'false')):
        return None
    try:
        address = value if isinstance(value, int) else int(str(value).strip(), 0)
    except ValueError:
        raise ConfigError('%s %r: expected a 7-bit I2C address such as 0x40' % (param, value))
    if address == -1:
        return None
    if not 0x03 <= address <= 0x77:
        raise ConfigError('%s 0x%x: outside the 7-bit I2C range 0x03-0x77' % (param, address))
    return address


def parse_rails(value, param='~rails'):
    # type: (object, str) -> List[str]
    """~rails: a list of names, a comma/space separated string, or pecc_node's {name, topic, type} list;
    empty = all. The topics of such a list are checked by check_rail_topics()."""
    if value is None:
        return []
    if isinstance(value, str):
        return [name for name in re.split(r'[,\s]+', value) if name]
    if isinstance(value, (list, tuple)):
        if value and all(isinstance(entry, dict) for entry in value):
            return [spec.name for spec in parse_rail_specs(value)]
        if any(isinstance(entry, dict) for entry in value):
            raise ConfigError('%s %r: either rail names or {name, topic, type} entries, not both' % (param, value))
        return [str(name) for name in value]
    raise ConfigError('%s %r: expected a list of rail names' % (param, value))


def check_rail_topics(value, resolve):
    # type: (object, Callable[[str], str]) -> None
    """A {name, topic, type} ~rails list (the one pecc_node meters) must name the topics this node
    publishes: ~<rail> as Float64, or ~rails as RailPowers. A rail pecc_node listens for elsewhere would
    never be metered. resolve: a name -> its global name, as seen from this node (rospy.resolve_name)."""
    if not isinstance(value, (list, tuple)) or not value or not all(isinstance(entry, dict) for entry in value):
        return
    for spec in parse_rail_specs(value):
        if spec.msg_type not in ('Float64', MULTI_RAIL_TYPE):
            raise ConfigError('~rails: rail %s has type %s; this node publishes std_msgs/Float64 (~<rail>) and '
                              'pecc_ros1/%s (~%s)' % (spec.name, spec.msg_type, MULTI_RAIL_TYPE, RAILS_TOPIC))
        published = resolve('~' + (RAILS_TOPIC if spec.msg_type == MULTI_RAIL_TYPE else topic_name_for(spec.name)))
        expected = resolve(spec.topic)
        if expected != published:
            raise ConfigError('~rails: rail %s is expected on %s, but this node publishes it on %s (the rails '
                              'YAML and this node\'s name disagree)' % (spec.name, expected, published))


def parse_rail_name(value, param):
    # type: (object, str) -> str
    name = str(value if value is not None else '').strip()
    if not name:
        raise ConfigError('%s %r: a rail needs a non-empty name' % (param, value))
    return name


def rail_topics(rail_names):
    # type: (List[str]) -> Dict[str, str]
    """{rail: topic}; two rails mapping to one topic (or to ~total) is a configuration error."""
    topics = {}  # type: Dict[str, str]
    for rail in rail_names:
        topic = topic_name_for(rail)
        if topic in (TOTAL_TOPIC, RAILS_TOPIC) or topic in topics.values():
            raise ConfigError('rail %s would publish on ~%s, which is already taken' % (rail, topic))
        topics[rail] = topic
    return topics


class InaPublisher(object):
    """Reads every rail once per step() and publishes them; counts what could not be read."""

    def __init__(self, reader):
        self.reader = reader
        self.topics = rail_topics(reader.rail_names())
        self._rail_publishers = {rail: rospy.Publisher('~' + topic, Float64, queue_size=10)
                                 for rail, topic in self.topics.items()}
        self._total_publisher = rospy.Publisher('~' + TOTAL_TOPIC, Float64, queue_size=10)
        self._rails_publisher = rospy.Publisher('~' + RAILS_TOPIC, rail_powers_class(), queue_size=10)
        self.steps = 0
        self.bad_reads = 0

    def step(self):
        # type: () -> None
        self.steps += 1
        read_at = rospy.Time.now()
        try:
            values, errors = self.reader.read_each()
        except Exception as error:  # never let one odd reading stop the stream: count it, say it
            values, errors = {}, [error]
        for rail, power_w in values.items():
            self._rail_publishers[rail].publish(Float64(power_w))
        if values:
            self._rails_publisher.publish(rail_powers(read_at, values))
        if errors:
            self.bad_reads += len(errors)
            rospy.logwarn_throttle(LOG_THROTTLE_S, '%s: %d bad reads in %d cycles; latest: %s' % (
                rospy.get_name(), self.bad_reads, self.steps, errors[-1]))
        elif values:
            self._total_publisher.publish(Float64(rail_sets.total_power_w(values)))


def _open_reader(sysfs_root, rails, i2c_bus, ina260_address, ina260_rail, discovery_timeout_s, rate_hz=50.0):
    deadline = time.monotonic() + max(0.0, discovery_timeout_s)
    while True:
        try:
            # The INA260 over I2C averages over one read period (1 / rate_hz).
            return open_rail_reader(sysfs_root, rails, i2c_bus, ina260_address, ina260_rail_name=ina260_rail,
                                    poll_period_s=1.0 / rate_hz)
        except InaDeviceError as error:
            if time.monotonic() >= deadline or rospy.is_shutdown():
                raise
            rospy.loginfo_throttle(LOG_THROTTLE_S, '%s: waiting for the power sensors: %s' % (
                rospy.get_name(), error))
            time.sleep(0.5)


def _has_rail(rail_names, rail):
    # type: (List[str], str) -> bool
    """rail among rail_names, alone or as several devices' rail_<device> (MOTORS_1_0044)."""
    wanted = rail.lower()
    return any(name.lower() == wanted or name.lower().startswith(wanted + '_') for name in rail_names)


# ina_publisher's private parameters, checked.
Settings = NamedTuple('Settings', [
    ('sysfs_root', str), ('i2c_bus', int), ('ina260_address', Optional[int]), ('ina260_rail', str),
    ('rate_hz', float), ('rails', List[str]), ('discovery_timeout_s', float), ('max_rail_w', float)])


def _read_settings():
    # type: () -> Settings
    """The private parameters, checked; ConfigError naming the parameter otherwise."""
    rails_param = params.get('rails', [])
    check_rail_topics(rails_param, rospy.resolve_name)
    return Settings(
        sysfs_root=params.get('sysfs_root', '/sys', check_text),
        i2c_bus=params.get('i2c_bus', 1, check_int, minimum=0),
        ina260_address=params.get('ina260_address', None, parse_address),
        ina260_rail=params.get('ina260_rail', INA260_RAIL_NAME, parse_rail_name),
        rate_hz=params.get('rate_hz', 50.0, check_positive),
        rails=parse_rails(rails_param),
        discovery_timeout_s=params.get('discovery_timeout_s', 0.0, check_non_negative),
        max_rail_w=params.get('max_rail_w', 1000.0, check_positive),
    )


def main(argv=None):
    # type: (Optional[List[str]]) -> int
    rospy.init_node(NODE_NAME, argv=argv if argv is not None else sys.argv)
    route_core_logging()
    try:
        settings = _read_settings()
        ina260_rail, rails, rate_hz = settings.ina260_rail, settings.rails, settings.rate_hz
        reader = _open_reader(settings.sysfs_root, rails, settings.i2c_bus, settings.ina260_address,
                              ina260_rail, settings.discovery_timeout_s, rate_hz)
        # Every read bounded (one blocking sensor file stops no other rail), readings out of range dropped.
        sampler = DeadlineSampler(reader, max_rail_w=settings.max_rail_w)
        node = InaPublisher(sampler)
    except (ValueError, InaError) as error:  # ConfigError among them
        rospy.logfatal('%s: %s' % (rospy.get_name(), error))
        return 1
    if not rails and not _has_rail(reader.rail_names(), ina260_rail):
        rospy.logwarn('%s: no %s rail (INA260 on the motor supply: give ~ina260_address): the motors\' power is '
                      'not published, and a profile whose power includes them would be overspent'
                      % (rospy.get_name(), ina260_rail))
    rospy.loginfo('%s: publishing %s, ~%s and ~%s at %.1f Hz' % (
        rospy.get_name(), ', '.join('~%s (%s)' % (topic, rail) for rail, topic in node.topics.items()), TOTAL_TOPIC,
        RAILS_TOPIC, rate_hz))
    rate = rospy.Rate(rate_hz)
    try:
        while not rospy.is_shutdown():
            node.step()
            rate.sleep()
    except rospy.ROSInterruptException:
        pass
    finally:
        sampler.close()
    if node.bad_reads:
        rospy.loginfo('%s: %d bad reads in %d cycles (%d stuck, %d out of range)' % (
            rospy.get_name(), node.bad_reads, node.steps, sampler.stuck_reads, sampler.out_of_range))
    return 0
