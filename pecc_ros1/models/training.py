"""Training of the pair models from a profiling sweep (the lookup table is built in pecc_ros1.models.table).

As the paper: one model per quantity (total power [W], reaction distance [m]; here also the average
speed [m/s] for the evaluation's oracle), each trained with Adam on the mean squared error. The
validation split is by pair: the validation pairs are unseen in training, so its errors say how well
the table interpolates between profiled pairs. Errors are measured against each pair's mean over its runs
(the value the table stands for); run_noise_mae, the runs' spread around their pair mean, is the floor no
model can beat. By default the returned model is refitted on all pairs after validation.

The default model fits itself (MlpModel.fit, torch in pecc_ros1.models.mlp_torch); matplotlib (Agg) is
imported inside plotting: importing this module stays cheap and torch-free.
"""
import datetime
import hashlib
import logging
import math
import time
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np

from pecc_ros1.models.base import ModelError, check_model, predict_checked
from pecc_ros1.models.mlp import DEFAULT_ACTIVATION, DEFAULT_EPOCHS, DEFAULT_HIDDEN, DEFAULT_LR, MlpModel
# lookup_table is re-exported: its home is table, one implementation for train_models, models_table and the node.
from pecc_ros1.models.table import UNITS, lookup_table  # noqa: F401

LOGGER = logging.getLogger(__name__)

Samples = Tuple[np.ndarray, np.ndarray, np.ndarray]


# ---------------------------------------------------------------------- data
def training_samples(runs, target):
    # type: (Sequence[Dict[str, Any]], str) -> Samples
    """(f_hz, s_max_mps, values) of the succeeded runs with a finite target; ModelError if none."""
    rows = [r for r in runs if r.get('succeeded', True) and _finite(r.get(target))]
    if not rows:
        raise ModelError('no succeeded run with a finite %s to train on (%d runs given)' % (target, len(runs)))
    return (np.array([r['f_hz'] for r in rows], dtype=float),
            np.array([r['s_max_mps'] for r in rows], dtype=float),
            np.array([r[target] for r in rows], dtype=float))


def has_target(runs, target):
    # type: (Sequence[Dict[str, Any]], str) -> bool
    return any(r.get('succeeded', True) and _finite(r.get(target)) for r in runs)


def pair_means(f_hz, s_max_mps, values):
    # type: (np.ndarray, np.ndarray, np.ndarray) -> Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]
    """Unique pairs (f, s), each pair's mean value, and for every sample the index of its pair."""
    pairs, index = np.unique(np.stack([f_hz, s_max_mps], axis=1), axis=0, return_inverse=True)
    index = np.asarray(index).ravel()
    means = np.bincount(index, weights=values) / np.bincount(index)
    return pairs[:, 0], pairs[:, 1], means, index


def split_pairs(pair_count, val_fraction, seed):
    # type: (int, float, int) -> Tuple[np.ndarray, np.ndarray]
    """Indices of training and validation pairs (at least one of each when there are two pairs or more)."""
    if not 0.0 <= val_fraction < 1.0:
        raise ValueError('val_fraction must be in [0, 1), got %r' % val_fraction)
    order = np.random.RandomState(seed).permutation(pair_count)
    val_count = int(round(val_fraction * pair_count))
    if val_fraction > 0 and pair_count >= 2:
        val_count = min(max(val_count, 1), pair_count - 1)
    else:
        val_count = 0
    return np.sort(order[val_count:]), np.sort(order[:val_count])


def data_sha256(f_hz, s_max_mps, values):
    # type: (np.ndarray, np.ndarray, np.ndarray) -> str
    """A hash of the training data, independent of the runs' order."""
    lines = sorted('%r,%r,%r' % (float(f), float(s), float(v)) for f, s, v in zip(f_hz, s_max_mps, values))
    return hashlib.sha256('\n'.join(lines).encode('ascii')).hexdigest()


# ---------------------------------------------------------------------- metrics
def error_metrics(model, pair_f_hz, pair_s_max_mps, pair_values, run_count):
    # type: (Any, np.ndarray, np.ndarray, np.ndarray, int) -> Dict[str, Any]
    """MAE, MAPE [%] and max error of model against the pairs' mean values."""
    predicted = predict_checked(model, pair_f_hz, pair_s_max_mps)
    errors = np.abs(predicted - pair_values)
    nonzero = np.abs(pair_values) > 1e-12
    mape = 100.0 * float(np.mean(errors[nonzero] / np.abs(pair_values[nonzero]))) if np.any(nonzero) else float('nan')
    return {'mae': float(np.mean(errors)), 'mape_pct': mape, 'max_abs_error': float(np.max(errors)),
            'pairs': int(pair_values.size), 'runs': int(run_count)}


# ---------------------------------------------------------------------- training
def train_model(model_class, runs, target, seed=0, val_fraction=0.2, progress=True, refit=True, **options):
    # type: (Any, Sequence[Dict[str, Any]], str, int, float, bool, bool, Any) -> Tuple[Any, Dict[str, Any]]
    """Train model_class.fit() on runs' target with a held-out split by pair; returns (model, report).

    report: target, train and validation metrics (dicts of mae, mape_pct, max_abs_error, pairs, runs;
    validation is None with fewer than two pairs), run_noise_mae, seed, refit, data_sha256, date,
    train_seconds, model (the class name).
    """
    f_hz, s_max_mps, values = training_samples(runs, target)
    pair_f, pair_s, means, pair_of_sample = pair_means(f_hz, s_max_mps, values)
    train_pairs, val_pairs = split_pairs(means.size, val_fraction, seed)
    started = time.time()

    def fit(pair_indices, label):
        chosen = np.isin(pair_of_sample, pair_indices)
        fit_options = dict(options)
        if progress and issubclass(model_class, MlpModel):  # a plugin's fit() need not know this option
            fit_options['progress_label'] = '%s (%s)' % (target, label)
        model = model_class.fit(f_hz[chosen], s_max_mps[chosen], values[chosen], target,
                                seed=seed, progress=progress, **fit_options)
        check_model(model, where='%s.fit()' % model_class.__name__, expected_target=target)
        return model, int(np.sum(chosen))

    validation = None
    model, train_runs = fit(train_pairs, 'held-out split' if val_pairs.size else 'all pairs')
    if val_pairs.size:
        val_runs = int(np.sum(np.isin(pair_of_sample, val_pairs)))
        validation = error_metrics(model, pair_f[val_pairs], pair_s[val_pairs], means[val_pairs], val_runs)
        if refit:
            train_pairs = np.arange(means.size)
            model, train_runs = fit(train_pairs, 'refit on all pairs')
    report = {
        'target': target,
        'model': '%s.%s' % (model_class.__module__, model_class.__name__),
        'train': error_metrics(model, pair_f[train_pairs], pair_s[train_pairs], means[train_pairs], train_runs),
        'validation': validation,
        'run_noise_mae': float(np.mean(np.abs(values - means[pair_of_sample]))),
        'refit': bool(refit and val_pairs.size),
        'seed': int(seed),
        'val_fraction': float(val_fraction),
        'data_sha256': data_sha256(f_hz, s_max_mps, values),
        'date': _utc_now(),
        'train_seconds': round(time.time() - started, 3),
        'f_hz_range': [float(np.min(f_hz)), float(np.max(f_hz))],
        's_max_mps_range': [float(np.min(s_max_mps)), float(np.max(s_max_mps))],
    }
    if isinstance(getattr(model, 'training', None), dict):
        model.training.update(report)
    return model, report


def train_mlp(runs, target, hidden=DEFAULT_HIDDEN, epochs=DEFAULT_EPOCHS, lr=DEFAULT_LR, seed=0,
              val_fraction=0.2, progress=True, refit=True, activation=DEFAULT_ACTIVATION):
    # type: (Sequence[Dict[str, Any]], str, Sequence[int], int, float, int, float, bool, bool, str) -> Tuple[MlpModel, Dict[str, Any]]
    """The default model (MlpModel) trained on runs' target; see train_model for the report."""
    return train_model(MlpModel, runs, target, seed=seed, val_fraction=val_fraction, progress=progress,
                       refit=refit, hidden=tuple(hidden), epochs=epochs, lr=lr, activation=activation)


# ---------------------------------------------------------------------- plots
def plot_model(path, model, runs, report=None, max_curves=6):
    # type: (str, Any, Sequence[Dict[str, Any]], Optional[Dict[str, Any]], int) -> List[str]
    """PNG at path, four panels: measured pair means and predicted curves over s_max (a few frequencies);
    predicted vs measured for every pair (report's errors in its title); the predicted surface over
    (f, s_max) with the measured pairs on it in the same colours; the error of every pair over (f, s_max).
    Returns the panels' titles."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    target = model.target
    f_hz, s_max_mps, values = training_samples(runs, target)
    pair_f, pair_s, means, _ = pair_means(f_hz, s_max_mps, values)
    unit = UNITS.get(target, '')
    figure, axes = plt.subplots(2, 2, figsize=(12, 9))
    _plot_curves(axes[0][0], model, pair_f, pair_s, means, unit, max_curves, matplotlib.colormaps['viridis'])
    _plot_parity(axes[0][1], model, pair_f, pair_s, means, unit, report)
    _plot_surface(figure, axes[1][0], model, pair_f, pair_s, means, unit)
    _plot_pair_errors(figure, axes[1][1], model, pair_f, pair_s, means)
    figure.suptitle('%s model (%s)' % (target, type(model).__name__))
    figure.tight_layout()
    figure.savefig(path, dpi=100)
    titles = [axis.get_title() for row in axes for axis in row]
    plt.close(figure)
    return titles


def _plot_curves(axis, model, pair_f, pair_s, means, unit, max_curves, colour_map):
    frequencies = np.unique(pair_f)
    picked = np.linspace(0, frequencies.size - 1, min(max_curves, frequencies.size)).round().astype(int)
    shown = frequencies[np.unique(picked)]
    s_dense = np.linspace(np.min(pair_s), np.max(pair_s), 100)
    for colour, frequency in zip(colour_map(np.linspace(0, 1, shown.size)), shown):
        at = pair_f == frequency
        axis.plot(pair_s[at], means[at], 'o', color=colour)
        axis.plot(s_dense, predict_checked(model, np.full_like(s_dense, frequency), s_dense), '-', color=colour,
                  label='%.2f GHz' % (frequency / 1e9))
    axis.set_xlabel('s_max [m/s]')
    axis.set_ylabel('%s [%s]' % (model.target, unit))
    axis.set_title('measured (dots: pair means) and predicted (lines)')
    axis.legend(fontsize='small')


def _plot_parity(axis, model, pair_f, pair_s, means, unit, report):
    predicted = predict_checked(model, pair_f, pair_s)
    axis.plot(means, predicted, 'o', markersize=4)
    low, high = float(min(np.min(means), np.min(predicted))), float(max(np.max(means), np.max(predicted)))
    axis.plot([low, high], [low, high], 'k--', linewidth=1)
    axis.set_xlabel('measured pair mean [%s]' % unit)
    axis.set_ylabel('predicted [%s]' % unit)
    axis.set_title(_error_title(report))


def _plot_surface(figure, axis, model, pair_f, pair_s, means, unit):
    """Predicted surface (filled contours over the profiled ranges) and the measured pairs on it, coloured
    on the same scale: a pair whose dot stands out from the surface around it is one the model misses."""
    f_dense = np.linspace(np.min(pair_f), np.max(pair_f), 60)
    s_dense = np.linspace(np.min(pair_s), np.max(pair_s), 60)
    f_grid, s_grid = np.meshgrid(f_dense, s_dense, indexing='ij')
    predicted = predict_checked(model, f_grid.ravel(), s_grid.ravel()).reshape(f_grid.shape)
    low = float(min(np.min(predicted), np.min(means)))
    high = float(max(np.max(predicted), np.max(means)))
    levels = np.linspace(low, high, 21) if high > low else 21
    surface = axis.contourf(s_grid, f_grid / 1e9, predicted, levels=levels, cmap='viridis')
    axis.scatter(pair_s, pair_f / 1e9, c=means, cmap='viridis', vmin=low, vmax=high, edgecolors='k', s=30)
    figure.colorbar(surface, ax=axis, label='%s [%s]' % (model.target, unit))
    axis.set_xlabel('s_max [m/s]')
    axis.set_ylabel('f [GHz]')
    axis.set_title('predicted surface, measured pairs (dots) on it')


def _plot_pair_errors(figure, axis, model, pair_f, pair_s, means):
    predicted = predict_checked(model, pair_f, pair_s)
    with np.errstate(divide='ignore', invalid='ignore'):
        error_pct = np.where(means != 0, 100.0 * (predicted - means) / np.abs(means), np.nan)
    bound = float(np.nanmax(np.abs(error_pct))) if np.any(np.isfinite(error_pct)) else 1.0
    bound = bound if bound > 0 else 1.0
    dots = axis.scatter(pair_s, pair_f / 1e9, c=error_pct, cmap='coolwarm', vmin=-bound, vmax=bound,
                        edgecolors='k', s=60)
    figure.colorbar(dots, ax=axis, label='(predicted - measured) / measured [%]')
    axis.set_xlabel('s_max [m/s]')
    axis.set_ylabel('f [GHz]')
    axis.set_title('error per profiled pair over (f, s_max)')


def _error_title(report):
    # type: (Optional[Dict[str, Any]]) -> str
    if not report:
        return 'all pairs'
    text = 'train MAE %.3g, MAPE %.2f %%' % (report['train']['mae'], report['train']['mape_pct'])
    if report.get('validation'):
        text += '\nvalidation MAE %.3g, MAPE %.2f %%' % (report['validation']['mae'], report['validation']['mape_pct'])
    return text


def _finite(value):
    # type: (Any) -> bool
    try:
        return math.isfinite(float(value))
    except (TypeError, ValueError):
        return False


def _utc_now():
    # type: () -> str
    return datetime.datetime.now(datetime.timezone.utc).strftime('%Y-%m-%dT%H:%M:%SZ')
