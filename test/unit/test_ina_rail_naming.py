"""The INA260's rail name (MOTORS by default, renameable) and ina_publisher's ~rails forms."""
import functools

import pytest
import rosgraph.names

from pecc_ros1.testing import fake_sysfs as fs
from pecc_ros1.hardware.ina import (INA260_RAIL_NAME, Ina260Hwmon, Ina260I2c, InaDeviceError, discover_rail_readers,
                                    open_rail_reader)
from pecc_ros1.ros.robot.ina_publisher import check_rail_topics, parse_rail_name, parse_rails, rail_topics


def resolver(node_name):
    return functools.partial(rosgraph.names.resolve_name, namespace_=node_name)


def test_the_ina260_rail_is_the_motors_by_default(tmp_path):
    assert INA260_RAIL_NAME == 'MOTORS'
    assert Ina260I2c(smbus_factory=lambda number: fs.FakeIna260Bus()).rail_names() == ['MOTORS']
    assert Ina260Hwmon(fs.make_ina260_hwmon_tree(str(tmp_path))).rail_names() == ['MOTORS']
    assert rail_topics(['MOTORS']) == {'MOTORS': 'motors'}


@pytest.mark.parametrize('kernel_driver', [False, True])
def test_discovery_renames_the_ina260_rail_on_either_path(tmp_path, kernel_driver):
    sysfs = str(tmp_path)
    fs.make_ina3221_iio_tree(sysfs)
    if kernel_driver:
        fs.make_ina260_hwmon_tree(sysfs, power_w=9.0, device='1-0045')
    bus = fs.FakeIna260Bus(address=0x45, voltage_v=12.0, current_a=0.5)
    reader = open_rail_reader(sysfs, rails=['cpu', 'base'], ina260_address=0x45, smbus_factory=lambda n: bus,
                              ina260_rail_name='BASE')
    assert reader.rail_names() == ['CPU', 'BASE']
    assert reader.read_rails()['BASE'] == (9.0 if kernel_driver else 6.0)   # the hwmon's 9 W, or 12 V x 0.5 A


def test_an_empty_ina260_rail_name_is_refused(tmp_path):
    with pytest.raises(InaDeviceError, match='non-empty name'):
        discover_rail_readers(str(tmp_path), ina260_rail_name=' ')
    with pytest.raises(ValueError, match='~ina260_rail'):
        parse_rail_name('', '~ina260_rail')
    assert parse_rail_name(' BASE ', '~ina260_rail') == 'BASE'


def test_a_missing_rail_other_than_the_ina260_gets_no_ina260_hint(tmp_path):
    fs.make_ina3221_iio_tree(str(tmp_path))
    with pytest.raises(InaDeviceError) as error:
        open_rail_reader(str(tmp_path), rails=['CPU', 'VDD_IN'])
    assert 'no rail named VDD_IN' in str(error.value) and 'INA260' not in str(error.value)


def test_the_i2c_bus_is_closed_when_a_requested_rail_is_missing(tmp_path):
    fs.make_ina3221_iio_tree(str(tmp_path))
    bus = fs.FakeIna260Bus(address=0x45)
    with pytest.raises(InaDeviceError, match='no rail named VDD_IN'):
        open_rail_reader(str(tmp_path), rails=['MOTORS', 'VDD_IN'], ina260_address=0x45, smbus_factory=lambda n: bus)
    assert bus.closed


def test_rails_parameter_takes_names_a_string_or_pecc_nodes_rails_list():
    assert parse_rails(['cpu', 'MOTORS']) == ['cpu', 'MOTORS']
    assert parse_rails('cpu, motors') == ['cpu', 'motors']
    assert parse_rails(None) == [] and parse_rails([]) == []
    entries = [{'name': 'CPU', 'topic': '/ina_publisher/cpu', 'type': 'Float64'},
               {'name': 'MOTORS', 'topic': '/ina_publisher/motors'}]
    assert parse_rails(entries) == ['CPU', 'MOTORS']
    with pytest.raises(ValueError, match='not both'):
        parse_rails(['CPU', {'name': 'MOTORS'}])
    with pytest.raises(ValueError, match='unknown key'):
        parse_rails([{'name': 'CPU', 'topc': '/ina_publisher/cpu'}])
    with pytest.raises(ValueError, match='expected a list'):
        parse_rails(3)


def test_rails_list_topics_must_be_the_ones_this_node_publishes():
    entries = [{'name': 'CPU', 'topic': '/ina_publisher/cpu', 'type': 'Float64'},
               {'name': 'MOTORS', 'topic': '/ina_publisher/motors', 'type': 'std_msgs/Float64'}]
    check_rail_topics(entries, resolver('/ina_publisher'))
    check_rail_topics(['CPU', 'MOTORS'], resolver('/elsewhere'))   # plain names: nothing to check
    with pytest.raises(ValueError, match=r'rail CPU is expected on /ina_publisher/cpu, but this node publishes it '
                                         r'on /ina_power/cpu'):
        check_rail_topics(entries, resolver('/ina_power'))
    with pytest.raises(ValueError, match='rail MOTORS is expected on /ina_publisher/ina260'):
        check_rail_topics([{'name': 'MOTORS', 'topic': '/ina_publisher/ina260'}], resolver('/ina_publisher'))
    with pytest.raises(ValueError, match='rail CPU has type Float32'):
        check_rail_topics([{'name': 'CPU', 'topic': '/ina_publisher/cpu', 'type': 'Float32'}],
                          resolver('/ina_publisher'))
    # No topic: pecc_node listens on the rail's name, which this node does not publish.
    with pytest.raises(ValueError, match='rail CPU is expected on /CPU'):
        check_rail_topics([{'name': 'CPU'}], resolver('/ina_publisher'))
