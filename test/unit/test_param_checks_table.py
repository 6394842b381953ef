"""pecc_node's ~table_f_hz (the frequencies of a table built from ~models_dir): parsed, or refused by name."""
import pytest

from pecc_ros1.param_checks import TABLE_SPEED_PARAMS, ConfigError, parse_table_f_hz


@pytest.mark.parametrize('value', [None, '', []])
def test_empty_means_the_robots_own_frequencies(value):
    assert parse_table_f_hz(value) is None


@pytest.mark.parametrize('value', [[2.0e9, 1113600000, 2.0e9], '2e9, 1113600000', (1113600000.0, 2000000000)])
def test_a_list_or_a_comma_separated_string_gives_distinct_ascending_frequencies(value):
    assert parse_table_f_hz(value) == [1113600000.0, 2000000000.0]


def test_a_single_number_is_one_frequency():
    assert parse_table_f_hz(1.5e9) == [1.5e9]


@pytest.mark.parametrize('value, message', [
    ([1113600, 2265600], '~table_f_hz: 1.1136e+06 is below 10 MHz'),  # kHz, as sysfs lists them
    ('1.2e9,fast', "~table_f_hz: expected a number, got 'fast'"),
    ([1.2e9, -1.0], '~table_f_hz: must be a finite positive number'),
    ([True], '~table_f_hz: expected frequencies in Hz'),
    ({'a': 1}, '~table_f_hz: expected a number'),
])
def test_bad_frequencies_are_refused_naming_the_parameter(value, message):
    with pytest.raises(ConfigError) as raised:
        parse_table_f_hz(value)
    assert message in str(raised.value)


def test_the_speed_parameters_default_to_train_models_grid():
    assert TABLE_SPEED_PARAMS == (('~table_s_min_mps', 0.4), ('~table_s_max_mps', 2.4), ('~table_s_step_mps', 0.04))
