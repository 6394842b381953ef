"""train_models: sweep log in, models + profile.csv + plots out; bad input exits with status 2."""
import hashlib
import json
import os
import subprocess
import sys

import numpy as np
import pytest

from pecc_ros1.testing import synthetic
from pecc_ros1.models.base import DEFAULT_MODEL_SPEC, load_model
from pecc_ros1.models.cli import main
from pecc_ros1.models.table_cli import main as models_table_main
from pecc_ros1.profile import Profile
from pecc_ros1.sweep_log import SweepLog

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SCRIPT = os.path.join(REPO, 'scripts', 'train_models')
F_HZ = [1113600e3, 1651200e3, 2265600e3]
S_MPS = [0.4, 1.2, 2.0, 2.4]
TINY = ['--epochs', '150', '--hidden', '8,8', '--quiet']


def write_sweep(path, **changes):
    log = SweepLog(str(path))
    for record in synthetic.synthetic_runs(F_HZ, S_MPS, runs_per_pair=2, noise=0.01, seed=5):
        record.update(changes)
        log.append(record)
    return str(path)


@pytest.fixture(scope='module')
def trained_dir(tmp_path_factory):
    pytest.importorskip('torch')
    directory = tmp_path_factory.mktemp('cli')
    sweep = write_sweep(directory / 'sweep.csv')
    out_dir = str(directory / 'out')
    status = main(['--runs', sweep, '--out-dir', out_dir, '--s-min', '0.4', '--s-max', '2.4', '--s-step', '0.2']
                  + TINY)
    return status, sweep, out_dir


def test_end_to_end_writes_a_profile_that_profile_loads(trained_dir, capsys):
    status, sweep, out_dir = trained_dir
    assert status == 0
    profile = Profile.from_csv(os.path.join(out_dir, 'profile.csv'))
    assert list(profile.f_hz) == F_HZ  # --f-from-runs is the default
    np.testing.assert_allclose(profile.s_max_mps, np.arange(0.4, 2.41, 0.2))
    assert sorted(profile.extra) == ['avg_speed_mps']
    provenance = '\n'.join(profile.comments)
    sha256 = hashlib.sha256(open(sweep, 'rb').read()).hexdigest()
    assert profile.comments[1] == 'runs: %s (sha256 %s): 24 runs, 24 succeeded, 12 pairs' % (
        os.path.abspath(sweep), sha256)
    assert profile.comments[2] == 'grid: 3 frequencies 1113600000..2265600000 Hz x 11 speeds 0.4..2.4 m/s'
    assert 'power_w: pecc_ros1.models.mlp.MlpModel' in provenance and 'validation' in provenance
    assert 'MAPE' in provenance


def test_end_to_end_writes_loadable_models_plots_and_a_report(trained_dir):
    _, _, out_dir = trained_dir
    for name, target in (('power_model', 'power_w'), ('rd_model', 'rd_m'), ('avg_speed_model', 'avg_speed_mps')):
        model = load_model(DEFAULT_MODEL_SPEC, os.path.join(out_dir, name + '.json'))
        assert model.target == target
        assert open(os.path.join(out_dir, target + '.png'), 'rb').read(4) == b'\x89PNG'
    with open(os.path.join(out_dir, 'training_report.json')) as stream:
        report = json.load(stream)
    assert report['runs'] == 24 and report['models']['rd_m']['validation']['pairs'] == 2


def test_the_table_agrees_with_the_saved_models(trained_dir):
    _, _, out_dir = trained_dir
    profile = Profile.from_csv(os.path.join(out_dir, 'profile.csv'))
    rd_model = load_model(DEFAULT_MODEL_SPEC, os.path.join(out_dir, 'rd_model.json'))
    f_grid, s_grid = np.meshgrid(profile.f_hz, profile.s_max_mps, indexing='ij')
    np.testing.assert_allclose(profile.rd_m, np.maximum(rd_model.predict(f_grid, s_grid), 0.0), rtol=1e-12)


def test_models_table_rebuilds_the_same_table_from_the_saved_models(trained_dir, tmp_path):
    # train_models builds its table from the files it saved, as models_table does: for the same grid the
    # two CSVs differ only in the line saying which tool built the table when.
    _, sweep, out_dir = trained_dir
    rebuilt = str(tmp_path / 'rebuilt.csv')
    assert models_table_main(['--models-dir', out_dir, '--out', rebuilt, '--s-step', '0.2']) == 0
    trained_lines = open(os.path.join(out_dir, 'profile.csv')).read().splitlines()
    rebuilt_lines = open(rebuilt).read().splitlines()
    built_by = [i for i, line in enumerate(trained_lines)
                if line.startswith('# table: built by pecc_ros1 train_models')]
    assert len(built_by) == 1 and len(trained_lines) == len(rebuilt_lines)
    assert rebuilt_lines[built_by[0]].startswith('# table: built by pecc_ros1 models_table on ')
    del trained_lines[built_by[0]], rebuilt_lines[built_by[0]]
    assert rebuilt_lines == trained_lines  # every number and every other provenance line
    assert '# runs: %s (sha256 ' % os.path.abspath(sweep) in '\n'.join(rebuilt_lines)
    assert len(trained_lines) > 3 * 11  # 3 frequencies x 11 speeds: not an empty table


def test_the_script_exits_2_naming_the_bad_line(tmp_path):
    sweep = write_sweep(tmp_path / 'sweep.csv')
    lines = open(sweep).read().splitlines()
    lines[5] = lines[5].replace(',SYN,', ',SYN,abc,', 1)
    with open(sweep, 'w') as stream:
        stream.write('\n'.join(lines) + '\n')
    result = subprocess.run([sys.executable, SCRIPT, '--runs', sweep, '--out-dir', str(tmp_path / 'out')],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, universal_newlines=True,
                            env=dict(os.environ, PYTHONPATH=REPO))
    assert result.returncode == 2
    assert '%s: line 6: 17 fields, the header has 16' % sweep in result.stderr
    assert not os.path.exists(str(tmp_path / 'out'))


@pytest.mark.parametrize('arguments, message', [
    (['--f-hz', '1113600,2265600'], 'below 10 MHz'),
    (['--f-hz', '1.1e9,fast'], 'not a comma-separated list'),
    (['--s-step', '0.3'], 'not a whole number of 0.3 m/s steps'),
    (['--s-min', '0'], 'need 0 < --s-min'),
    (['--model-class', 'no_such_module:Model'], "model spec 'no_such_module:Model'"),
    (['--rd-model-class', 'pecc_ros1.models.mlp:Nope'], 'has no attribute Nope'),
    (['--hidden', '8,x'], '--hidden'),
    (['--epochs', '0'], '--epochs must be at least 1'),
])
def test_bad_arguments_exit_2_before_training(tmp_path, capsys, arguments, message):
    sweep = write_sweep(tmp_path / 'sweep.csv')
    out_dir = str(tmp_path / 'out')
    assert main(['--runs', sweep, '--out-dir', out_dir] + arguments) == 2
    assert message in capsys.readouterr().err
    assert not os.path.exists(out_dir)


def test_a_missing_file_or_one_without_successful_runs_exits_2(tmp_path, capsys):
    assert main(['--runs', str(tmp_path / 'absent.csv'), '--out-dir', str(tmp_path / 'out')]) == 2
    assert 'no such sweep log' in capsys.readouterr().err
    sweep = write_sweep(tmp_path / 'failed.csv', succeeded=False)
    assert main(['--runs', sweep, '--out-dir', str(tmp_path / 'out')]) == 2
    assert 'no succeeded run' in capsys.readouterr().err


def test_a_plugin_model_class_trains_one_target_and_speed_is_optional(tmp_path, capsys):
    pytest.importorskip('torch')
    sweep = write_sweep(tmp_path / 'sweep.csv', avg_speed_mps=float('nan'))
    out_dir = str(tmp_path / 'out')
    spec = 'test_models_plugin:LinearSpeedModel'
    pytest.importorskip('test_models_plugin')
    status = main(['--runs', sweep, '--out-dir', out_dir, '--rd-model-class', spec, '--no-plots',
                   '--s-step', '0.4'] + TINY)
    assert status == 0
    profile = Profile.from_csv(os.path.join(out_dir, 'profile.csv'))
    assert profile.extra == {}  # no average speed measured, no speed model
    assert not os.path.exists(os.path.join(out_dir, 'avg_speed_model.json'))
    assert not any(name.endswith('.png') for name in os.listdir(out_dir))
    rd_model = load_model(spec, os.path.join(out_dir, 'rd_model.json'))
    np.testing.assert_allclose(profile.rd_m, rd_model.predict(*np.meshgrid(profile.f_hz, profile.s_max_mps,
                                                                           indexing='ij')))
    assert 'rd_m: test_models_plugin.LinearSpeedModel' in '\n'.join(profile.comments)
    out = capsys.readouterr().out
    assert 'rd_m' in out and 'validation' in out and 'training took' in out
