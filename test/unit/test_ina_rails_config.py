"""The rails pecc_node meters by default on a robot are the rails the profile's power sums.

One set, four places: config/rails_xavier_ina3221_ina260.yaml (launch/pecc.launch's and
launch/ina_publisher.launch's default), what ina_publisher publishes on a Xavier with its INA260
configured, what the simulated AGR publishes (config/sim_rails.yaml), and what the sweep that made
config/profiles/xavier_reference.csv summed into power_w. A rail missing from any of them means energy
the profile predicts but pecc_node never meters (or the reverse), and a budget overspent.
"""
import functools
import os
import xml.etree.ElementTree as ElementTree

import pytest
import rosgraph.names
import yaml

from pecc_ros1.testing import fake_sysfs as fs
from pecc_ros1.hardware.ina import INA260_RAIL_NAME, InaDeviceError, open_rail_reader
from pecc_ros1.profile import Profile
from pecc_ros1.profiling.sim_backend import SimSweepBackend
from pecc_ros1.ros.robot.ina_publisher import RAILS_TOPIC, check_rail_topics
from pecc_ros1.param_checks import parse_rails
from pecc_ros1.sim import compute
from pecc_ros1.sweep_log import rail_column

PACKAGE = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
ROBOT_RAILS = os.path.join(PACKAGE, 'config', 'rails_xavier_ina3221_ina260.yaml')
INA3221_ONLY_RAILS = os.path.join(PACKAGE, 'config', 'rails_xavier_ina3221.yaml')
SIM_RAILS = os.path.join(PACKAGE, 'config', 'sim_rails.yaml')
REFERENCE_PROFILE = os.path.join(PACKAGE, 'config', 'profiles', 'xavier_reference.csv')
INA260_ADDRESS = 0x45
# As ina_publisher resolves names: its private namespace is /ina_publisher.
resolve_as_ina_publisher = functools.partial(rosgraph.names.resolve_name, namespace_='/ina_publisher')


def rails_of(path):
    """[(name, topic, type)] of a pecc_node rails YAML, through pecc_node's own parser."""
    with open(path) as handle:
        return [(spec.name, spec.topic, spec.msg_type) for spec in parse_rails(yaml.safe_load(handle)['rails'])]


def launch_arg_default(launch_name, arg_name):
    root = ElementTree.parse(os.path.join(PACKAGE, 'launch', launch_name)).getroot()
    default = next(arg.get('default') for arg in root.findall('arg') if arg.get('name') == arg_name)
    return default.replace('$(find pecc_ros1)', PACKAGE)


def published(rail_names):
    """[(name, topic, type)] as ina_publisher publishes these rails in one message a cycle (~rails)."""
    return [(name, resolve_as_ina_publisher('~' + RAILS_TOPIC), 'RailPowers') for name in rail_names]


def xavier_with_ina260(sysfs, ina260_path):
    """A fake JetPack 4 Xavier (two INA3221, iio) with an INA260 read over I2C or by the ina2xx driver."""
    fs.make_ina3221_iio_tree(sysfs)
    if ina260_path == 'hwmon':
        fs.make_ina260_hwmon_tree(sysfs, power_w=12.0, device='1-%04x' % INA260_ADDRESS)
    bus = fs.FakeIna260Bus(address=INA260_ADDRESS)
    return open_rail_reader(sysfs, i2c_bus=1, ina260_address=INA260_ADDRESS, smbus_factory=lambda number: bus)


def test_the_launch_files_default_to_the_robot_rails_with_the_motors():
    assert launch_arg_default('pecc.launch', 'rails') == ROBOT_RAILS
    assert launch_arg_default('ina_publisher.launch', 'rails') == ROBOT_RAILS
    assert launch_arg_default('ina_publisher.launch', 'ina260_rail') == INA260_RAIL_NAME


def test_pecc_launch_gives_ina_publisher_its_own_rails_file():
    root = ElementTree.parse(os.path.join(PACKAGE, 'launch', 'pecc.launch')).getroot()
    include = next(node for node in root.findall('include') if 'ina_publisher.launch' in node.get('file'))
    args = dict((arg.get('name'), arg.get('value')) for arg in include.findall('arg'))
    assert args['rails'] == '$(arg rails)'


@pytest.mark.parametrize('ina260_path', ['i2c', 'hwmon'])
def test_ina_publisher_with_an_ina260_publishes_exactly_the_robot_rails(tmp_path, ina260_path):
    reader = xavier_with_ina260(str(tmp_path), ina260_path)
    assert published(reader.rail_names()) == rails_of(ROBOT_RAILS)
    assert reader.read_rails()[INA260_RAIL_NAME] > 0.0


def test_ina_publisher_without_an_ina260_publishes_the_ina3221_only_rails(tmp_path):
    fs.make_ina3221_iio_tree(str(tmp_path))
    assert published(open_rail_reader(str(tmp_path)).rail_names()) == rails_of(INA3221_ONLY_RAILS)


def test_the_robot_rails_are_the_simulated_agrs(tmp_path):
    assert rails_of(ROBOT_RAILS) == rails_of(SIM_RAILS)
    # sim_agr publishes every rail of compute.RAILS in one message on <rail_namespace>/rails.
    assert rails_of(SIM_RAILS) == published(compute.RAILS)


def test_the_ina3221_only_rails_are_the_robot_rails_without_the_motors():
    assert rails_of(INA3221_ONLY_RAILS) == [rail for rail in rails_of(ROBOT_RAILS) if rail[0] != INA260_RAIL_NAME]


def test_the_robot_rails_yaml_names_ina_publishers_own_topics():
    check_rail_topics(yaml.safe_load(open(ROBOT_RAILS))['rails'], resolve_as_ina_publisher)
    check_rail_topics(yaml.safe_load(open(SIM_RAILS))['rails'], resolve_as_ina_publisher)


@pytest.mark.parametrize('f_hz, s_max_mps', [(1113600000.0, 0.4), (1881600000.0, 1.2), (2265600000.0, 2.4)])
def test_the_reference_profiles_power_is_the_sum_of_the_robot_rails(f_hz, s_max_mps):
    """The reference profile is trained on sim sweeps whose power_w sums every rail; pecc_node's default
    rails must be those rails, so that what it meters is what the profile predicts."""
    record = SimSweepBackend().run_pair(f_hz, s_max_mps, 0)
    swept_rails = sorted(key for key in record if key.startswith('power_') and key != 'power_w')
    robot_rails = [name for name, _, _ in rails_of(ROBOT_RAILS)]
    assert swept_rails == sorted(rail_column(name) for name in robot_rails)
    metered_w = sum(record[rail_column(name)] for name in robot_rails)
    assert metered_w == pytest.approx(record['power_w'], rel=1e-9)
    predicted_w = Profile.from_csv(REFERENCE_PROFILE).lookup(f_hz, s_max_mps)[0]
    assert metered_w == pytest.approx(predicted_w, rel=0.03)
    # The motors are a large part of it: leaving them out would not be within the profile's error.
    without_motors_w = metered_w - record[rail_column(INA260_RAIL_NAME)]
    assert without_motors_w < 0.9 * predicted_w


def test_a_robot_rails_yaml_asking_for_the_motors_without_an_ina260_is_refused_with_the_reason(tmp_path):
    fs.make_ina3221_iio_tree(str(tmp_path))
    names = [name for name, _, _ in rails_of(ROBOT_RAILS)]
    with pytest.raises(InaDeviceError, match=r'no rail named MOTORS.*INA260 on the motor supply.*~ina260_address'):
        open_rail_reader(str(tmp_path), rails=names)
