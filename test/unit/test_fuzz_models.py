"""Fuzz the model JSON and training report readers: any bytes load or raise ModelError (or, for a
models directory, TableError) naming the file, one line."""
import io
import json
import os
import re
import shutil
import tempfile

import pytest
from hypothesis import given

import hand_built_models as hb
from fuzz_mutations import FUZZ_SETTINGS, assert_reader_error, files_for
from pecc_ros1.models.base import ModelError
from pecc_ros1.models.mlp import MlpModel
from pecc_ros1.models.table import REPORT_FILE, TableError, load_models_dir, read_training_report


def _saved_model_bytes():
    """rd_model.json as MlpModel.save writes it (saved once into a temporary directory)."""
    directory = tempfile.mkdtemp(prefix='fuzz_model_seed_')
    try:
        path = os.path.join(directory, 'rd_model.json')
        hb.models()['rd_m'].save(path)
        with io.open(path, 'rb') as stream:
            return stream.read()
    finally:
        shutil.rmtree(directory)


MODEL = _saved_model_bytes()
REPORT = json.dumps(hb.training_report(['power_w', 'rd_m']), indent=1, sort_keys=True).encode('utf-8')


def write(directory, name, data):
    path = str(directory / name)
    with open(path, 'wb') as stream:
        stream.write(data)
    return path


def test_the_seed_files_are_valid(tmp_path):
    assert MlpModel.load(write(tmp_path, 'rd_model.json', MODEL)).target == 'rd_m'
    assert read_training_report(write(tmp_path, REPORT_FILE, REPORT))['runs'] == 96


@FUZZ_SETTINGS
@given(data=files_for(MODEL))
def test_any_model_file_loads_or_is_a_model_error(tmp_path_factory, data):
    path = write(tmp_path_factory.mktemp('fuzz'), 'rd_model.json', data)
    try:
        model = MlpModel.load(path)
    except ModelError as error:
        assert_reader_error(error, path)
    else:
        assert model.target


@FUZZ_SETTINGS
@given(data=files_for(REPORT))
def test_any_training_report_loads_or_is_a_model_error(tmp_path_factory, data):
    path = write(tmp_path_factory.mktemp('fuzz'), REPORT_FILE, data)
    try:
        report = read_training_report(path)
    except ModelError as error:
        assert_reader_error(error, path)
    else:
        assert isinstance(report, dict)


@FUZZ_SETTINGS
@given(report=files_for(REPORT))
def test_a_models_directory_with_any_report_loads_or_names_the_file(tmp_path_factory, report):
    directory = tmp_path_factory.mktemp('fuzz')
    hb.write_models_dir(str(directory), with_speed=False)
    path = write(directory, REPORT_FILE, report)
    try:
        load_models_dir(str(directory))
    except (ModelError, TableError) as error:
        assert str(directory) in str(error) and '\n' not in str(error), str(error)
    else:
        assert os.path.exists(path)


@pytest.mark.parametrize('data', [b'[' * 100000, b'{"a":' * 100000], ids=['lists', 'objects'])
def test_json_nested_too_deep_is_a_model_error(tmp_path, data):
    for name, read in (('rd_model.json', MlpModel.load), (REPORT_FILE, read_training_report)):
        path = write(tmp_path, name, data)
        with pytest.raises(ModelError) as caught:
            read(path)
        assert_reader_error(caught.value, path)


HUGE_INTEGER = '9' * 400   # a JSON integer no float holds: float() and math.isfinite() raise OverflowError


def with_huge_integer(data, field):
    """data with the first number after field (e.g. '"mae": ') replaced by HUGE_INTEGER."""
    text = data.decode('utf-8')
    start = text.index(field) + len(field)
    end = start + re.match(r'\s*-?[0-9.eE+-]+', text[start:]).end()
    return (text[:start] + HUGE_INTEGER + text[end:]).encode('utf-8')


@pytest.mark.parametrize('field', ['"mae": ', '"profiled_f_hz": ['])
def test_an_integer_too_large_for_a_float_in_the_report_is_a_model_error(tmp_path, field):
    path = write(tmp_path, REPORT_FILE, with_huge_integer(REPORT, field))
    with pytest.raises(ModelError) as caught:
        read_training_report(path)
    assert_reader_error(caught.value, path)
    assert 'field' in str(caught.value) and 'JSON' not in str(caught.value)


@pytest.mark.parametrize('field', ['"input_scale": [', '"output_scale": ', '"bias": ['])
def test_an_integer_too_large_for_a_float_in_the_model_is_a_model_error(tmp_path, field):
    path = write(tmp_path, 'rd_model.json', with_huge_integer(MODEL, field))
    with pytest.raises(ModelError) as caught:
        MlpModel.load(path)
    assert_reader_error(caught.value, path)
    assert 'JSON' not in str(caught.value)


@pytest.mark.parametrize('spec', ['pecc_ros1.models1e308MlpModel', 'nanc_ros1.models.mlp:MlpModel',
                                  '.mlp:MlpModel', 'pecc_ros1.models.mlp:NoSuchModel'])
def test_a_bad_model_spec_in_the_report_is_a_model_error_naming_its_field(tmp_path, spec):
    hb.write_models_dir(str(tmp_path), with_speed=False)
    report = json.loads(REPORT.decode('utf-8'))
    report['model_specs']['rd_m'] = spec
    path = write(tmp_path, REPORT_FILE, json.dumps(report).encode('utf-8'))
    with pytest.raises(ModelError) as caught:
        load_models_dir(str(tmp_path))
    assert_reader_error(caught.value, path)
    assert 'field model_specs.rd_m' in str(caught.value) and repr(spec) in str(caught.value)
