"""The two command lines of profiling: profile_sweep (the sim backend's main; the ros backend's is
pecc_ros1.ros.tools.sweep_backend.main, on the same parser and run_cli) and make_reference_profile.

    rosrun pecc_ros1 profile_sweep --out SWEEP.csv [--route NAME] [--f-hz LIST] [--s-max-list LIST]
        [--runs 5] [--order run|pair] [--backend sim|ros] [--dry-run] [--quiet] [backend options]
    rosrun pecc_ros1 make_reference_profile --out PROFILE.csv [--work-dir DIR] [--runs 5] [--seed 0]

The grid: pecc_ros1.profiling.grid; the loop and the backend interface: pecc_ros1.profiling.sweep.
"""
import argparse
import logging
import math
import os
import sys
import time
from typing import Any, Callable, List, Optional, Sequence, Tuple

from pecc_ros1.hardware import platform
from pecc_ros1.pair_grid import F_WINDOW_HZ
from pecc_ros1.profile import Profile
from pecc_ros1.profiling.grid import (DEFAULT_RUNS, DEFAULT_S_MAX_LIST_MPS, ORDERS, check_against_available,
                                      frequencies_in_window, parse_frequencies, parse_speeds, sweep_plan)
from pecc_ros1.profiling.sim_backend import DEFAULT_SIM_ROUTE, SimSweepBackend
from pecc_ros1.profiling.sweep import BackendError, SweepError, run_sweep
from pecc_ros1.sweep_log import SweepLog, SweepLogError, run_key


def requested_backend(argv):
    # type: (Sequence[str]) -> str
    """The --backend in argv (default sim), for the script to pick the module without parsing it all."""
    parser = argparse.ArgumentParser(add_help=False)
    parser.add_argument('--backend', default='sim')
    return parser.parse_known_args(list(argv))[0].backend


def build_parser(add_backend_arguments=None):
    # type: (Optional[Callable[[argparse.ArgumentParser], None]]) -> argparse.ArgumentParser
    parser = argparse.ArgumentParser(
        prog='profile_sweep', description='Profile the robot over (f, s_max) pairs: drive a route N times at '
        'each pair and log power, latency, speed, energy and reaction distance per run (resumable CSV).',
        epilog='The ros backend\'s options (goals file, rails, actuators, topics): profile_sweep --backend ros --help.')
    parser.add_argument('--out', required=True, help='the sweep log (CSV); an existing one is resumed')
    parser.add_argument('--backend', choices=('sim', 'ros'), default='sim',
                        help='sim: the simulated AGR in process (default); ros: a robot through move_base')
    parser.add_argument('--route', help='route name recorded in the log (sim: one of pecc_ros1.sim.routes, '
                        'default %s; ros: default the goals file\'s name)' % DEFAULT_SIM_ROUTE)
    parser.add_argument('--f-hz', help='frequencies [Hz], comma-separated (default: the available ones in '
                        '%.2f..%.2f GHz)' % (F_WINDOW_HZ[0] / 1e9, F_WINDOW_HZ[1] / 1e9))
    parser.add_argument('--s-max-list', help='speed caps [m/s]: 0.4,0.8,1.2 or START:STOP:STEP '
                        '(default 0.4:2.4:0.4)')
    parser.add_argument('--runs', type=int, default=DEFAULT_RUNS, help='runs per pair (default %d)' % DEFAULT_RUNS)
    parser.add_argument('--order', choices=ORDERS, default='run',
                        help='run: every pair once, then again (default); pair: all runs of a pair in a row')
    parser.add_argument('--dry-run', action='store_true', help='print the grid and what is left, drive nothing')
    parser.add_argument('--quiet', action='store_true', help='no progress bar')
    if add_backend_arguments is not None:
        add_backend_arguments(parser)
    return parser


def add_sim_arguments(parser):
    # type: (argparse.ArgumentParser) -> None
    group = parser.add_argument_group('sim backend')
    group.add_argument('--seed', type=int, default=0, help='base seed; each run\'s seed derives from it, the pair '
                       'and the run index (default 0)')


def grid_for(args, backend):
    # type: (argparse.Namespace, Any) -> Tuple[List[float], List[float]]
    available = backend.available_frequencies_hz() if hasattr(backend, 'available_frequencies_hz') else None
    if args.f_hz:
        f_hz_list = check_against_available(parse_frequencies(args.f_hz), available)
    elif available:
        f_hz_list = frequencies_in_window(available)
    else:
        raise SweepError('the backend cannot list its frequencies (no scaling_available_frequencies): give --f-hz')
    s_list = parse_speeds(args.s_max_list) if args.s_max_list else list(DEFAULT_S_MAX_LIST_MPS)
    return f_hz_list, s_list


def run_cli(args, backend, stream=None):
    # type: (argparse.Namespace, Any, Any) -> int
    """The sweep for parsed args on backend (closed at the end); exit status 0, or 2 on bad input."""
    stream = stream if stream is not None else sys.stderr
    try:
        f_hz_list, s_list = grid_for(args, backend)
        plan = sweep_plan(f_hz_list, s_list, args.runs, args.order)
        log = SweepLog(args.out)
        if args.dry_run:
            return _dry_run(args, log, plan, f_hz_list, s_list, stream)
        _record_platform(args, stream)
        stream.write('profile_sweep: %d frequencies (%.4g..%.4g GHz) x %d speed caps (%g..%g m/s) x %d runs '
                     '= %d runs -> %s\n' % (len(f_hz_list), f_hz_list[0] / 1e9, f_hz_list[-1] / 1e9, len(s_list),
                                            s_list[0], s_list[-1], args.runs, len(plan), args.out))
        result = run_sweep(backend, log, plan, progress=not args.quiet, stream=stream)
    except (SweepError, SweepLogError) as error:
        stream.write('profile_sweep: error: %s\n' % error)
        return 2
    except BackendError as error:
        stream.write('\nprofile_sweep: error: %s\nthe finished runs are in %s: run the same command to go on\n'
                     % (error, args.out))
        return 1
    except KeyboardInterrupt:
        stream.write('\nprofile_sweep: interrupted; the finished runs are in %s: run the same command to go on\n'
                     % args.out)
        return 130
    finally:
        backend.close()
    stream.write('profile_sweep: %d runs recorded now (%d failed), %d were already done, %s; log %s\n'
                 % (result.recorded, result.failed, result.already_done, format_seconds(result.elapsed_s), args.out))
    return 0


def _record_platform(args, stream):
    # type: (argparse.Namespace, Any) -> None
    """On the robot (ros backend): record the power mode and the cores online beside the log (the
    profile's provenance, compared by pecc_node at start); resuming a sweep started in another mode or
    with other cores is refused, since its runs would mix them."""
    if getattr(args, 'backend', 'sim') != 'ros':
        return
    now = platform.read_platform_state(args.cpufreq_root)
    path = platform.sidecar_path(args.out)
    before = platform.read_sidecar(path)
    if before is not None and platform.compare(before, now):
        raise SweepError('%s was started with %s; now: %s (put the robot back, or sweep into a new log)'
                         % (args.out, before.provenance_line(), '; '.join(platform.compare(before, now))))
    for warning in platform.stock_warnings(now):
        stream.write('profile_sweep: warning: %s\n' % warning)
    platform.write_sidecar(path, now)
    stream.write('profile_sweep: %s (recorded in %s)\n' % (now.provenance_line(), path))


def _dry_run(args, log, plan, f_hz_list, s_list, stream):
    done = log.completed_keys()
    left = sum(1 for point in plan if run_key(*point) not in done)
    stream.write('F [Hz]: %s\nS [m/s]: %s\nruns per pair: %d, order %s: %d runs, %d already in %s, %d to drive\n'
                 % (','.join('%.0f' % f for f in f_hz_list), ','.join('%g' % s for s in s_list), args.runs,
                    args.order, len(plan), len(plan) - left, args.out, left))
    return 0


def main(argv=None):
    # type: (Optional[Sequence[str]]) -> int
    """profile_sweep with the sim backend (the ros backend's main is pecc_ros1.ros.tools.sweep_backend.main)."""
    logging.basicConfig(level=logging.WARNING, format='%(levelname)s %(name)s: %(message)s')
    logging.getLogger('pecc_ros1').setLevel(logging.INFO)
    args = build_parser(add_sim_arguments).parse_args(argv)
    if args.backend != 'sim':
        sys.stderr.write('profile_sweep: error: --backend %s runs through scripts/profile_sweep '
                         '(pecc_ros1.ros.tools.sweep_backend.main)\n' % args.backend)
        return 2
    try:
        backend = SimSweepBackend(args.route or DEFAULT_SIM_ROUTE, base_seed=args.seed)
    except SweepError as error:
        sys.stderr.write('profile_sweep: error: %s\n' % error)
        return 2
    return run_cli(args, backend)


# ---------------------------------------------------------------------- make_reference_profile
def build_reference_parser():
    # type: () -> argparse.ArgumentParser
    parser = argparse.ArgumentParser(
        prog='make_reference_profile', description='Profile the simulated AGR over the paper\'s grid (16 Xavier '
        'frequencies 1113600-2265600 kHz x s_max 0.4..2.4 m/s step 0.4, 5 runs) with the sim backend, train the '
        'models (train_models) and write the lookup table over 16 x 51 pairs (speed step 0.04 m/s).')
    parser.add_argument('--out', required=True,
                        help='the profile CSV to write (e.g. config/profiles/xavier_reference.csv)')
    parser.add_argument('--work-dir', help='sweep log, models, plots and report (default OUT.work/); a sweep '
                        'log already there is resumed')
    parser.add_argument('--route', default=DEFAULT_SIM_ROUTE, help='sim route (default %s)' % DEFAULT_SIM_ROUTE)
    parser.add_argument('--runs', type=int, default=DEFAULT_RUNS, help='runs per pair (default %d)' % DEFAULT_RUNS)
    parser.add_argument('--seed', type=int, default=0, help='sweep and training seed (default 0)')
    parser.add_argument('--s-step', type=float, default=0.04, help='speed step of the table (default 0.04 m/s)')
    parser.add_argument('--epochs', type=int, help='training epochs (default: train_models\' own)')
    parser.add_argument('--no-plots', action='store_true', help='skip the PNG plots of the models')
    parser.add_argument('--quiet', action='store_true', help='no progress bars')
    return parser


REFERENCE_LABEL = (
    'Jetson AGX Xavier reference profile, derived from the figures the PECC paper publishes: made by profiling',
    'the simulated AGR (pecc_ros1.sim, calibrated to those figures: test/unit/test_sim_calibration.py) over the',
    "paper's grid and training the default models. Regenerate: rosrun pecc_ros1 make_reference_profile --out FILE",
)


def make_reference_profile_main(argv=None):
    # type: (Optional[Sequence[str]]) -> int
    """profile_sweep --backend sim over the paper's grid, then train_models, then copy its profile.csv to
    --out: the documented way the shipped reference profile is made."""
    from pecc_ros1.models import cli as train_cli
    args = build_reference_parser().parse_args(argv)
    work_dir = args.work_dir or (os.path.splitext(args.out)[0] + '.work')
    if not os.path.isdir(work_dir):
        os.makedirs(work_dir)
    sweep_path = os.path.join(work_dir, 'sweep.csv')
    models_dir = os.path.join(work_dir, 'models')
    started = time.monotonic()
    sweep_argv = ['--out', sweep_path, '--route', args.route, '--runs', str(args.runs), '--seed', str(args.seed)]
    status = main(sweep_argv + (['--quiet'] if args.quiet else []))
    if status != 0:
        return status
    swept = time.monotonic()
    train_argv = ['--runs', sweep_path, '--out-dir', models_dir, '--f-from-runs', '--s-min', '0.4', '--s-max', '2.4',
                  '--s-step', repr(args.s_step), '--seed', str(args.seed)]
    train_argv += ['--epochs', str(args.epochs)] if args.epochs else []
    train_argv += [flag for flag, given in (('--quiet', args.quiet), ('--no-plots', args.no_plots)) if given]
    status = train_cli.main(train_argv)
    if status != 0:
        return status
    out_dir = os.path.dirname(os.path.abspath(args.out))
    if not os.path.isdir(out_dir):
        os.makedirs(out_dir)
    profile = Profile.from_csv(os.path.join(models_dir, 'profile.csv'))
    profile.comments = list(REFERENCE_LABEL) + profile.comments
    profile.write_csv(args.out)
    done = time.monotonic()
    sys.stderr.write('make_reference_profile: %s written (sweep %s, training %s, total %s; sweep log, models, '
                     'plots and report in %s)\n' % (args.out, format_seconds(swept - started),
                                                     format_seconds(done - swept), format_seconds(done - started),
                                                     work_dir))
    return 0


def format_seconds(value):
    # type: (float) -> str
    """'?' for an unknown time, '42s' under two minutes, '12m05s' under two hours, else '3h07m'."""
    if not math.isfinite(value):
        return '?'
    seconds = int(round(max(value, 0.0)))
    if seconds < 120:
        return '%ds' % seconds
    if seconds < 7200:
        return '%dm%02ds' % (seconds // 60, seconds % 60)
    return '%dh%02dm' % (seconds // 3600, (seconds % 3600) // 60)
