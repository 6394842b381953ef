"""Module input rails (VDD_IN, POM_5V_IN): the power is the input plus the rails outside the module.

On the Xavier NX and the Orin NX/Nano VDD_IN already contains VDD_CPU_GPU_CV and VDD_SOC; summing all
three counted the module 1.4-1.6 times. The shipped rails YAMLs for those boards meter VDD_IN and the
INA260's MOTORS, and a list with VDD_IN beside its own sub-rails is refused.
"""
import functools
import os
import types

import pytest
import rosgraph.names
import yaml

from pecc_ros1.hardware import rail_sets
from pecc_ros1.hardware.ina import INA260_RAIL_NAME, open_rail_reader
from pecc_ros1.param_checks import ConfigError, parse_rails
from pecc_ros1.ros.robot.ina_publisher import check_rail_topics
from pecc_ros1.testing import fake_sysfs as fs

PACKAGE = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
INA260_ADDRESS = 0x45
resolve_as_ina_publisher = functools.partial(rosgraph.names.resolve_name, namespace_='/ina_publisher')

# (rails YAML, the board's INA3221 channels, their devices)
BOARDS = {
    'xavier_nx': ('rails_xavier_nx_ina3221_ina260.yaml', fs.XAVIER_NX_RAILS_W, fs.ORIN_NX_INA3221_DEVICES),
    'orin_nx': ('rails_orin_nx_ina3221_ina260.yaml', fs.ORIN_NX_RAILS_W, fs.ORIN_NX_INA3221_DEVICES),
    'agx_orin': ('rails_agx_orin_ina3221_ina260.yaml', fs.AGX_ORIN_RAILS_W, fs.AGX_ORIN_INA3221_DEVICES),
}


def yaml_rails(file_name):
    with open(os.path.join(PACKAGE, 'config', file_name)) as handle:
        return yaml.safe_load(handle)['rails']


def board_reader(sysfs, board, rails=None, motors_w=6.0):
    _, channels, devices = BOARDS[board]
    fs.make_ina3221_hwmon_tree(sysfs, rails_w=channels, devices=devices)
    bus = fs.FakeIna260Bus(address=INA260_ADDRESS, voltage_v=12.0, current_a=motors_w / 12.0)
    return open_rail_reader(sysfs, rails=rails, ina260_address=INA260_ADDRESS, smbus_factory=lambda number: bus)


def test_with_vdd_in_the_power_is_vdd_in_plus_the_motors_not_every_rail(tmp_path):
    reader = board_reader(str(tmp_path), 'orin_nx')
    values = reader.read_rails()
    assert sorted(values) == ['MOTORS', 'VDD_CPU_GPU_CV', 'VDD_IN', 'VDD_SOC']
    assert rail_sets.summed_rails(values) == ['VDD_IN', 'MOTORS']
    assert rail_sets.total_power_w(values) == pytest.approx(8.8 + 6.0)
    assert sum(values.values()) == pytest.approx(8.8 + 3.1 + 2.0 + 6.0)   # what was published before


def test_pom_5v_in_is_a_module_input_too():
    values = {'POM_5V_IN': 4.0, 'POM_5V_GPU': 1.0, 'POM_5V_CPU': 1.5, 'MOTORS': 2.0}
    assert rail_sets.total_power_w(values) == 6.0
    assert rail_sets.inner_rails(values) == ['POM_5V_GPU', 'POM_5V_CPU']


@pytest.mark.parametrize('values', [dict(fs.XAVIER_RAILS_W, MOTORS=6.0),
                                    {'VDD_GPU_SOC': 4.8, 'VDD_CPU_CV': 2.6, 'VIN_SYS_5V0': 3.9, 'MOTORS': 6.0}])
def test_without_a_module_input_every_rail_is_summed(values):
    assert rail_sets.summed_rails(values) == list(values)
    assert rail_sets.total_power_w(values) == pytest.approx(sum(values.values()))


@pytest.mark.parametrize('names', [['VDD_IN', 'VDD_SOC', 'MOTORS'], ['vdd_in', 'VDD_CPU_GPU_CV'],
                                   ['POM_5V_IN', 'POM_5V_GPU']])
def test_a_module_input_beside_its_sub_rails_is_refused_naming_them(names):
    with pytest.raises(rail_sets.RailSetError, match=r'already contains .*%s.*counts that power twice' % names[1]):
        rail_sets.check_rail_set(names)


@pytest.mark.parametrize('names', [['VDD_IN', 'MOTORS'], ['VDD_CPU_GPU_CV', 'VDD_SOC', 'MOTORS'],
                                   [name for name, _ in fs.XAVIER_RAILS_W] + ['MOTORS']])
def test_rail_lists_that_count_nothing_twice_are_accepted(names):
    rail_sets.check_rail_set(names)


def test_pecc_nodes_rails_parser_refuses_vdd_in_beside_its_sub_rails():
    entries = [{'name': 'VDD_IN', 'topic': '/ina_publisher/vdd_in'},
               {'name': 'VDD_SOC', 'topic': '/ina_publisher/vdd_soc'},
               {'name': 'MOTORS', 'topic': '/ina_publisher/motors'}]
    with pytest.raises(ConfigError, match=r'~rails: VDD_IN is the whole module.s input and already contains '
                                          r'VDD_SOC.*List VDD_IN alone with the rails outside the module \(MOTORS\)'):
        parse_rails(entries)


@pytest.mark.parametrize('board', sorted(BOARDS))
def test_each_shipped_boards_rails_yaml_is_what_ina_publisher_publishes_there(tmp_path, board):
    entries = yaml_rails(BOARDS[board][0])
    names = [spec.name for spec in parse_rails(entries)]   # pecc_node's parser: accepted
    assert INA260_RAIL_NAME in names
    check_rail_topics(entries, resolve_as_ina_publisher)
    reader = board_reader(str(tmp_path), board, rails=names)
    values, errors = reader.read_each()
    assert errors == [] and sorted(values) == sorted(names)
    # Metering these rails (pecc_node sums its YAML's rails) gives the board's true power.
    everything = board_reader(str(tmp_path / 'all'), board).read_rails()
    assert sum(values.values()) == pytest.approx(rail_sets.total_power_w(everything) - (
        0.0 if board != 'agx_orin' else everything['VDDQ_VDD2_1V8AO']))


def test_the_xavier_nx_and_orin_yamls_meter_the_module_by_vdd_in_alone():
    for board in ('xavier_nx', 'orin_nx'):
        assert [entry['name'] for entry in yaml_rails(BOARDS[board][0])] == ['VDD_IN', INA260_RAIL_NAME]


def test_ina_publishers_total_on_an_orin_is_vdd_in_plus_the_motors(tmp_path, monkeypatch):
    from pecc_ros1.ros.robot import ina_publisher

    class Recorder(object):
        def __init__(self, topic, *args, **kwargs):
            self.topic, self.sent = topic, []

        def publish(self, message):
            self.sent.append(message.data)
    monkeypatch.setattr(ina_publisher.rospy, 'Publisher', Recorder)
    # ~rails' message class is generated by catkin, and its stamp needs a node's clock: stand-ins for both.
    monkeypatch.setattr(ina_publisher, 'rail_powers_class', lambda: 'RailPowers')
    monkeypatch.setattr(ina_publisher, 'rail_powers', lambda stamp, values: types.SimpleNamespace(data=(stamp, values)))
    monkeypatch.setattr(ina_publisher.rospy.Time, 'now', staticmethod(lambda: 'read time'))
    node = ina_publisher.InaPublisher(board_reader(str(tmp_path), 'orin_nx'))
    node.step()
    assert node._total_publisher.sent == [pytest.approx(8.8 + 6.0)]
    assert node._rail_publishers['VDD_SOC'].sent == [pytest.approx(2.0)]   # still published on its own
    # ~rails: every rail of the cycle in one message, stamped with the time of the read.
    [(stamp, values)] = node._rails_publisher.sent
    assert stamp == 'read time'
    assert values == {'VDD_IN': pytest.approx(8.8), 'VDD_CPU_GPU_CV': pytest.approx(3.1),
                      'VDD_SOC': pytest.approx(2.0), INA260_RAIL_NAME: pytest.approx(6.0)}


def test_a_sweep_over_ina_publishers_namespace_leaves_the_sub_rails_of_vdd_in_out():
    from pecc_ros1.ros.tools.sweep_backend import _summed
    found = {'motors': '/ina_publisher/motors', 'vdd_cpu_gpu_cv': '/ina_publisher/vdd_cpu_gpu_cv',
             'vdd_in': '/ina_publisher/vdd_in', 'vdd_soc': '/ina_publisher/vdd_soc'}
    assert _summed(found) == {'motors': '/ina_publisher/motors', 'vdd_in': '/ina_publisher/vdd_in'}
    xavier = {name.lower(): '/ina_publisher/' + name.lower() for name, _ in fs.XAVIER_RAILS_W}
    assert _summed(xavier) == xavier
