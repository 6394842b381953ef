"""train_models: from a profiling sweep log to the models and the lookup table the node loads.

    rosrun pecc_ros1 train_models --runs SWEEP.csv --out-dir DIR [--f-hz LIST | --f-from-runs]
        [--s-min 0.4 --s-max 2.4 --s-step 0.04] [--epochs N] [--seed S] [--model-class module:Class]
        [--no-plots]

Writes DIR/power_model.json, DIR/rd_model.json (and DIR/avg_speed_model.json when the runs have
avg_speed_mps), DIR/training_report.json, DIR/profile.csv (with '#' provenance lines) and one PNG per
target, and prints the error report. Exit status 2 on bad input, with a message naming the problem.

The table is built from the saved files by pecc_ros1.models.table, as models_table and pecc_node build
theirs: what train_models writes is exactly what the saved models give for that grid.
"""
import argparse
import hashlib
import io
import json
import logging
import os
import sys
from typing import Any, Dict, List, Optional, Sequence

from pecc_ros1.hardware import platform
from pecc_ros1.models import table
from pecc_ros1.models.base import DEFAULT_MODEL_SPEC, ModelError, resolve_model_class
from pecc_ros1.profile import ProfileError
from pecc_ros1.sweep_log import SweepLogError, is_rail_column, read_runs

# target -> option naming its class (the files: table.MODEL_FILES)
CLASS_OPTIONS = (('power_w', 'power_model_class'), ('rd_m', 'rd_model_class'),
                 ('avg_speed_mps', 'speed_model_class'))


class UsageError(ValueError):
    """Bad command-line input (exit status 2)."""


def build_parser():
    # type: () -> argparse.ArgumentParser
    from pecc_ros1.models import training
    parser = argparse.ArgumentParser(
        prog='train_models', description='Train the power, reaction-distance (and average-speed) models on a '
        'profiling sweep log and write the F x S lookup table (profile.csv).')
    parser.add_argument('--runs', required=True, help='the sweep log (CSV, see pecc_ros1.sweep_log)')
    parser.add_argument('--out-dir', required=True, help='directory for the models, profile.csv and plots')
    frequencies = parser.add_mutually_exclusive_group()
    frequencies.add_argument('--f-hz', help='the table\'s frequencies F, comma-separated, in Hz '
                             '(e.g. the robot\'s scaling_available_frequencies x 1000)')
    frequencies.add_argument('--f-from-runs', action='store_true',
                             help='F = the frequencies profiled in the runs (the default)')
    add_speed_grid_arguments(parser)
    parser.add_argument('--epochs', type=int, help='training epochs (MLP default %d)' % training.DEFAULT_EPOCHS)
    parser.add_argument('--lr', type=float, help='Adam learning rate (MLP default %g)' % training.DEFAULT_LR)
    parser.add_argument('--hidden', help='hidden layer sizes, e.g. 64,64 (MLP default %s)'
                        % ','.join(str(h) for h in training.DEFAULT_HIDDEN))
    parser.add_argument('--seed', type=int, default=0, help='random seed (default 0)')
    parser.add_argument('--val-fraction', type=float, default=0.2,
                        help='fraction of pairs held out for validation (default 0.2)')
    parser.add_argument('--no-refit', action='store_true',
                        help='keep the model trained without the validation pairs (default: refit on all)')
    parser.add_argument('--model-class', default=DEFAULT_MODEL_SPEC,
                        help='model plugin module:Class for every target (default %s)' % DEFAULT_MODEL_SPEC)
    parser.add_argument('--power-model-class', help='plugin for power_w only (overrides --model-class)')
    parser.add_argument('--rd-model-class', help='plugin for rd_m only (overrides --model-class)')
    parser.add_argument('--speed-model-class', help='plugin for avg_speed_mps only (overrides --model-class)')
    parser.add_argument('--no-plots', action='store_true', help='skip the PNG plots')
    parser.add_argument('--quiet', action='store_true', help='no progress bars')
    return parser


def add_speed_grid_arguments(parser):
    # type: (argparse.ArgumentParser) -> None
    parser.add_argument('--s-min', type=float, default=table.DEFAULT_S_MIN_MPS,
                        help='lowest speed cap of S [m/s] (default %g)' % table.DEFAULT_S_MIN_MPS)
    parser.add_argument('--s-max', type=float, default=table.DEFAULT_S_MAX_MPS,
                        help='highest speed cap of S [m/s] (default %g)' % table.DEFAULT_S_MAX_MPS)
    parser.add_argument('--s-step', type=float, default=table.DEFAULT_S_STEP_MPS,
                        help='speed step of S [m/s] (default %g)' % table.DEFAULT_S_STEP_MPS)


def main(argv=None):
    # type: (Optional[Sequence[str]]) -> int
    logging.basicConfig(level=logging.WARNING, format='%(levelname)s %(name)s: %(message)s')
    logging.getLogger('pecc_ros1').setLevel(logging.INFO)
    args = build_parser().parse_args(argv)
    try:
        report = run(args)
    except (UsageError, table.TableError, SweepLogError, ModelError, ProfileError) as error:
        sys.stderr.write('train_models: error: %s\n' % error)
        return 2
    sys.stdout.write(format_report(report))
    return 0


def run(args):
    # type: (argparse.Namespace) -> Dict[str, Any]
    """Validate everything cheap first (runs, grid, plugins), then train and save the models and the
    report, build the table from the saved files (table.profile_from_models) and plot."""
    from pecc_ros1.models import training
    runs = read_runs(args.runs)
    succeeded = [r for r in runs if r['succeeded']]
    if not succeeded:
        raise UsageError('%s: no succeeded run to train on (%d runs)' % (args.runs, len(runs)))
    f_hz_list = frequencies_for(args, succeeded)
    s_list_mps = table.speed_grid(args.s_min, args.s_max, args.s_step)
    options = training_options(args)
    specs = {target: getattr(args, option) or args.model_class for target, option in CLASS_OPTIONS
             if target in table.REQUIRED_TARGETS or training.has_target(succeeded, target)}
    classes = {target: resolve_model_class(spec, require_fit=True) for target, spec in specs.items()}
    _make_directory(args.out_dir)

    models, reports = {}, {}
    for target, file_name in table.MODEL_FILES:
        if target not in specs:
            continue
        model, report = training.train_model(classes[target], succeeded, target, seed=args.seed,
                                             val_fraction=args.val_fraction, progress=not args.quiet,
                                             refit=not args.no_refit, **options)
        model.save(os.path.join(args.out_dir, file_name))
        models[target], reports[target] = model, report
    profile_path = os.path.join(args.out_dir, table.PROFILE_FILE)
    summary = {'runs_file': os.path.abspath(args.runs), 'runs_sha256': _file_sha256(args.runs), 'runs': len(runs),
               'succeeded': len(succeeded), 'pairs_profiled': len({(r['f_hz'], r['s_max_mps']) for r in succeeded}),
               'profiled_f_hz': sorted({float(r['f_hz']) for r in succeeded}), 'date': reports['power_w']['date'],
               'model_specs': specs, 'out_dir': os.path.abspath(args.out_dir), 'profile': profile_path,
               'pairs_in_table': len(f_hz_list) * len(s_list_mps), 'models': reports,
               'platform': _swept_platform_line(args.runs), 'rails': swept_rails(runs)}
    with io.open(os.path.join(args.out_dir, table.REPORT_FILE), 'w', encoding='utf-8') as stream:
        stream.write(json.dumps(summary, indent=1, sort_keys=True) + u'\n')
    profile = table.profile_from_models(args.out_dir, f_hz_list, s_min_mps=args.s_min, s_max_mps=args.s_max,
                                        s_step_mps=args.s_step, tool='train_models')
    profile.write_csv(profile_path)
    if not args.no_plots:
        for target, model in models.items():
            training.plot_model(os.path.join(args.out_dir, target + '.png'), model, succeeded, reports[target])
    return summary


def frequencies_for(args, runs):
    # type: (argparse.Namespace, List[Dict[str, Any]]) -> List[float]
    if not args.f_hz:
        return sorted({float(r['f_hz']) for r in runs})
    return table.parse_f_hz_list(args.f_hz, '--f-hz')


def training_options(args):
    # type: (argparse.Namespace) -> Dict[str, Any]
    """Only the options given on the command line: a plugin's fit() gets no option it did not ask for."""
    options = {}  # type: Dict[str, Any]
    if args.epochs is not None:
        if args.epochs < 1:
            raise UsageError('--epochs must be at least 1, got %d' % args.epochs)
        options['epochs'] = args.epochs
    if args.lr is not None:
        if not args.lr > 0:
            raise UsageError('--lr must be positive, got %g' % args.lr)
        options['lr'] = args.lr
    if args.hidden:
        try:
            hidden = tuple(int(cell) for cell in args.hidden.split(','))
        except ValueError:
            raise UsageError('--hidden: %r is not a comma-separated list of integers' % args.hidden)
        if not hidden or min(hidden) < 1:
            raise UsageError('--hidden: layer sizes must be positive, got %r' % args.hidden)
        options['hidden'] = hidden
    if not 0.0 <= args.val_fraction < 1.0:
        raise UsageError('--val-fraction must be in [0, 1), got %g' % args.val_fraction)
    return options


def format_report(summary):
    # type: (Dict[str, Any]) -> str
    from pecc_ros1.models.table import UNITS
    out = ['runs: %s (%d runs, %d succeeded)' % (summary['runs_file'], summary['runs'], summary['succeeded']),
           '%-14s %-10s %6s %12s %10s %12s %s' % ('target', 'set', 'pairs', 'MAE', 'MAPE %', 'max error', 'unit')]
    for target, report in sorted(summary['models'].items()):
        for name in ('train', 'validation'):
            metrics = report[name]
            if metrics:
                out.append('%-14s %-10s %6d %12.4g %10.2f %12.4g %s' % (
                    target, name, metrics['pairs'], metrics['mae'], metrics['mape_pct'], metrics['max_abs_error'],
                    UNITS.get(target, '')))
        out.append('%-14s %-10s %6s %12.4g %10s %12s %s  (spread of runs around their pair mean)' % (
            target, 'run noise', '', report['run_noise_mae'], '', '', UNITS.get(target, '')))
    seconds = sum(r['train_seconds'] for r in summary['models'].values())
    out.append('training took %.1f s; table: %d pairs -> %s' % (seconds, summary['pairs_in_table'], summary['profile']))
    return '\n'.join(out) + '\n'


def _make_directory(path):
    # type: (str) -> None
    try:
        if not os.path.isdir(path):
            os.makedirs(path)
    except OSError as error:
        raise UsageError('--out-dir %s: cannot create it: %s' % (path, error))


def swept_rails(runs):
    # type: (List[Dict[str, Any]]) -> List[str]
    """The rails whose sum is the sweep's power_w: the log's power_<RAIL>_w columns (the profile's '#'
    line names them, so pecc_node can check them against the rails it meters)."""
    return sorted(name[len('power_'):-len('_w')] for name in (runs[0] if runs else {}) if is_rail_column(name))


def _swept_platform_line(runs_path):
    # type: (str) -> Optional[str]
    """The power mode and cores the sweep ran in (profile_sweep's sidecar), as the profile's '#' line."""
    state = platform.read_sidecar(platform.sidecar_path(runs_path))
    return None if state is None else state.provenance_line()


def _file_sha256(path):
    # type: (str) -> str
    digest = hashlib.sha256()
    with io.open(path, 'rb') as stream:
        for block in iter(lambda: stream.read(1 << 16), b''):
            digest.update(block)
    return digest.hexdigest()
