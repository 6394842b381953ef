"""Training (torch, Adam + MSE) and the lookup table built from the models."""

import numpy as np
import pytest

from pecc_ros1.testing import synthetic
from pecc_ros1.models.base import ModelError
from pecc_ros1.models.mlp import MlpModel
from pecc_ros1.models.training import (lookup_table, pair_means, plot_model, split_pairs, train_mlp,
                                       training_samples)
from pecc_ros1.profile import Profile

pytest.importorskip('torch')

F_HZ = [1113600e3, 1420800e3, 1728000e3, 2035200e3, 2265600e3]
S_MPS = [0.4, 0.8, 1.2, 1.6, 2.0, 2.4]
FAST = dict(hidden=(32, 32), epochs=600, progress=False)


@pytest.fixture(scope='module')
def runs():
    return synthetic.synthetic_runs(F_HZ, S_MPS, runs_per_pair=3, noise=0.01, seed=4)


@pytest.fixture(scope='module')
def trained(runs):
    return {target: train_mlp(runs, target, seed=1, **FAST) for target in ('power_w', 'rd_m', 'avg_speed_mps')}


@pytest.mark.parametrize('target', ['power_w', 'rd_m', 'avg_speed_mps'])
def test_training_on_a_smooth_surface_reaches_a_low_error_on_unseen_pairs(trained, target):
    model, report = trained[target]
    assert report['validation']['pairs'] == 6  # 20 % of the 30 pairs, held out
    assert report['validation']['mape_pct'] < 5.0
    assert report['train']['mape_pct'] < 5.0
    # Against the noiseless surface too, everywhere in the profiled range (interpolation included).
    f_grid, s_grid = np.meshgrid(np.linspace(F_HZ[0], F_HZ[-1], 9), np.linspace(0.4, 2.4, 21), indexing='ij')
    truth = getattr(synthetic, target)(f_grid, s_grid)
    assert np.mean(np.abs(model.predict(f_grid, s_grid) - truth) / truth) < 0.05


def test_an_untrained_network_does_not_pass_the_error_bar(runs):
    # The bar above is not loose: one epoch leaves the error far above it.
    _, report = train_mlp(runs, 'rd_m', seed=1, hidden=(32, 32), epochs=1, progress=False)
    assert report['validation']['mape_pct'] > 5.0


def test_the_report_records_what_the_paper_needs_to_reproduce_it(trained, runs):
    model, report = trained['power_w']
    assert report['target'] == 'power_w' and report['seed'] == 1 and report['refit'] is True
    assert report['train']['pairs'] == 30 and report['train']['runs'] == 90
    assert len(report['data_sha256']) == 64 and report['date'].endswith('Z')
    assert report['run_noise_mae'] > 0
    assert model.training['optimiser'] == 'Adam' and model.training['loss'] == 'mse'
    assert model.training['data_sha256'] == report['data_sha256']
    assert model.target == 'power_w' and model.hidden_sizes == [32, 32]


def test_training_is_reproducible_with_a_seed(runs):
    first, _ = train_mlp(runs, 'power_w', seed=7, hidden=(8,), epochs=50, progress=False)
    second, _ = train_mlp(runs, 'power_w', seed=7, hidden=(8,), epochs=50, progress=False)
    other, _ = train_mlp(runs, 'power_w', seed=8, hidden=(8,), epochs=50, progress=False)
    assert np.array_equal(first.layers[0][0], second.layers[0][0])
    assert not np.array_equal(first.layers[0][0], other.layers[0][0])


def test_the_validation_split_is_by_pair():
    train, validation = split_pairs(30, 0.2, seed=3)
    assert len(validation) == 6 and len(train) == 24
    assert not set(train) & set(validation)
    assert sorted(set(train) | set(validation)) == list(range(30))
    assert len(split_pairs(2, 0.2, seed=0)[1]) == 1  # at least one held out
    assert len(split_pairs(1, 0.2, seed=0)[1]) == 0  # but never all
    with pytest.raises(ValueError):
        split_pairs(10, 1.0, seed=0)


def test_failed_runs_and_missing_values_are_left_out():
    runs = synthetic.synthetic_runs([1.2e9, 2.0e9], [0.4, 1.2], runs_per_pair=2, failed_fraction=0.5, seed=2)
    runs[0]['succeeded'] = True
    runs[0]['rd_m'] = float('nan')
    f_hz, _, values = training_samples(runs, 'power_w')
    succeeded = [r for r in runs if r['succeeded']]
    assert len(values) == len(succeeded) < len(runs)
    assert len(training_samples(runs, 'rd_m')[2]) == len(succeeded) - 1
    with pytest.raises(ModelError, match='no succeeded run with a finite rd_m'):
        training_samples([dict(r, rd_m=float('nan')) for r in runs], 'rd_m')


def test_pair_means_average_the_runs_of_each_pair():
    f_hz = np.array([1.0, 1.0, 2.0, 1.0])
    s_mps = np.array([0.4, 0.4, 0.4, 0.8])
    pair_f, pair_s, means, index = pair_means(f_hz, s_mps, np.array([1.0, 3.0, 5.0, 7.0]))
    assert list(zip(pair_f, pair_s, means)) == [(1.0, 0.4, 2.0), (1.0, 0.8, 7.0), (2.0, 0.4, 5.0)]
    assert list(index) == [0, 0, 2, 1]


def test_lookup_table_is_a_valid_profile_with_the_extra_speed_column(trained):
    f_hz = [1113600e3 + 76800e3 * k for k in range(16)]
    s_mps = [round(0.4 + 0.04 * k, 6) for k in range(51)]
    profile = lookup_table(trained['power_w'][0], trained['rd_m'][0], f_hz, s_mps,
                           extra_models=[trained['avg_speed_mps'][0]], comments=['test'])
    assert isinstance(profile, Profile) and profile.pair_count == 816
    assert sorted(profile.extra) == ['avg_speed_mps']
    assert np.all(profile.extra['avg_speed_mps'] <= profile.s_max_mps[None, :])
    reloaded = Profile.from_csv_text(profile.to_csv_text())
    np.testing.assert_allclose(reloaded.power_w, profile.power_w)
    assert reloaded.comments == ['test']
    # The table follows the models: RD grows with s_max and falls with f, as in the paper.
    assert np.all(np.diff(profile.rd_m, axis=1) > 0)
    assert profile.rd_m[0, -1] > profile.rd_m[-1, -1]


class Constant(object):
    def __init__(self, target, value):
        self.target = target
        self.value = value

    def predict(self, f_hz, s_max_mps):
        return np.full(np.broadcast(f_hz, s_max_mps).shape, self.value)


def test_lookup_table_clips_predictions_into_the_physical_range():
    profile = lookup_table(Constant('power_w', -2.0), Constant('rd_m', -0.1), [1e9, 2e9], [0.4, 0.8],
                           extra_models={'avg_speed_mps': Constant('avg_speed_mps', 5.0)})
    assert np.all(profile.power_w > 0)
    assert np.all(profile.rd_m == 0)
    np.testing.assert_allclose(profile.extra['avg_speed_mps'], [[0.4, 0.8], [0.4, 0.8]])


def test_lookup_table_refuses_swapped_or_broken_models():
    with pytest.raises(ModelError, match='predicts rd_m, expected power_w'):
        lookup_table(Constant('rd_m', 1.0), Constant('power_w', 1.0), [1e9], [0.4])
    with pytest.raises(ModelError, match='non-finite'):
        lookup_table(Constant('power_w', float('nan')), Constant('rd_m', 1.0), [1e9], [0.4])


def test_training_prints_a_progress_bar_to_stderr(runs, capsys):
    train_mlp(runs, 'power_w', hidden=(4,), epochs=20, progress=True, val_fraction=0.0)
    err = capsys.readouterr().err
    assert 'power_w (all pairs): 100%' in err and ' 20/20 ' in err and 'loss ' in err


def test_plot_writes_a_png(trained, runs, tmp_path):
    model, report = trained['rd_m']
    path = tmp_path / 'rd_m.png'
    titles = plot_model(str(path), model, runs, report)
    assert path.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
    assert len(titles) == 4
    assert any('surface' in title for title in titles) and any('per profiled pair' in title for title in titles)


def test_mlp_fit_is_the_plugin_entry_point(runs):
    f_hz, s_mps, values = training_samples(runs, 'rd_m')
    model = MlpModel.fit(f_hz, s_mps, values, 'rd_m', seed=0, hidden=(8,), epochs=10)
    assert isinstance(model, MlpModel) and model.target == 'rd_m' and model.output_transform == 'log'
    with pytest.raises(ModelError, match='log needs positive values'):
        MlpModel.fit(f_hz, s_mps, values - 10.0, 'rd_m', output_transform='log', epochs=1)
