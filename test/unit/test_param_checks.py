"""The parameter checks every node uses (ROS-free)."""
import pytest

from pecc_ros1.param_checks import (ConfigError, check_bool, check_choice, check_in_range, check_int,
                                    check_non_negative, check_positive, parse_nvpmodel_modes, parse_rails,
                                    check_reconfigure, settings_from_config)

CONFIG = {'mode': 'pecc_delta', 'rd_des': 0.7, 'omega': 2.0, 'delta': 5.0, 'budget': 100.0, 'fixed_f_hz': 1.5e9,
          'fixed_s_max_mps': 0.8, 'stale_after_s': 1.0, 'cal_hysteresis': 0.05, 'restore_at_task_end': False}


def test_rails_of_every_type_and_alias():
    rails = parse_rails([{'name': 'cpu', 'topic': '/ina/cpu', 'type': 'Float32'},
                         {'name': 'gpu', 'topic': 'gpu_w', 'type': 'std_msgs/Float64'},
                         {'name': 'battery', 'topic': '/battery', 'type': 'sensor_msgs/BatteryState'},
                         {'name': 'soc'}])
    assert [(r.name, r.topic, r.msg_type) for r in rails] == [
        ('cpu', '/ina/cpu', 'Float32'), ('gpu', 'gpu_w', 'Float64'), ('battery', '/battery', 'BatteryState'),
        ('soc', 'soc', 'Float64')]


@pytest.mark.parametrize('value, message', [
    (None, 'non-empty list'),
    ([], 'non-empty list'),
    ('cpu', 'non-empty list'),
    (['cpu'], '~rails[0]: expected a mapping'),
    ([{'topic': '/x'}], '~rails[0]: a rail needs a non-empty name'),
    ([{'name': 'cpu', 'type': 'Int32'}], "~rails[0] (cpu): type 'Int32'"),
    ([{'name': 'cpu', 'topics': '/x'}], 'unknown key(s) topics'),
    ([{'name': 'cpu'}, {'name': 'cpu', 'topic': '/y'}], 'repeated: cpu'),
])
def test_bad_rails_name_the_parameter(value, message):
    with pytest.raises(ConfigError) as raised:
        parse_rails(value)
    assert message in str(raised.value)


def test_choices_and_positive_numbers():
    assert check_choice('tf', ('tf', 'auto'), '~pose_source') == 'tf'
    with pytest.raises(ConfigError, match='~pose_source'):
        check_choice('odom', ('tf', 'auto'), '~pose_source')
    assert check_positive('2.5', '~rate') == 2.5
    for bad in (0, -1, float('nan'), float('inf'), 'fast', None, 10 ** 400):   # 10 ** 400: no float holds it
        with pytest.raises(ConfigError, match='~rate'):
            check_positive(bad, '~rate')
    assert check_non_negative(0, '~s_max_ceiling_mps') == 0.0
    assert check_non_negative('1.2', '~s_max_ceiling_mps') == 1.2
    for bad in (-0.1, float('nan'), float('inf'), 'fast', None, True, -10 ** 400, 10 ** 400):
        with pytest.raises(ConfigError, match='~s_max_ceiling_mps'):
            check_non_negative(bad, '~s_max_ceiling_mps')


def test_nvpmodel_modes_mapping_or_pairs():
    assert parse_nvpmodel_modes({}) is None
    assert parse_nvpmodel_modes(None) is None
    assert parse_nvpmodel_modes({'1.2e9': 3, 2265600000: '0'}) == {1.2e9: 3, 2265600000.0: 0}
    assert parse_nvpmodel_modes([[1.2e9, 3]]) == {1.2e9: 3}
    with pytest.raises(ConfigError, match='~nvpmodel_modes'):
        parse_nvpmodel_modes({'1.2e9': 'maxn'})
    with pytest.raises(ConfigError, match='~nvpmodel_modes'):
        parse_nvpmodel_modes({-5: 1})


def test_settings_from_the_reconfigure_config():
    settings = settings_from_config(CONFIG, solver='milp', cal_margin=0.1)
    assert (settings.mode, settings.rd_des_m, settings.omega, settings.delta_s) == ('pecc_delta', 0.7, 2.0, 5.0)
    assert (settings.fixed_f_hz, settings.fixed_s_max_mps, settings.cal_hysteresis) == (1.5e9, 0.8, 0.05)
    assert (settings.solver, settings.cal_margin) == ('milp', 0.1)
    with pytest.raises(ValueError, match="'fastest'"):
        settings_from_config(dict(CONFIG, mode='fastest'))


@pytest.mark.parametrize('value, expected', [(3, 3), ('4', 4), (5.0, 5), (-1, -1)])
def test_integers(value, expected):
    assert check_int(value, '~seed') == expected


@pytest.mark.parametrize('value', [3.7, 'three', True, None, float('nan'), float('inf')])
def test_not_integers(value):
    with pytest.raises(ConfigError, match='~seed: expected an integer'):
        check_int(value, '~seed')


def test_an_integer_below_its_minimum():
    assert check_int(1, '~window', minimum=1) == 1
    with pytest.raises(ConfigError, match='~window: must be at least 1, got 0'):
        check_int(0, '~window', minimum=1)


def test_a_range_open_or_closed_at_each_end():
    assert check_in_range(0.0, '~cal_margin', 0.0, 1.0, high_open=True) == 0.0
    with pytest.raises(ConfigError, match=r'~cal_margin: a fraction of the budget in \[0, 1\), got 1'):
        check_in_range(1, '~cal_margin', 0.0, 1.0, high_open=True, meaning='a fraction of the budget')
    assert check_in_range(1.0, '~guard_min_fraction', 0.0, 1.0, low_open=True) == 1.0
    for bad in (0.0, float('nan'), True, 'half', 10 ** 400):
        with pytest.raises(ConfigError, match='~guard_min_fraction'):
            check_in_range(bad, '~guard_min_fraction', 0.0, 1.0, low_open=True)


@pytest.mark.parametrize('value, expected', [(True, True), (False, False), (1, True), (0, False),
                                             ('false', False), ('True', True)])
def test_booleans(value, expected):
    assert check_bool(value, '~guard_enabled') is expected


@pytest.mark.parametrize('value', ['yes', 2, None, 0.5])
def test_not_booleans(value):
    with pytest.raises(ConfigError, match='~guard_enabled: expected true or false'):
        check_bool(value, '~guard_enabled')


def test_a_finite_reconfigure_update_passes():
    check_reconfigure(CONFIG)
    check_reconfigure({'mode': 'ee', 'budget': 0})  # only the numbers it has are checked


@pytest.mark.parametrize('name', ['rd_des', 'omega', 'delta', 'budget', 'fixed_f_hz', 'fixed_s_max_mps',
                                  'stale_after_s', 'cal_hysteresis'])
@pytest.mark.parametrize('value', [float('nan'), float('inf'), float('-inf'), 'nan', None, 10 ** 400],
                         ids=['nan', 'inf', '-inf', 'text', 'none', 'past_1e308'])
def test_every_number_of_the_cfg_refuses_a_non_finite_value(name, value):
    with pytest.raises(ValueError, match='not a finite number: %s' % name):
        check_reconfigure(dict(CONFIG, **{name: value}))


def test_every_bad_number_is_named_at_once():
    with pytest.raises(ValueError, match=r"budget nan, stale_after_s inf"):
        check_reconfigure(dict(CONFIG, budget=float('nan'), stale_after_s=float('inf')))


@pytest.mark.parametrize('check', [check_positive, check_non_negative])
def test_a_bool_is_no_number(check):
    with pytest.raises(ConfigError, match='~x: expected a number, got True'):
        check(True, '~x')
