"""Fuzz the route goals YAML reader: any bytes load or raise SweepError naming the file, one line."""
import io
import os

import pytest
from hypothesis import given

from fuzz_mutations import FUZZ_SETTINGS, assert_reader_error, files_for
from pecc_ros1.profiling.goals import load_route_goals
from pecc_ros1.profiling.sweep import SweepError

ROOT = os.path.join(os.path.dirname(__file__), '..', '..')
with io.open(os.path.join(ROOT, 'config', 'routes', 'example.yaml'), 'rb') as _stream:
    VALID = _stream.read()


def write(tmp_path, data, name='route.yaml'):
    path = str(tmp_path / name)
    with open(path, 'wb') as stream:
        stream.write(data)
    return path


def test_the_seed_file_is_valid(tmp_path):
    route = load_route_goals(write(tmp_path, VALID))
    assert route.name == 'AB' and len(route.goals) == 2


@FUZZ_SETTINGS
@given(data=files_for(VALID))
def test_any_file_loads_or_is_a_sweep_error(tmp_path_factory, data):
    path = write(tmp_path_factory.mktemp('fuzz'), data)
    try:
        route = load_route_goals(path)
    except SweepError as error:
        assert_reader_error(error, path)
    else:
        assert route.goals


@pytest.mark.parametrize('data, expected', [
    (b'goals: [{x: 1, y: 2}]\nname: caf\xe9\n', ':2: not UTF-8 text'),
    (b'goals: [{x: 1, y: 2}]\n1: a\nb: 2\n', ': unknown field(s) 1, b'),
    (b'[' * 100000, ': not valid YAML: nested too deep'),
    (b'goals:\n  - {x: 1, y: 2\n  - {x: 3}\n', ':3: not valid YAML: '),
    (b'goals: [{x: 1, y: ' + b'9' * 400 + b'}]\n', ': goals[0]: y must be a finite number, got 999'),
], ids=['latin-1', 'int key', 'deep', 'open brace', 'past 1e308'])
def test_bad_files_are_one_line_naming_the_file(tmp_path, data, expected):
    path = write(tmp_path, data)
    with pytest.raises(SweepError) as caught:
        load_route_goals(path)
    assert_reader_error(caught.value, path)
    assert str(caught.value).startswith(path + expected), str(caught.value)
