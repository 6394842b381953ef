"""Fuzz the rails YAML as pecc_node reads it (roslaunch loads the file, parse_rails checks ~rails): any
file YAML can load is a list of rails or ConfigError naming ~rails, one line."""
import io
import os

import pytest
import yaml
from hypothesis import assume, given

from fuzz_mutations import FUZZ_SETTINGS, files_for
from pecc_ros1.param_checks import ConfigError, parse_rails

ROOT = os.path.join(os.path.dirname(__file__), '..', '..')
with io.open(os.path.join(ROOT, 'config', 'rails_xavier_ina3221_ina260.yaml'), 'rb') as _stream:
    VALID = _stream.read()


def rails_value(data):
    """What roslaunch puts on ~rails from the file: its 'rails' key (or the whole document); None when the
    file is no YAML (roslaunch refuses it before pecc_node starts)."""
    try:
        document = yaml.safe_load(data.decode('utf-8'))
    except (UnicodeDecodeError, yaml.YAMLError, RecursionError):
        return None
    return document.get('rails') if isinstance(document, dict) else document


def test_the_seed_file_is_valid():
    assert [rail.name for rail in parse_rails(rails_value(VALID))][-1] == 'MOTORS'


@FUZZ_SETTINGS
@given(data=files_for(VALID))
def test_any_rails_file_parses_or_is_a_config_error(data):
    value = rails_value(data)
    assume(value is not None or b'rails' in data)
    try:
        rails = parse_rails(value)
    except ConfigError as error:
        message = str(error)
        assert message.startswith('~rails') and '\n' not in message, message
    else:
        assert rails and all(rail.name and rail.topic for rail in rails)


@pytest.mark.parametrize('value, expected', [
    ([{'name': 'CPU', 1: 'x', 'z': 2}], "~rails[0]: unknown key(s) 1, z (allowed: name, topic, type)"),
    ([{'name': ['a\nb'], 'topic': '/x'}], None),
], ids=['number key', 'list name'])
def test_odd_entries_are_config_errors(value, expected):
    with pytest.raises(ConfigError) as caught:
        parse_rails(value)
    assert '\n' not in str(caught.value), str(caught.value)
    if expected:
        assert str(caught.value) == expected
