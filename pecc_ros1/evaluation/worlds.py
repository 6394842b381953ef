"""Worlds: the simulated robot with some SimParams changed, driven with the one profile of the nominal robot.

A profile is taken once; then the payload, the floor, the battery or the room temperature change. A
world is a name and the SimParams values that differ from the calibrated defaults. pecc_evaluate takes
them from --sim-param NAME=VALUE (repeatable) and --worlds FILE, a YAML file:

    worlds:
      heavy_payload:
        description: 12 kg on the deck
        set: {mass_kg: 34.0}            # absolute values
        scale: {rolling_decel_mps2: 1.1}  # factors of the default value (numbers only)

Every world gets its own EE runs, budgets and hindsight oracle (pecc_ros1.evaluation.grid.run_worlds);
the report has a section per world with its table and a plot of every controller against its oracle.
--sim-param values apply on top of every world's. Values are YAML scalars or lists (for the rail
tuples, e.g. static_rail_w=[[CPU,0.0],[GPU,0.5],...]); unknown names are refused.
"""
import collections
import io
import math
import os
import re
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple

from pecc_ros1.evaluation import metrics
from pecc_ros1.evaluation.backend import SimBackend
from pecc_ros1.evaluation.grid import GridResult, GridSpec
from pecc_ros1.sim.params import SimParams

NOMINAL = 'nominal'
_NAME = re.compile(r'^[A-Za-z0-9][A-Za-z0-9_.-]*$')
WORLD_KEYS = ('description', 'set', 'scale')


class WorldError(ValueError):
    """A world or a --sim-param that cannot be used (unknown name, bad value, bad file)."""


class World(object):
    """A name, a description and the SimParams overrides {name: value} of one simulated world."""

    def __init__(self, name, overrides=None, description=''):
        # type: (str, Optional[Dict[str, object]], str) -> None
        if not _NAME.match(str(name)):
            raise WorldError('world name %r: letters, digits, _ . - only (it names a directory)' % (name,))
        self.name = str(name)
        self.overrides = collections.OrderedDict(sorted((overrides or {}).items()))
        self.description = str(description or '')
        self.params()  # refuse unknown names and bad values now

    def params(self):
        # type: () -> SimParams
        try:
            return SimParams(**self.overrides)
        except (TypeError, ValueError) as error:
            raise WorldError('%s: %s' % (self.name, error))

    def with_overrides(self, overrides):
        # type: (Dict[str, object]) -> World
        """This world with overrides applied on top of its own."""
        merged = dict(self.overrides)
        merged.update(overrides)
        return World(self.name, merged, self.description)

    def backend(self):
        # type: () -> WorldBackend
        return WorldBackend(self.name, self.overrides)

    def describe(self):
        # type: () -> str
        """'mass_kg 30 (default 22, +36 %), ...' or 'the calibrated defaults'."""
        if not self.overrides:
            return 'the calibrated defaults (the robot the profile was taken on)'
        return ', '.join(_describe_one(name, value) for name, value in self.overrides.items())


class WorldBackend(SimBackend):
    """The simulator backend of a world: SimBackend with that world's SimParams (picklable)."""

    def __init__(self, world, overrides):
        SimBackend.__init__(self, SimParams(**overrides))
        self.world = world
        self.overrides = dict(overrides)


def _describe_one(name, value):
    default = getattr(SimParams, name)
    if isinstance(value, (int, float)) and isinstance(default, (int, float)) and default:
        return '%s %g (default %g, %+.0f %%)' % (name, value, default, 100.0 * (float(value) / default - 1.0))
    return '%s %s (default %s)' % (name, value, default)


# ------------------------------------------------------------------------------------------------ values
def coerce(name, value):
    # type: (str, Any) -> object
    """value in the type of SimParams' default for name (float, int, bool, tuple of (rail, W) pairs)."""
    if name not in SimParams._NAMES:
        raise WorldError('unknown SimParams field %r; known: %s' % (name, ', '.join(sorted(SimParams._NAMES))))
    default = getattr(SimParams, name)
    try:
        if isinstance(default, bool):
            if not isinstance(value, bool):
                raise ValueError('true or false')
            return value
        if isinstance(default, (int, float)):
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ValueError('a number')
            number = type(default)(value)
            if not math.isfinite(float(number)):
                raise ValueError('a finite number')
            return number
        if isinstance(default, tuple):
            return tuple((str(rail), float(power)) for rail, power in value)
    except (TypeError, ValueError) as error:
        raise WorldError('%s=%r: want %s' % (name, value, error if str(error) else type(default).__name__))
    return value


def parse_sim_param(text):
    # type: (str) -> Tuple[str, object]
    """'NAME=VALUE' -> (name, value), the value read as YAML and coerced (coerce)."""
    import yaml
    name, sep, raw = str(text).partition('=')
    name = name.strip()
    if not sep or not name or not raw.strip():
        raise WorldError('--sim-param %r: want NAME=VALUE' % (text,))
    try:
        value = yaml.safe_load(raw)
    except yaml.YAMLError as error:
        raise WorldError('--sim-param %s: %s' % (name, error))
    return name, coerce(name, value)


def sim_overrides(texts):
    # type: (Sequence[str]) -> Dict[str, object]
    """The --sim-param flags as {name: value} (a repeated name: the last one counts)."""
    overrides = collections.OrderedDict()
    for text in texts or ():
        name, value = parse_sim_param(text)
        overrides[name] = value
    World('sim-param', overrides)  # refuses values SimParams refuses
    return overrides


def _world_from_entry(name, entry):
    if entry is None:
        entry = {}
    if not isinstance(entry, dict):
        raise WorldError('world %s: want a mapping with %s' % (name, ', '.join(WORLD_KEYS)))
    unknown = sorted(set(entry) - set(WORLD_KEYS))
    if unknown:
        raise WorldError('world %s: unknown key(s) %s; known: %s' % (name, ', '.join(unknown), ', '.join(WORLD_KEYS)))
    overrides = collections.OrderedDict()
    for key, value in (entry.get('set') or {}).items():
        overrides[key] = coerce(key, value)
    for key, factor in (entry.get('scale') or {}).items():
        default = getattr(SimParams, key, None) if key in SimParams._NAMES else None
        if isinstance(default, bool) or not isinstance(default, float):
            raise WorldError('world %s: scale %s: only float parameters scale' % (name, key))
        if key in overrides:
            raise WorldError('world %s: %s both set and scaled' % (name, key))
        overrides[key] = coerce(key, default * float(factor))
    return World(name, overrides, entry.get('description', ''))


def load_worlds(path):
    # type: (str) -> List[World]
    """The worlds of a YAML file (module doc), in file order."""
    import yaml
    try:
        with io.open(path, encoding='utf-8') as stream:
            document = yaml.safe_load(stream)
    except (IOError, OSError, yaml.YAMLError) as error:
        raise WorldError('--worlds %s: %s' % (path, error))
    worlds = (document or {}).get('worlds') if isinstance(document, dict) else None
    if not isinstance(worlds, dict) or not worlds:
        raise WorldError('--worlds %s: want a top-level "worlds:" mapping of at least one world' % path)
    return [_world_from_entry(str(name), entry) for name, entry in worlds.items()]


def worlds_from_args(worlds_path, sim_param_texts):
    # type: (Optional[str], Sequence[str]) -> List[World]
    """The worlds to run: those of worlds_path (else the nominal one), --sim-param on top of each."""
    overrides = sim_overrides(sim_param_texts)
    worlds = load_worlds(worlds_path) if worlds_path else [World(NOMINAL)]
    return [world.with_overrides(overrides) for world in worlds]


# ------------------------------------------------------------------------------------------------ report
ORACLE_PLOT = 'vs_oracle.png'
WORLDS_SUMMARY_JSON = 'summary.json'


def oracle_table(result):
    # type: (GridResult) -> Dict[tuple, Dict[str, Dict[str, float]]]
    """{(route, level, rd): {label: {'time_ratio', 'ebu', 'runs'}, 'oracle': {'ebu', 'runs'}}}: each
    controller's mean travel time / the oracle's and mean EBU over the seeds whose budget is feasible."""
    groups = collections.OrderedDict()  # type: Dict[tuple, Dict[str, List[Dict]]]
    for row in result.rows:
        if row['feasible']:
            key = (row['route'], row['budget_level'], row['rd_des_m'])
            groups.setdefault(key, collections.OrderedDict()).setdefault(row['controller'], []).append(row)
    table = collections.OrderedDict()  # type: Dict[tuple, Dict[str, Dict[str, float]]]
    for key, by_label in groups.items():
        cells = collections.OrderedDict()  # type: Dict[str, Dict[str, float]]
        for label, rows in by_label.items():
            cells[label] = {'time_ratio': metrics.mean(r['oracle_time_ratio'] for r in rows),
                            'ebu': metrics.mean(r['ebu'] for r in rows), 'runs': len(rows)}
        any_rows = next(iter(by_label.values()))
        cells['oracle'] = {'ebu': metrics.mean(r['oracle_energy_j'] / r['budget_j'] for r in any_rows),
                           'runs': len(any_rows)}
        table[key] = cells
    return table


def _number(value, digits=3):
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return 'n/a'
    return ('%.' + str(digits) + 'f') % value


def oracle_markdown(result):
    # type: (GridResult) -> List[str]
    """Per setup: travel time / oracle and EBU of every controller, on the feasible seeds."""
    labels = list(result.summary)
    table = oracle_table(result)
    lines = ['Over the seeds whose budget is feasible: each controller\'s mean travel time / the oracle\'s '
             '(< 1: faster than the best constant pair) and mean EBU; the oracle\'s own EBU last.', '',
             '| route | budget | RD_des | feasible seeds | '
             + ' | '.join('%s t/oracle | %s EBU' % (label, label) for label in labels) + ' | oracle EBU |',
             '|---|---|---|---|' + '---|---|' * len(labels) + '---|']
    for (route, level, rd), cells in table.items():
        values = ' | '.join('%s | %s' % (_number(cells[label]['time_ratio']), _number(cells[label]['ebu']))
                            if label in cells else 'n/a | n/a' for label in labels)
        lines.append('| %s | %s | %g | %d | %s | %s |' % (route, level, rd, cells['oracle']['runs'], values,
                                                          _number(cells['oracle']['ebu'])))
    if not table:
        lines.append('| (no feasible budget in this world) |')
    return lines


def write_oracle_plot(result, path):
    # type: (GridResult, str) -> str
    """Travel time / oracle (top) and EBU (bottom, the oracle's too) per setup for every controller."""
    import matplotlib
    matplotlib.use('Agg')
    from matplotlib import pyplot

    table = oracle_table(result)
    keys = list(table)
    positions = list(range(len(keys)))
    figure, axes = pyplot.subplots(2, 1, figsize=(max(6.0, 0.25 * len(keys) + 2.0), 6.4), sharex=True)
    for number, label in enumerate(result.summary):
        for axis, metric in zip(axes, ('time_ratio', 'ebu')):
            values = [table[key][label][metric] if label in table[key] else math.nan for key in keys]
            axis.plot(positions, values, marker='osD^vx'[number % 6], linestyle='', label=label)
    axes[1].plot(positions, [table[key]['oracle']['ebu'] for key in keys], marker='_', markersize=12,
                 linestyle='', color='black', label='oracle')
    for axis, level in ((axes[0], 1.0), (axes[1], 1.0), (axes[1], metrics.OVERRUN_EBU)):
        axis.axhline(level, color='grey', linewidth=0.6, linestyle='--' if level == 1.0 else ':')
    axes[0].set_ylabel('travel time / oracle')
    axes[1].set_ylabel('EBU (energy / budget)')
    axes[0].set_title('world %s: feasible seeds, against the oracle' % (result.world or NOMINAL), fontsize=9)
    axes[1].set_xticks(positions)
    axes[1].set_xticklabels(['%s %s %g' % (route, level[0].upper(), rd) for route, level, rd in keys],
                            rotation=90, fontsize=6)
    for axis in axes:
        axis.grid(axis='y', linewidth=0.3)
        if keys:
            axis.legend(fontsize=7, loc='best')
    figure.tight_layout()
    figure.savefig(path, dpi=120)
    pyplot.close(figure)
    return path


def world_markdown(result, plot_link=None):
    # type: (GridResult, Optional[str]) -> List[str]
    """What differs from the profiled robot, the per-setup table against the oracle and its plot."""
    world = World(result.world or NOMINAL, result.sim_overrides)
    lines = ['Simulated robot: %s. Profile: the nominal robot\'s; budgets and the oracle are this world\'s.'
             % world.describe(), ''] + oracle_markdown(result)
    if plot_link:
        lines += ['', '![%s](%s)' % (os.path.basename(plot_link), plot_link)]
    return lines


TUNING_RELATIVE = os.path.join('config', 'pecc_cal_tuning.yaml')


def tuning_record(path=None):
    # type: (Optional[str]) -> Optional[Dict]
    """config/pecc_cal_tuning.yaml: how PECC-cal's constants were tuned (None when it is missing)."""
    import yaml
    path = path or os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))),
                                TUNING_RELATIVE)
    if not os.path.isfile(path):
        return None
    with io.open(path, encoding='utf-8') as stream:
        return yaml.safe_load(stream)


def tuning_markdown(spec, record=None):
    # type: (GridSpec, Optional[Dict]) -> List[str]
    """PECC-cal's tuning: method, search space, chosen values, the seeds tuned on and this grid's seeds
    (flagged when they overlap: figures on tuning seeds are not a test). A record that cannot be read
    gives a line saying why instead: it must not cost the report of a grid that has run."""
    try:
        record = tuning_record() if record is None else record
        if not record:
            return []
        return _tuning_lines(spec, record)
    except Exception as error:  # noqa: BLE001 - any fault of the file; the report is written without it
        return ['## PECC-cal tuning', '', '%s cannot be read (%s: %s); the tuning is not shown.' % (
            TUNING_RELATIVE, type(error).__name__, error)]


def _tuning_lines(spec, record):
    # type: (GridSpec, Dict) -> List[str]
    tuned = [int(seed) for seed in record['tuning_grid']['seeds']]
    overlap = sorted(set(tuned) & set(spec.seed_list))
    lines = ['## PECC-cal tuning', '',
             'Method: %s. Tuned on seeds %d..%d (%s); this report\'s seeds: %d..%d, %s.' % (
                 record['method'], min(tuned), max(tuned), record['tuning_grid']['setups'], spec.seed_list[0],
                 spec.seed_list[-1], '**overlapping the tuning seeds %s**' % overlap if overlap
                 else 'none of them tuned on'), '',
             '| constant | search space | chosen |', '|---|---|---|']
    for name, values in record['search_space'].items():
        lines.append('| %s | %s | %s |' % (name, ', '.join('%g' % v for v in values), '%g' % record['chosen'][name]))
    if record.get('command'):
        lines += ['', 'Command: `%s`' % record['command']]
    return lines


def write_outputs(results, out_dir, plots=True, through_ros=None):
    # type: (Mapping[str, GridResult], str, bool, Optional[Dict]) -> List[str]
    """One world: report.write_outputs into out_dir, report.md with a world section. Several: each
    world's outputs in out_dir/<world>/, and in out_dir a report.md with a section per world, a
    summary.json of every world's summary and a runs.csv of every run with its world.
    through_ros belongs to the first world."""
    from pecc_ros1.evaluation import report
    names = list(results)
    if len(names) == 1:
        return _write_world(report, results[names[0]], out_dir, plots, through_ros)
    paths = []
    for number, name in enumerate(names):
        paths += _write_world(report, results[name], os.path.join(out_dir, name), plots,
                              through_ros if number == 0 else None)
    paths += [_write_worlds_summary(report, results, os.path.join(out_dir, WORLDS_SUMMARY_JSON)),
              report.write_runs_csv(_rows_with_world(results), os.path.join(out_dir, report.RUNS_CSV)),
              _write_worlds_report(report, results, os.path.join(out_dir, report.REPORT_MD), plots)]
    return paths


def _write_world(report, result, out_dir, plots, through_ros):
    if not os.path.isdir(out_dir):
        os.makedirs(out_dir)
    plot_paths = [write_oracle_plot(result, os.path.join(out_dir, ORACLE_PLOT))] if plots else []
    section = ['## World %s' % (result.world or NOMINAL), ''] + world_markdown(
        result, ORACLE_PLOT if plots else None)
    tuning = tuning_markdown(result.spec)
    if tuning:
        section += [''] + tuning
    return report.write_outputs(result, out_dir, plots=plots, through_ros=through_ros,
                                extra_sections=section) + plot_paths


def _rows_with_world(results):
    rows = []
    for name, result in results.items():
        for row in result.rows:
            with_world = collections.OrderedDict([('world', name)])
            with_world.update(row)
            rows.append(with_world)
    return rows


def _write_worlds_summary(report, results, path):
    import json
    document = collections.OrderedDict([
        ('worlds', collections.OrderedDict(
            (name, collections.OrderedDict([('sim_overrides', result.sim_overrides)]
                                           + list(report.summary_document(result).items())))
            for name, result in results.items()))])
    with io.open(path, 'w', encoding='utf-8') as stream:
        stream.write(json.dumps(report._json_ready(document), indent=2, allow_nan=False) + u'\n')
    return path


def _write_worlds_report(report, results, path, plots):
    first = next(iter(results.values()))
    spec = first.spec
    lines = ['# PECC evaluation in %d simulated worlds' % len(results), '',
             'One profile (`%s`, the nominal robot\'s) driven in every world; each world has its own EE runs, '
             'budgets and hindsight oracle. Grid per world: routes %s x RD_des %s m x budget factors %s x %d seeds '
             '(%d..%d). Each world\'s full report (Table I, per-setup RTT/EBU, plots) is in its directory.' % (
                 first.profile_source, ', '.join(spec.routes), ', '.join('%g' % v for v in spec.rd_des_m),
                 ', '.join('%g' % v for v in spec.budget_factors), spec.seeds, spec.seed_list[0], spec.seed_list[-1]),
             '', '| world | PECC-cal EBU (feasible) | overrun (feasible) | max EBU (feasible) | time / oracle |',
             '|---|---|---|---|---|']
    for name, result in results.items():
        lines.append('| %s | %s |' % (name, ' | '.join(_cal_figures(result))))
    tuning = tuning_markdown(spec)
    if tuning:
        lines += [''] + tuning
    for name, result in results.items():
        lines += ['', '## World %s' % name, '', '[full report](%s/%s)' % (name, report.REPORT_MD), '']
        lines += report.summary_markdown(result) + [''] + report.targets_markdown(result) + ['']
        lines += world_markdown(result, '%s/%s' % (name, ORACLE_PLOT) if plots else None)
    with io.open(path, 'w', encoding='utf-8') as stream:
        stream.write(u'\n'.join(lines) + u'\n')
    return path


def _cal_figures(result, label='PECC-cal'):
    # type: (GridResult, str) -> List[str]
    feasible = [row for row in result.rows if row['controller'] == label and row['feasible']]
    if not feasible:
        return ['n/a'] * 4
    ebus = [row['ebu'] for row in feasible]
    return [_number(metrics.mean(ebus)), '%.1f %%' % (100.0 * metrics.mean(1.0 if row['overrun'] else 0.0
                                                                       for row in feasible)),
            _number(max(ebus)), _number(metrics.mean(row['oracle_time_ratio'] for row in feasible))]
