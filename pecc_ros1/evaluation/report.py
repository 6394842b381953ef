"""Outputs of a grid: summary.json, runs.csv, report.md (a Table I like the paper's) and Fig. 3-like plots.

report.md states the targets PECC-cal is held to as met or not, with the measured numbers. The plots
put the setups on the x axis the way the paper's Fig. 3 does: routes separated by black lines, within a
route the budgets low -> high separated by red lines, within a budget RD_des increasing; RTT on one
plot, EBU on the other. matplotlib (Agg) is imported only when plots are written.

With pecc_evaluate --through-ros, the comparison of the ROS runs with their in-process twins goes into
summary.json ('through_ros'), report.md ('Through ROS') and the ROS runs into ros_runs.csv.
"""
import collections
import csv
import io
import json
import math
import os
from typing import Dict, List, Optional, Sequence

from pecc_ros1.evaluation import metrics
from pecc_ros1.evaluation.grid import GridResult, controller_label
from pecc_ros1.evaluation.ros_compare import comparison_markdown

SUMMARY_JSON = 'summary.json'
RUNS_CSV = 'runs.csv'
REPORT_MD = 'report.md'
ROS_RUNS_CSV = 'ros_runs.csv'
PLOT_FILES = ('rtt_per_setup.png', 'ebu_per_setup.png', 'fig3_rtt_ebu.png')
CAL_LABEL = 'PECC-cal'
CAL_LATER_LABEL = controller_label('pecc_cal', later=True)  # its later tasks (pecc_evaluate --carry)


def write_outputs(result, out_dir, plots=True, through_ros=None, extra_sections=()):
    # type: (GridResult, str, bool, Optional[Dict], Sequence[str]) -> List[str]
    """Write every output of result (a GridResult) into out_dir; returns the paths written.
    through_ros: cli.run_through_ros()'s document (comparison and ros_rows, or error), if any;
    extra_sections: markdown lines added to report.md before the plots (e.g. worlds.world_markdown)."""
    if not os.path.isdir(out_dir):
        os.makedirs(out_dir)
    paths = [write_summary_json(result, os.path.join(out_dir, SUMMARY_JSON), through_ros),
             write_runs_csv(result.rows, os.path.join(out_dir, RUNS_CSV))]
    if through_ros and through_ros.get('ros_rows'):
        paths.append(write_runs_csv(through_ros['ros_rows'], os.path.join(out_dir, ROS_RUNS_CSV)))
    plot_paths = write_plots(result, out_dir) if plots else []
    paths.append(write_report_md(result, os.path.join(out_dir, REPORT_MD), plot_paths, through_ros, extra_sections))
    return paths + plot_paths


# ------------------------------------------------------------------------------------------------ JSON / CSV
def _json_ready(value):
    """NaN and inf are not JSON: they become null."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return collections.OrderedDict((str(k), _json_ready(v)) for k, v in value.items())
    if isinstance(value, (list, tuple)):
        return [_json_ready(v) for v in value]
    return value


def summary_document(result, through_ros=None):
    # type: (GridResult, Optional[Dict]) -> Dict
    budgets = [collections.OrderedDict([('route', route), ('rd_des_m', rd), ('budget_level', level),
                                        ('budget_j', budget)])
               for (route, rd, level), budget in sorted(result.budgets_j.items())]
    return _json_ready(collections.OrderedDict([
        ('grid', result.spec.as_dict()),
        ('partial', bool(getattr(result, 'partial', False))),
        ('profile', result.profile_source),
        ('wall_time_s', result.wall_time_s),
        ('phase_wall_s', result.phase_wall_s),
        ('overrun_ebu', metrics.OVERRUN_EBU),
        ('budgets', budgets),
        ('controllers', result.summary),
        ('oracle', metrics.oracle_summary(result.rows)),
        ('targets', collections.OrderedDict((label, metrics.target_checks(result.summary.get(label)))
                                            for label in _cal_labels(result))),
    ] + ([('through_ros', through_ros)] if through_ros is not None else [])))


def write_summary_json(result, path, through_ros=None):
    # type: (GridResult, str, Optional[Dict]) -> str
    with io.open(path, 'w', encoding='utf-8') as stream:
        stream.write(json.dumps(summary_document(result, through_ros), indent=2, allow_nan=False) + u'\n')
    return path


def write_runs_csv(rows, path):
    # type: (Sequence[Dict], str) -> str
    with io.open(path, 'w', encoding='utf-8', newline='') as stream:
        if rows:
            writer = csv.DictWriter(stream, fieldnames=list(rows[0].keys()))
            writer.writeheader()
            for row in rows:
                writer.writerow(row)
    return path


# ------------------------------------------------------------------------------------------------ markdown
def _number(value, digits=3):
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return 'n/a'
    return ('%.' + str(digits) + 'f') % value


def _controller_labels(result):
    return list(result.summary.keys())


def partial_markdown(result):
    # type: (GridResult) -> List[str]
    """A warning when the grid was interrupted: the figures cover only the runs that finished."""
    if not getattr(result, 'partial', False):
        return []
    return ['**Partial: the grid was interrupted (Ctrl-C); only the %d runs that finished are here, and the '
            'budgets come from the EE runs that finished.**' % len(result.rows), '']


def summary_markdown(result):
    # type: (GridResult) -> List[str]
    lines = ['| controller | runs | succeeded | mean RTT | mean EBU | mean EBU (feasible) | mean EBU (binding) | '
             'overrun rate (feasible) | feasible runs | mean time / oracle | mean time / dynamic oracle | '
             'started on the fastest pair |',
             '|---|---|---|---|---|---|---|---|---|---|---|---|']
    for label, s in result.summary.items():
        lines.append('| %s | %d | %d | %s | %s | %s | %s | %s | %d | %s | %s | %s |' % (
            label, s['runs'], s['succeeded'], _number(s['mean_rtt']), _number(s['mean_ebu']),
            _number(s['mean_ebu_feasible']), _number(s['mean_ebu_binding']),
            _number(100 * s['overrun_rate_feasible'], 1) + ' %', s['feasible_runs'],
            _number(s['mean_time_ratio_oracle'], 4), _number(s['mean_time_ratio_dynamic_oracle'], 4),
            _number(100 * s['started_fastest_rate'], 1) + ' %'))
    lines += ['', 'Binding runs: feasible, and the fastest RD-feasible pair does not fit the budget. Started on the '
              'fastest pair: share of the runs where it fits whose first pair was it.']
    failed = ['%s %d of %d' % (label, s['runs'] - s['succeeded'], s['runs'])
              for label, s in result.summary.items() if s['succeeded'] < s['runs']]
    if failed:
        lines += ['', '**Runs that did not reach the goal: %s.** The means above include them.' % ', '.join(failed)]
    return lines


def _cal_labels(result):
    # type: (GridResult) -> List[str]
    """PECC-cal's first tasks, and its later tasks when the grid ran them."""
    return [CAL_LABEL] + [label for label in (CAL_LATER_LABEL,) if label in result.summary]


def targets_markdown(result):
    # type: (GridResult) -> List[str]
    if CAL_LABEL not in result.summary:
        return ['PECC-cal was not run: no targets to check.']
    lines = []  # type: List[str]
    for label in _cal_labels(result):
        lines += ['| target (%s) | measured | met |' % label, '|---|---|---|']
        for check in metrics.target_checks(result.summary[label]):
            lines.append('| %s | %s | %s |' % (check['target'], _number(check['measured'], 4),
                                               'yes' if check['met'] else '**no**'))
        lines.append('')
    if CAL_LATER_LABEL in result.summary:
        ratios = [row['power_ratio_prior'] for row in result.rows if row['controller'] == CAL_LATER_LABEL]
        lines += ['%s: each (route, seed) cell driven again as the task after a warm-up PECC-cal task on it, '
                  'from the power ratio pecc_node carries out of that task (%s to %s, mean %s).'
                  % (CAL_LATER_LABEL, _number(min(ratios), 4), _number(max(ratios), 4),
                     _number(metrics.mean(ratios), 4)), '']
    oracle = metrics.oracle_summary(result.rows)
    lines += ['For reference, the hindsight oracle (the fastest constant pair within budget, known after '
              'the fact) on the %d feasible runs: mean RTT %s, mean EBU %s, mean EBU on the %d binding runs %s.'
              % (oracle['feasible_runs'], _number(oracle['mean_rtt']), _number(oracle['mean_ebu']),
                 oracle['binding_runs'], _number(oracle['mean_ebu_binding'], 4)),
              '', 'The dynamic oracle (the fastest split of the driven path over the same pairs within budget, '
              'at most two pairs): mean RTT %s, its time / the constant-pair oracle\'s %s.'
              % (_number(oracle['dynamic_mean_rtt']), _number(oracle['dynamic_time_ratio_oracle'], 4)),
              '', 'EBU ceiling: %s. That is the mean EBU of a controller that drives the fastest RD-feasible '
              'pair wherever it fits the budget (it then spends what that pair spends) and ends exactly on the '
              'budget on every other feasible run. A mean EBU above it is not reachable without driving slower.'
              % _number(oracle['ebu_ceiling'], 4)]
    return lines


def table_one_markdown(result):
    # type: (GridResult) -> List[str]
    """Mean travel times per budget x route (rows) and RD_des (columns), every controller and the oracle."""
    spec = result.spec
    table = metrics.setup_table(result.rows)
    labels = _controller_labels(result)
    lines = ['Mean travel time [s] per setup: %s (oracle) over the seeds; the oracle averages the seeds '
             'whose budget is feasible.' % ' / '.join(labels), '',
             '| budget | route | ' + ' | '.join('RD = %g m' % rd for rd in spec.rd_des_m) + ' |',
             '|---|---|' + '---|' * len(spec.rd_des_m)]
    for level in spec.budget_levels:
        for route in spec.routes:
            cells = []
            for rd in spec.rd_des_m:
                entry = table.get((route, level, rd))
                if entry is None:
                    cells.append('')
                    continue
                times = ' / '.join(_number(entry[label]['duration_s'], 1) for label in labels if label in entry)
                cells.append('%s (%s)' % (times, _number(entry['oracle']['duration_s'], 1)))
            lines.append('| %s | %s | %s |' % (level, route, ' | '.join(cells)))
    return lines


def setups_markdown(result):
    # type: (GridResult) -> List[str]
    """RTT and EBU per setup and controller: the numbers behind the plots."""
    table = metrics.setup_table(result.rows)
    labels = _controller_labels(result)
    header = ' | '.join('%s RTT | %s EBU' % (label, label) for label in labels)
    lines = ['| route | budget | RD_des | %s | overruns on feasible seeds (%s) | feasible seeds |'
             % (header, CAL_LABEL),
             '|---|---|---|' + '---|---|' * len(labels) + '---|---|']
    for (route, level, rd), entry in table.items():
        cells = ' | '.join('%s | %s' % (_number(entry[label]['rtt']), _number(entry[label]['ebu']))
                           for label in labels if label in entry)
        overruns = entry[CAL_LABEL]['overruns'] if CAL_LABEL in entry else 'n/a'
        lines.append('| %s | %s | %g | %s | %s | %d |' % (route, level, rd, cells, overruns, entry['oracle']['runs']))
    return lines


def through_ros_markdown(through_ros):
    # type: (Dict) -> List[str]
    """The comparison of the runs through ROS with their in-process twins, run by run."""
    if 'error' in through_ros:
        return ['%d setup(s) were to run through ROS; that failed: %s' % (through_ros['setups'],
                                                                        through_ros['error'])]
    comparison = through_ros['comparison']
    lines = ['Setups run end to end through ROS (sim_agr + pecc_node, sim time at a speed-up) and compared '
             'with the same setup and seed in process; relative difference = (ROS - in process) / in process.',
             ''] + comparison_markdown(comparison) + [
        '', '| controller | route | RD_des | budget | seed | time [s] in process / ROS | energy [J] in process / '
        'ROS | EBU in process / ROS |', '|---|---|---|---|---|---|---|---|']
    for run in comparison['runs']:
        lines.append('| %s | %s | %g | %s | %s | %s / %s | %s / %s | %s / %s |' % (
            run['controller'], run['route'], run['rd_des_m'], run['budget_level'], run['seed'],
            _number(run['duration_s_in_process'], 1), _number(run['duration_s_ros'], 1),
            _number(run['energy_j_in_process'], 0), _number(run['energy_j_ros'], 0),
            _number(run['ebu_in_process']), _number(run['ebu_ros'])))
    failed = [row for row in through_ros['ros_rows'] if not row.get('succeeded')]
    if failed:
        lines += ['', '%d ROS run(s) did not reach the goal: %s.' % (len(failed), ', '.join(
            '%s %s seed %s (%s)' % (row['controller'], row['route'], row['seed'], row.get('outcome'))
            for row in failed))]
    return lines


def write_report_md(result, path, plot_paths=(), through_ros=None, extra_sections=()):
    # type: (GridResult, str, Sequence[str], Optional[Dict], Sequence[str]) -> str
    spec = result.spec
    lines = ['# PECC evaluation on the simulated AGR', '',
             'Grid: routes %s x RD_des %s m x budgets %s (factors %s of EE\'s mean energy per route and RD_des) '
             'x %d seeds (%d..%d); controllers %s; delta %g s; rails fed at %g Hz, control at %g Hz.' % (
                 ', '.join(spec.routes), ', '.join('%g' % v for v in spec.rd_des_m), ', '.join(spec.budget_levels),
                 ', '.join('%g' % v for v in spec.budget_factors), spec.seeds, spec.seed_list[0], spec.seed_list[-1],
                 ', '.join(_controller_labels(result)), spec.delta_s, spec.rail_rate_hz, spec.control_rate_hz),
             'Profile: `%s`. Wall time %.1f s (%s).' % (
                 result.profile_source, result.wall_time_s,
                 ', '.join('%s %.1f s' % item for item in result.phase_wall_s.items())),
             '',
             'RTT = EE travel time / controller travel time (same seed and setup); EBU = energy / budget '
             '(true energy of the simulated robot); overrun = EBU > %.2f; a budget is feasible on a seed when the '
             'hindsight oracle (fastest constant RD-feasible Pareto pair within budget on that seed) exists.'
             % metrics.OVERRUN_EBU, '',
             '## Summary', ''] + partial_markdown(result) + summary_markdown(result) + [
             '', '## Targets', ''] + targets_markdown(result) + [
             '', '## Travel times (like the paper\'s Table I)', ''] + table_one_markdown(result) + [
             '', '## RTT and EBU per setup (like the paper\'s Fig. 3)', ''] + setups_markdown(result)
    if through_ros is not None:
        lines += ['', '## Through ROS', ''] + through_ros_markdown(through_ros)
    if extra_sections:
        lines += [''] + list(extra_sections)
    if plot_paths:
        lines += [''] + ['![%s](%s)' % (os.path.basename(p), os.path.basename(p)) for p in plot_paths]
    with io.open(path, 'w', encoding='utf-8') as stream:
        stream.write(u'\n'.join(lines) + u'\n')
    return path


# ------------------------------------------------------------------------------------------------ plots
def _setup_order(result):
    spec = result.spec
    return [(route, level, rd) for route in spec.routes for level in spec.budget_levels for rd in spec.rd_des_m]


def _draw(axis, result, metric, keys, table, labels):
    spec = result.spec
    markers = 'osD^vx*'
    positions = list(range(len(keys)))
    for number, label in enumerate(labels):
        values = [table[key][label][metric] if key in table and label in table[key] else float('nan') for key in keys]
        axis.plot(positions, values, marker=markers[number % len(markers)], linestyle='', label=label)
    per_route = len(spec.budget_levels) * len(spec.rd_des_m)
    for index in range(1, len(keys)):
        if index % per_route == 0:
            axis.axvline(index - 0.5, color='black', linewidth=1.2)
        elif index % len(spec.rd_des_m) == 0:
            axis.axvline(index - 0.5, color='red', linewidth=0.8)
    axis.axhline(1.0, color='grey', linewidth=0.6, linestyle='--')
    if metric == 'ebu':
        axis.axhline(metrics.OVERRUN_EBU, color='grey', linewidth=0.6, linestyle=':')
    axis.set_ylabel({'rtt': 'RTT (EE time / time)', 'ebu': 'EBU (energy / budget)'}[metric])
    axis.set_xticks(positions)
    axis.set_xticklabels(['%s %s %g' % (route, level[0].upper(), rd) for route, level, rd in keys],
                         rotation=90, fontsize=6)
    axis.grid(axis='y', linewidth=0.3)
    axis.legend(fontsize=7, loc='best')


def write_plots(result, out_dir):
    # type: (GridResult, str) -> List[str]
    import matplotlib
    matplotlib.use('Agg')
    from matplotlib import pyplot

    keys = _setup_order(result)
    table = metrics.setup_table(result.rows)
    labels = _controller_labels(result)
    width = max(6.0, 0.25 * len(keys) + 2.0)
    paths = []
    for metric, name in (('rtt', PLOT_FILES[0]), ('ebu', PLOT_FILES[1])):
        figure, axis = pyplot.subplots(figsize=(width, 3.6))
        _draw(axis, result, metric, keys, table, labels)
        figure.tight_layout()
        paths.append(os.path.join(out_dir, name))
        figure.savefig(paths[-1], dpi=120)
        pyplot.close(figure)
    figure, axes = pyplot.subplots(2, 1, figsize=(width, 6.8), sharex=True)
    _draw(axes[0], result, 'rtt', keys, table, labels)
    _draw(axes[1], result, 'ebu', keys, table, labels)
    figure.tight_layout()
    paths.append(os.path.join(out_dir, PLOT_FILES[2]))
    figure.savefig(paths[-1], dpi=120)
    pyplot.close(figure)
    return paths
