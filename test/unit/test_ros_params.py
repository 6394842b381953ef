"""The one parameter reader of every node (pecc_ros1.ros.params.get): default, check, and the parameter
named in every refusal. rospy.get_param is replaced by a dict: no master needed."""
import pytest

rospy = pytest.importorskip('rospy')
from pecc_ros1.param_checks import (ConfigError, check_choice, check_int, check_positive,  # noqa: E402
                                    parse_rails)
from pecc_ros1.ros import params  # noqa: E402


@pytest.fixture
def server(monkeypatch):
    values = {}

    def get_param(name, default=None):
        return values.get(name, default)
    monkeypatch.setattr(rospy, 'get_param', get_param)
    return values


def test_the_default_when_unset_and_the_value_when_set(server):
    assert params.get('rate_hz', 50.0, check_positive) == 50.0
    server['~rate_hz'] = '20'
    assert params.get('rate_hz', 50.0, check_positive) == 20.0
    assert params.get('frame', 'map') == 'map', 'no check: the raw value'


def test_the_check_gets_its_arguments_and_the_parameter_name(server):
    server['~solver'] = 'simplex'
    with pytest.raises(ConfigError, match=r"~solver: 'simplex' is not one of exact, milp"):
        params.get('solver', 'exact', check_choice, choices=('exact', 'milp'))
    server['~window'] = 0
    with pytest.raises(ConfigError, match='~window: must be at least 1'):
        params.get('window', 50, check_int, minimum=1)
    server['~rails'] = [{'name': 'cpu', 'type': 'Int8'}]
    with pytest.raises(ConfigError, match=r'~rails\[0\] \(cpu\)'):
        params.get('rails', None, parse_rails)


def test_a_check_that_fails_in_its_own_way_still_names_the_parameter(server):
    def strict(value, param):
        return {'a': 1}[value]  # KeyError is not a ValueError: it propagates as it is
    server['~x'] = 'a'
    assert params.get('x', None, strict) == 1

    def plain(value, param):
        raise ValueError('no good')
    with pytest.raises(ConfigError, match=r"~x: no good \(got 'a'\)"):
        params.get('x', None, plain)
