"""pecc_evaluate: run the paper's simulation grid in process and write summary.json, runs.csv, report.md
and the plots into --out (see --help). No ROS master is needed.

With --through-ros N, N of the grid's setups are also run end to end through ROS (sim_agr + pecc_node
under a master and roslaunch of their own, pecc_ros1.ros.tools.ros_eval) and compared with their in-process
twins (ros_compare.compare_runs); the comparison goes into summary.json and report.md, the ROS runs into
ros_runs.csv. That needs the catkin workspace sourced (devel/setup.bash) and is the only part that
imports ROS: ros_eval is loaded only when the flag is given.

--sim-param NAME=VALUE and --worlds FILE drive the grid in simulated robots other than the profiled one
(pecc_ros1.evaluation.worlds); --scheduler runs it on a dask.distributed cluster
(pecc_ros1.evaluation.cluster), with results identical to the local run.

Example: rosrun pecc_ros1 pecc_evaluate --out /tmp/eval --routes PT --seeds 3 --jobs 2
"""
import argparse
import collections
import logging
import os
import sys
import tempfile
import time
from typing import Callable, Dict, List, Optional, Sequence

from pecc_ros1.evaluation import grid, metrics
from pecc_ros1.evaluation.cluster import ClusterError, parse_scheduler
from pecc_ros1.evaluation.worlds import WorldError, worlds_from_args, write_outputs
from pecc_ros1.profile import Profile, ProfileError, default_profile_path

LOG = logging.getLogger(__name__)

def _split(values):
    # type: (Sequence[str]) -> List[str]
    """Accept both '--routes PT QU' and '--routes PT,QU'."""
    return [part for value in values for part in value.split(',') if part]


def _floats(values, flag):
    # type: (Sequence[str], str) -> List[float]
    try:
        return [float(value) for value in _split(values)]
    except ValueError as error:
        raise argparse.ArgumentTypeError('%s: %s' % (flag, error))


def build_parser():
    # type: () -> argparse.ArgumentParser
    parser = argparse.ArgumentParser(
        prog='pecc_evaluate', description=__doc__.split('\n\n')[0],
        formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument('--out', required=True, help='output directory (created if missing)')
    parser.add_argument('--routes', nargs='+', default=list(grid.DEFAULT_ROUTES), help='simulated routes')
    parser.add_argument('--rd-des', nargs='+', default=[str(v) for v in grid.DEFAULT_RD_DES_M],
                        help='desired reaction distances RD_des [m]')
    parser.add_argument('--budget-factors', nargs='+', default=[str(v) for v in metrics.DEFAULT_BUDGET_FACTORS],
                        help="budgets as factors of EE's mean energy per route and RD_des (three: low medium high)")
    parser.add_argument('--seeds', type=int, default=grid.DEFAULT_SEEDS, help='seeds per setup')
    parser.add_argument('--seed-offset', type=int, default=0, help='first seed')
    parser.add_argument('--controllers', nargs='+', default=list(grid.CONTROLLER_MODES),
                        help='controllers (EE always runs: budgets and RTT need it): %s'
                        % ', '.join(grid.CONTROLLER_MODES))
    parser.add_argument('--delta', type=float, default=grid.DEFAULT_DELTA_S,
                        help='decision period of PECC-delta and PECC-cal [s]')
    parser.add_argument('--jobs', type=int, default=grid.default_jobs(), help='worker processes')
    parser.add_argument('--profile', default=default_profile_path(), help='profile CSV (f_hz,s_max,power_w,rd_m[,...])')
    parser.add_argument('--rail-rate-hz', type=float, default=grid.DEFAULT_RAIL_RATE_HZ,
                        help='rate at which rail readings reach the controller [Hz]')
    parser.add_argument('--control-rate-hz', type=float, default=grid.DEFAULT_CONTROL_RATE_HZ,
                        help="controller tick rate [Hz] (pecc_node's ~control_rate_hz)")
    parser.add_argument('--carry', action='store_true',
                        help='also run each (route, seed) cell as a later task: after a warm-up PECC-cal task on it, '
                        'from the power ratio pecc_node would carry (rows "PECC-cal later")')
    parser.add_argument('--through-ros', type=int, default=0, metavar='N',
                        help='also run N setups end to end through ROS (sim_agr + pecc_node; needs the sourced '
                        'catkin workspace) and report how far they differ from their in-process twins')
    parser.add_argument('--ros-speedup', type=float, default=None,
                        help="sim time speed-up of the ROS runs (default: ros_eval's)")
    parser.add_argument('--sim-param', action='append', default=[], metavar='NAME=VALUE',
                        help='set a SimParams field of the simulated robot (repeatable; applies on top of every '
                        'world); the profile stays the nominal robot\'s')
    parser.add_argument('--worlds', metavar='FILE', help='YAML of named SimParams sets (config/worlds/*.yaml): '
                        'the grid runs in each, the report has a section per world')
    parser.add_argument('--scheduler', metavar='ADDRESS',
                        help='run the grid on a dask.distributed scheduler (tcp://host:8786), or local:N for a '
                        'LocalCluster of N workers here; default: --jobs local worker processes')
    parser.add_argument('--no-plots', action='store_true', help='skip the PNG plots')
    parser.add_argument('--quiet', action='store_true', help='no progress bars')
    return parser


def spec_from_args(args):
    # type: (argparse.Namespace) -> grid.GridSpec
    return grid.GridSpec(routes=_split(args.routes), rd_des_m=_floats(args.rd_des, '--rd-des'),
                         budget_factors=_floats(args.budget_factors, '--budget-factors'), seeds=args.seeds,
                         seed_offset=args.seed_offset, controllers=_split(args.controllers), delta_s=args.delta,
                         rail_rate_hz=args.rail_rate_hz, control_rate_hz=args.control_rate_hz, carry=args.carry)


def parse(argv=None):
    # type: (Optional[Sequence[str]]) -> tuple
    """(args, spec); bad flags exit with argparse's usage message."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        spec = spec_from_args(args)
    except (ValueError, argparse.ArgumentTypeError) as error:
        parser.error(str(error))
    if args.jobs < 1:
        parser.error('--jobs: at least 1')
    if args.through_ros < 0:
        parser.error('--through-ros: 0 (off) or more setups')
    if args.through_ros and args.carry:
        parser.error('--through-ros drives first tasks only: not with --carry')
    if args.ros_speedup is not None and not args.ros_speedup > 0.0:
        parser.error('--ros-speedup: a positive factor')
    try:
        args.world_list = worlds_from_args(args.worlds, args.sim_param)
    except WorldError as error:
        parser.error(str(error))
    if args.scheduler is not None:
        try:
            parse_scheduler(args.scheduler)
        except ValueError as error:
            parser.error(str(error))
    if args.through_ros and any(world.overrides for world in args.world_list):
        parser.error('--through-ros drives the nominal sim_agr: not with --sim-param or changed --worlds')
    return args, spec


def load_compare_through_ros():
    # type: () -> Callable
    """pecc_ros1.ros.tools.ros_eval.compare_through_ros, imported only now (it needs rospy and the workspace)."""
    from pecc_ros1.ros.tools.ros_eval import compare_through_ros
    return compare_through_ros


def ros_first_rows(rows):
    # type: (Sequence[Dict]) -> List[Dict]
    """The rows with PECC-cal's first and EE's (the baseline, always in the grid) last: ros_eval picks its
    setups round robin over the controllers in their order of appearance, so a small N covers PECC-cal (the
    controller the comparison matters most for), or the grid's other PECC controller before EE."""
    def rank(row):
        # type: (Dict) -> int
        return 0 if row['mode'] == 'pecc_cal' else 2 if row['mode'] == 'ee' else 1
    return sorted(rows, key=rank)   # stable: each controller's rows keep their order


def run_through_ros(args, spec, result, compare_function=None):
    # type: (argparse.Namespace, grid.GridSpec, grid.GridResult, Optional[Callable]) -> Dict
    """args.through_ros setups of result through ROS, compared with their twins: the document stored
    in summary.json (comparison, ros_rows, or error). Never raises: the in-process results are kept."""
    document = {'setups': args.through_ros}  # type: Dict[str, object]
    try:
        compare = compare_function or load_compare_through_ros()
    except ImportError as error:
        document['error'] = ('cannot import the ROS side (%s): source the catkin workspace '
                             '(devel/setup.bash) first' % error)
        return document
    options = {'delta_s': spec.delta_s, 'omega': spec.omega,
               'work_dir': os.path.join(os.path.abspath(args.out), 'ros_graph')}
    if args.ros_speedup is not None:
        options['speedup'] = args.ros_speedup
    started = time.time()
    try:
        comparison, ros_rows = compare(ros_first_rows(result.rows), args.through_ros, args.profile, **options)
    except Exception as error:  # a ROS graph that failed to start or a task that broke: keep the grid
        LOG.exception('runs through ROS failed')
        document['error'] = '%s: %s' % (type(error).__name__, error)
        return document
    document.update(comparison=comparison, ros_rows=list(ros_rows), wall_time_s=time.time() - started)
    return document


def prepare_out_dir(out_dir):
    # type: (str) -> str
    """Create out_dir and check that a file can be written there, before the grid runs (it takes
    minutes); what is wrong with it, or ''."""
    if os.path.exists(out_dir) and not os.path.isdir(out_dir):
        return '%s: --out: exists and is not a directory' % out_dir
    try:
        if not os.path.isdir(out_dir):
            os.makedirs(out_dir)
        descriptor, probe = tempfile.mkstemp(prefix='.pecc_evaluate_probe_', dir=out_dir)
        os.close(descriptor)
        os.remove(probe)
    except (IOError, OSError) as error:
        return '%s: --out: cannot write the outputs there: %s' % (out_dir, error.strerror or error)
    return ''


def main(argv=None, backend=None, compare_function=None):
    # type: (Optional[Sequence[str]], Optional[object], Optional[Callable]) -> int
    """compare_function: stands in for ros_eval.compare_through_ros (tests). Ctrl-C while the grid runs
    stops the workers and writes the runs that finished, marked partial: exit 130."""
    try:
        return _main(argv, backend, compare_function)
    except KeyboardInterrupt:
        sys.stderr.write('\npecc_evaluate: interrupted\n')
        return 130


def _main(argv, backend, compare_function):
    # type: (Optional[Sequence[str]], Optional[object], Optional[Callable]) -> int
    logging.basicConfig(level=logging.WARNING, format='%(levelname)s %(name)s: %(message)s')
    args, spec = parse(argv)
    try:
        profile = Profile.from_csv(args.profile)
    except ProfileError as error:
        sys.stderr.write('pecc_evaluate: error: %s\n' % error)
        return 2
    problem = prepare_out_dir(args.out)
    if problem:
        sys.stderr.write('pecc_evaluate: error: %s\n' % problem)
        return 2
    started = time.time()
    try:
        results = grid.run_worlds(spec, profile, _backends(args.world_list, backend), jobs=args.jobs,
                                  progress=not args.quiet, scheduler=args.scheduler)
    except (ValueError, ClusterError) as error:
        sys.stderr.write('pecc_evaluate: error: %s\n' % error)
        return 2
    result = next(iter(results.values()))
    partial = any(getattr(world_result, 'partial', False) for world_result in results.values())
    through_ros = None
    if args.through_ros and not partial:
        through_ros = run_through_ros(args, spec, result, compare_function)
    paths = write_outputs(results, args.out, plots=not args.no_plots, through_ros=through_ros)
    sys.stdout.write('pecc_evaluate: %d runs in %.1f s (grid %.1f s) on %s; wrote %s\n' % (
        sum(len(r.rows) for r in results.values()), time.time() - started,
        sum(r.wall_time_s for r in results.values()),
        args.scheduler or '%d job(s)' % args.jobs, ', '.join(paths)))
    for name, world_result in results.items():
        if len(results) > 1:
            sys.stdout.write('  world %s\n' % name)
        for label, summary in world_result.summary.items():
            sys.stdout.write('  %-9s RTT %.3f  EBU %.3f  overrun(feasible) %.1f %%  time/oracle %.4f  '
                             'time/dynamic %.4f  (%d runs, %d failed)\n' % (
                                 label, summary['mean_rtt'], summary['mean_ebu'],
                                 100 * summary['overrun_rate_feasible'], summary['mean_time_ratio_oracle'],
                                 summary['mean_time_ratio_dynamic_oracle'], summary['runs'],
                                 summary['runs'] - summary['succeeded']))
    if partial:
        sys.stderr.write('pecc_evaluate: interrupted: the runs that finished are in %s, marked partial\n' % args.out)
        return 130
    return max(report_failed_runs(results), _report_through_ros(through_ros))


def report_failed_runs(results):
    # type: (Dict[str, grid.GridResult]) -> int
    """Say on stderr how many runs of each controller did not reach the goal (their RTT and EBU are in
    the means); 1 when a controller failed every run (its figures mean nothing), else 0."""
    code = 0
    for name, result in results.items():
        where = ' in world %s' % name if len(results) > 1 else ''
        for label, summary in result.summary.items():
            failed = summary['runs'] - summary['succeeded']
            if failed == 0:
                continue
            sys.stderr.write('pecc_evaluate: %s%s: %d of %d runs did not reach the goal; its RTT and EBU '
                             'include them\n' % (label, where, failed, summary['runs']))
            if failed == summary['runs']:
                code = 1
    if code:
        sys.stderr.write('pecc_evaluate: error: a controller reached the goal in no run (a profile in the wrong '
                         'units, an unusable robot?): exit 1\n')
    return code


def _backends(world_list, backend=None):
    """{world: backend}: backend (tests' fakes) stands for the nominal world only."""
    if backend is not None:
        if len(world_list) > 1 or world_list[0].overrides:
            raise ValueError('--worlds and --sim-param need the simulator backend')
        return {world_list[0].name: backend}
    return collections.OrderedDict((world.name, world.backend()) for world in world_list)


def _report_through_ros(through_ros):
    # type: (Optional[Dict]) -> int
    """Print the ROS comparison's gist; exit code 1 when it failed or a ROS run did not succeed."""
    if through_ros is None:
        return 0
    if 'error' in through_ros:
        sys.stderr.write('pecc_evaluate: through ROS: %s\n' % through_ros['error'])
        return 1
    comparison = through_ros['comparison']
    sys.stdout.write('  through ROS: %d run(s) compared with their in-process twins (%.0f s)\n' % (
        comparison['compared'], through_ros['wall_time_s']))
    for field, values in comparison['fields'].items():
        sys.stdout.write('    %-10s mean |rel. diff| %.4f  max %.4f\n' % (
            field, values['mean_abs_rel_diff'], values['max_abs_rel_diff']))
    failed = [row for row in through_ros['ros_rows'] if not row.get('succeeded')]
    if failed:
        sys.stderr.write('pecc_evaluate: through ROS: %d run(s) did not reach the goal\n' % len(failed))
        return 1
    return 0
