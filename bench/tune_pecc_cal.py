#!/usr/bin/env python3
"""Grid search over PECC-cal's tunable constants on named seeds: each setting's figures against the targets.

    .venv/bin/python bench/tune_pecc_cal.py --seeds 8 --seed-offset 100 --jobs 2 \
        --search TAIL_Z=0.25,0.75 --search PRIOR_DETOURS=0.25,0.5 [--cache /tmp/tune.pickle] [--csv out.csv] \
        [--worlds config/worlds/profile_off.yaml --world all_plus_20]

EE's runs, the budgets and the oracle's candidate runs do not depend on PECC-cal: they are run once (and
kept in --cache), then only PECC-cal's runs are repeated for every combination of the --search values
(NAME=v1,v2,...; NAME one of CalibratedPolicy.TUNABLES). Printed per setting, over the runs whose budget
is feasible: mean EBU, mean EBU over the binding runs (the fastest pair does not fit), overrun rate (EBU >
1.02), the largest EBU, mean time / oracle and / the dynamic oracle, and over the runs where the fastest
RD-feasible pair fitted the budget in hindsight (with 3 % to spare), how often PECC-cal started with it
and its mean time / that pair's; then the grid's EBU ceiling (metrics.ebu_ceiling). Sorted: settings
that meet the overrun and max-EBU targets first, then by time / oracle, then by EBU. Tune here on
seeds that the reports do not use. --worlds FILE --world NAME tunes in one world of a worlds file (as
pecc_evaluate --worlds: its own EE runs, budgets and oracle, the nominal profile). --carry makes every
run a later task, as pecc_evaluate --carry runs them: the task after a warm-up PECC-cal task on the same
(route, seed) cell (grid.carried_ratios), from the power ratio pecc_node carries out of it.
"""
import argparse
import collections
import csv
import io
import itertools
import os
import pickle
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..'))
from pecc_ros1.evaluation import grid, metrics, worlds  # noqa: E402
from pecc_ros1.evaluation.cli import default_profile_path  # noqa: E402
from pecc_ros1.policy import CalibratedPolicy  # noqa: E402
from pecc_ros1.profile import Profile  # noqa: E402


def _cal_unit(item):
    """In a worker: PECC-cal's run of one unit with the setting's constants, as a task after one that
    measured power_ratio_prior."""
    setting, unit, power_ratio_prior = item
    for name, value in setting.items():
        setattr(CalibratedPolicy, name, value)
    return grid._controller_unit(unit, power_ratio_prior)


def _cache_key(spec, world):
    """What the cached EE and oracle runs depend on: the grid, and the robot when it is not the nominal one."""
    key = spec.as_dict()
    key.pop('carry')  # EE and the oracle drive first tasks either way
    if world.overrides:
        key['world'] = world.describe()
    return key


def _setup(spec, world, executor, cache):
    key = _cache_key(spec, world)
    if cache and os.path.isfile(cache):
        with open(cache, 'rb') as stream:
            stored = pickle.load(stream)
        if stored['spec'] == key:
            return stored['ee_runs'], stored['oracle_runs']
    units = [(world.name, route, rd, seed) for route in spec.routes for rd in spec.rd_des_m for seed in spec.seed_list]
    results = executor.map(grid._setup_unit, units)
    ee_runs = dict((unit[1:], ee) for unit, ee, _ in results)
    oracle_runs = dict((unit[1:], runs) for unit, _, runs in results)
    if cache:
        with open(cache, 'wb') as stream:
            pickle.dump({'spec': key, 'ee_runs': ee_runs, 'oracle_runs': oracle_runs}, stream)
    return ee_runs, oracle_runs


def _budgets(spec, ee_runs):
    energy = collections.OrderedDict()
    for (route, rd, _seed), run in sorted(ee_runs.items()):
        energy.setdefault((route, rd), []).append(run.energy_j)
    return metrics.budgets_from_ee(energy, spec.budget_factors)


def evaluate(setting, spec, world_name, executor, ee_runs, oracle_runs, budgets, ratios=None):
    """PECC-cal's figures with setting; ratios: {(world, route, seed): power ratio carried} (--carry)."""
    units = [(world_name, route, rd, level, budgets[(route, rd, level)], seed, 'pecc_cal')
             for route in spec.routes for rd in spec.rd_des_m for level in spec.budget_levels
             for seed in spec.seed_list]
    ratios = ratios or {}
    results = executor.map(_cal_unit, [(setting, unit, ratios.get((world_name, unit[1], unit[5]), 1.0))
                                       for unit in units])
    runs = dict(((route, rd, level, seed, mode), run) for (_w, route, rd, level, _b, seed, mode), run in results)
    first, later = ({}, runs) if spec.carry else (runs, {})
    cell_ratios = dict(((route, seed), ratio) for (_w, route, seed), ratio in ratios.items())
    rows = [row for row in grid.run_rows(spec, budgets, ee_runs, oracle_runs, first, later, cell_ratios)
            if row['mode'] == 'pecc_cal']
    result = figures(rows)
    result.rows = rows
    return result


class Figures(collections.OrderedDict):
    """figures() with the rows they come from (.rows)."""
    rows = ()


def figures(rows):
    """The targets' figures of PECC-cal's rows (module doc): metrics.controller_summary, plus the runs
    above EBU 1.05 and the grid's EBU ceiling split by the runs where the fastest pair fits."""
    feasible = [row for row in rows if row['feasible']]
    fits = [row for row in feasible if row['fastest_fits']]
    others = [row for row in feasible if not row['fastest_fits']]
    result = Figures(metrics.controller_summary(rows))
    result.update([
        ('runs_above_1_05', sum(1 for row in feasible if row['ebu'] > metrics.TARGET_MAX_EBU)),
        ('ebu_ceiling', metrics.ebu_ceiling(feasible)),
        # where the fastest pair fits, the oracle's pair is that pair
        ('fastest_pair_ebu_where_it_fits', metrics.mean(row['oracle_energy_j'] / row['budget_j'] for row in fits)),
        ('mean_ebu_where_fastest_fits', metrics.mean(row['ebu'] for row in fits)),
        ('mean_ebu_elsewhere', metrics.mean(row['ebu'] for row in others)),
        ('oracle_ebu_elsewhere', metrics.mean(row['oracle_energy_j'] / row['budget_j'] for row in others)),
    ])
    return result


OVERRUN_TARGETS = ('overrun', 'max_ebu')  # the targets kept first (issue 21)


def meets(result):
    """(the overrun targets met, every other target met), as pecc_evaluate's Targets table checks them."""
    met = dict((check['key'], check['met']) for check in metrics.target_checks(result))
    return (all(met[key] for key in OVERRUN_TARGETS),
            all(value for key, value in met.items() if key not in OVERRUN_TARGETS))


def parse_search(texts):
    space = collections.OrderedDict()
    for text in texts:
        name, _, values = text.partition('=')
        if name not in CalibratedPolicy.TUNABLES:
            raise SystemExit('--search %s: not one of %s' % (name, ', '.join(CalibratedPolicy.TUNABLES)))
        space[name] = [float(value) for value in values.split(',') if value]
    return space


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--routes', default='PT,QU,RS')
    parser.add_argument('--rd-des', default='0.25,0.5,0.75')
    parser.add_argument('--budget-factors', default='1.0,1.15,1.3')
    parser.add_argument('--seeds', type=int, default=8)
    parser.add_argument('--seed-offset', type=int, default=100)
    parser.add_argument('--jobs', type=int, default=2)
    parser.add_argument('--search', action='append', default=[], metavar='NAME=v1,v2,...')
    parser.add_argument('--worlds', help='a worlds YAML (as pecc_evaluate --worlds); with --world')
    parser.add_argument('--world', default=worlds.NOMINAL, help='the world of that file to tune in')
    parser.add_argument('--carry', action='store_true',
                        help='every run is the task after a warm-up task on its (route, seed), not the first')
    parser.add_argument('--cache', help='pickle of EE and the oracle runs for this grid (reused when it matches)')
    parser.add_argument('--csv', help='also write every setting and its figures here')
    parser.add_argument('--rows', help="write the last setting's PECC-cal runs (runs.csv columns) here")
    args = parser.parse_args(argv)
    spec = grid.GridSpec(routes=args.routes.split(','), rd_des_m=[float(v) for v in args.rd_des.split(',')],
                         budget_factors=[float(v) for v in args.budget_factors.split(',')], seeds=args.seeds,
                         seed_offset=args.seed_offset, controllers=('pecc_cal',), carry=args.carry)
    space = parse_search(args.search)
    world = _world(args.worlds, args.world)
    profile = Profile.from_csv(default_profile_path())
    defaults = dict((name, getattr(CalibratedPolicy, name)) for name in CalibratedPolicy.TUNABLES)
    print('grid %s; world %s; defaults %s' % (spec.as_dict(), world.describe(), defaults))
    table = []
    with grid.LocalExecutor(args.jobs, grid._init_worker, (profile, {world.name: world.backend()}, spec)) as executor:
        started = time.time()
        ee_runs, oracle_runs = _setup(spec, world, executor, args.cache)
        budgets = _budgets(spec, ee_runs)
        print('EE and oracle: %.0f s' % (time.time() - started))
        ratios = grid.carried_ratios(executor, spec, {world.name: budgets}) if args.carry else {}
        if ratios:
            print('--carry: power ratios carried out of the warm-up tasks: %.4f to %.4f'
                  % (min(ratios.values()), max(ratios.values())))
        for values in itertools.product(*space.values()) if space else [()]:
            setting = dict(defaults)
            setting.update(zip(space.keys(), values))
            started = time.time()
            result = evaluate(setting, spec, world.name, executor, ee_runs, oracle_runs, budgets, ratios)
            table.append((setting, result))
            print('%s  %s  (%.0f s)' % (_short(setting, space), _line(result), time.time() - started))
            sys.stdout.flush()
    if table:
        first = table[0][1]
        print('EBU ceiling of this grid (metrics.ebu_ceiling): %.4f; the fastest pair fits on %d of %d feasible '
              'runs, its EBU there %.4f; the oracle\'s EBU on the others %.4f'
              % (first['ebu_ceiling'], first['fastest_fits_runs'], first['feasible_runs'],
                 first['fastest_pair_ebu_where_it_fits'], first['oracle_ebu_elsewhere']))
        for setting, result in table:
            print('%s  EBU where the fastest pair fits %.4f, elsewhere %.4f' % (
                _short(setting, space), result['mean_ebu_where_fastest_fits'], result['mean_ebu_elsewhere']))
    print('\nranked:')
    for setting, result in sorted(table, key=lambda item: (not all(meets(item[1])[:1]),
                                                           round(item[1]['mean_time_ratio_oracle'], 4),
                                                           -item[1]['mean_ebu_feasible'])):
        print('%s  %s  meets %s' % (_short(setting, space), _line(result), meets(result)))
    if args.csv:
        _write_csv(args.csv, table)
    if args.rows:
        from pecc_ros1.evaluation.report import write_runs_csv
        write_runs_csv(table[-1][1].rows, args.rows)
    return 0


def _world(path, name):
    """The world to tune in: name from the worlds file at path (the nominal robot without one)."""
    try:
        known = worlds.load_worlds(path) if path else [worlds.World(worlds.NOMINAL)]
    except worlds.WorldError as error:
        raise SystemExit('tune_pecc_cal: %s' % error)
    for world in known:
        if world.name == name:
            return world
    raise SystemExit('tune_pecc_cal: --world %s: not in %s (%s)' % (name, path or 'the defaults',
                                                                ', '.join(world.name for world in known)))


def _short(setting, space):
    return ' '.join('%s=%g' % (name, setting[name]) for name in (space or setting))


def _line(result):
    return ('EBU %.4f  binding %.4f  overrun %.2f %%  max %.3f  >1.05: %d  t/oracle %.4f  t/dynamic %.4f  '
            'start-fastest %.2f (%d), with margin %.2f (%d)  t/fastest %.4f'
            % (result['mean_ebu_feasible'], result['mean_ebu_binding'], 100 * result['overrun_rate_feasible'],
               result['max_ebu_feasible'], result['runs_above_1_05'], result['mean_time_ratio_oracle'],
               result['mean_time_ratio_dynamic_oracle'], result['started_fastest_rate'], result['fastest_fits_runs'],
               result['started_fastest_rate_margin'], result['fastest_fits_margin_runs'],
               result['mean_time_ratio_fastest']))


def _write_csv(path, table):
    with io.open(path, 'w', encoding='utf-8', newline='') as stream:
        writer = None
        for setting, result in table:
            row = collections.OrderedDict(list(setting.items()) + list(result.items()))
            if writer is None:
                writer = csv.DictWriter(stream, fieldnames=list(row))
                writer.writeheader()
            writer.writerow(row)


if __name__ == '__main__':
    sys.exit(main())
