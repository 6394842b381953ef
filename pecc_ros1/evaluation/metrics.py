"""The paper's metrics and the grid's aggregates.

Per run (one controller on one seed of one setup = route x RD_des x budget):
  RTT      = EE's travel time / the controller's, on the same seed and setup (> 1: faster than EE);
  EBU      = energy used / budget;
  overrun  = EBU > OVERRUN_EBU (a 2 % tolerance, sensor noise and the last metres);
  feasible = the oracle found a constant pair within the budget on that seed;
  time ratio to the oracle = the controller's travel time / the oracle's (feasible runs only);
  fastest fits = the fastest RD-feasible pair (the oracle's fastest candidate) reached the goal within
  the budget: the oracle's pair is then that pair, and a controller should drive it from the start.
Budgets are fixed before the controllers run, from EE's mean energy over the seeds of a route and
RD_des, times each budget factor.
"""
import collections
import math
from typing import Dict, Iterable, List, Mapping, Optional, Sequence, Tuple

OVERRUN_EBU = 1.02
DEFAULT_BUDGET_FACTORS = (1.0, 1.15, 1.3)
BUDGET_LEVEL_NAMES = ('low', 'medium', 'high')

# The targets PECC-cal is held to (issue 13), over the runs with a feasible budget.
TARGET_MEAN_EBU = 0.98
TARGET_OVERRUN_RATE = 0.02
TARGET_MAX_EBU = 1.05
TARGET_ORACLE_TIME_RATIO = 1.00


def budget_level_names(factors):
    # type: (Sequence[float]) -> List[str]
    """low/medium/high for three factors (in the order given), else 'x<factor>'."""
    if len(factors) == len(BUDGET_LEVEL_NAMES):
        return list(BUDGET_LEVEL_NAMES)
    return ['x%g' % factor for factor in factors]


def mean(values):
    # type: (Iterable[float]) -> float
    values = [float(value) for value in values]
    return sum(values) / len(values) if values else math.nan


def budgets_from_ee(ee_energy_j, factors):
    # type: (Mapping[Tuple[str, float], Sequence[float]], Sequence[float]) -> Dict[Tuple[str, float, str], float]
    """{(route, rd_des_m, level): budget_j} from EE's energies per (route, rd_des_m) over the seeds."""
    names = budget_level_names(factors)
    budgets = {}
    for (route, rd_des_m), energies in ee_energy_j.items():
        reference_j = mean(energies)
        if not (math.isfinite(reference_j) and reference_j > 0.0):
            raise ValueError('EE has no usable energy on route %s, RD_des %g: cannot fix budgets' % (route, rd_des_m))
        for name, factor in zip(names, factors):
            budgets[(route, rd_des_m, name)] = reference_j * float(factor)
    return budgets


def rtt(ee_duration_s, duration_s):
    # type: (float, float) -> float
    return ee_duration_s / duration_s if duration_s > 0.0 else math.nan


def ebu(energy_j, budget_j):
    # type: (float, float) -> float
    return energy_j / budget_j if budget_j > 0.0 else math.nan


def overrun(ebu_value):
    # type: (float) -> bool
    return bool(ebu_value > OVERRUN_EBU)


def controller_summary(rows):
    # type: (Sequence[Mapping]) -> Dict[str, float]
    """Aggregates of one controller's run rows (see module doc; rates are fractions)."""
    feasible = [row for row in rows if row['feasible']]
    fits = [row for row in feasible if row.get('fastest_fits')]
    started = [row for row in fits if (row['first_f_hz'], row['first_s_max_mps'])
               == (row['oracle_f_hz'], row['oracle_s_max_mps'])]
    return collections.OrderedDict([
        ('runs', len(rows)),
        ('succeeded', sum(1 for row in rows if row['succeeded'])),
        ('feasible_runs', len(feasible)),
        ('mean_rtt', mean(row['rtt'] for row in rows)),
        ('mean_ebu', mean(row['ebu'] for row in rows)),
        ('mean_ebu_feasible', mean(row['ebu'] for row in feasible)),
        ('overrun_rate_feasible', mean(1.0 if row['overrun'] else 0.0 for row in feasible)),
        ('overrun_rate_all', mean(1.0 if row['overrun'] else 0.0 for row in rows)),
        ('max_ebu_feasible', max(row['ebu'] for row in feasible) if feasible else math.nan),
        ('mean_time_ratio_oracle', mean(row['oracle_time_ratio'] for row in feasible)),
        ('fastest_fits_runs', len(fits)),
        ('started_fastest_rate', len(started) / float(len(fits)) if fits else math.nan),
        ('mean_time_ratio_fastest', mean(row['oracle_time_ratio'] for row in fits)),
        ('mean_duration_s', mean(row['duration_s'] for row in rows)),
        ('mean_energy_j', mean(row['energy_j'] for row in rows)),
    ])


def oracle_summary(rows):
    # type: (Sequence[Mapping]) -> Dict[str, float]
    """What the hindsight oracle reaches on the feasible runs (taken from EE's rows: one per seed and
    setup): the reference for what any controller could reach with a constant pair."""
    feasible = [row for row in rows if row['mode'] == 'ee' and row['feasible']]
    return collections.OrderedDict([
        ('feasible_runs', len(feasible)),
        ('mean_rtt', mean(row['ee_duration_s'] / row['oracle_duration_s'] for row in feasible)),
        ('mean_ebu', mean(row['oracle_energy_j'] / row['budget_j'] for row in feasible)),
        ('ebu_ceiling', ebu_ceiling(feasible)),
    ])


def ebu_ceiling(feasible_rows):
    # type: (Sequence[Mapping]) -> float
    """The highest mean EBU a controller can reach without driving slower than the fastest RD-feasible
    pair where that pair fits the budget: that pair's own EBU there (a faster robot spends no more), and
    exactly 1.0 on every other run. TARGET_MEAN_EBU above this cannot be met together with the
    time targets."""
    return mean(row['oracle_energy_j'] / row['budget_j'] if row.get('fastest_fits') else 1.0
                for row in feasible_rows)


def summarize(rows, controllers):
    # type: (Sequence[Mapping], Sequence[str]) -> Dict[str, Dict[str, float]]
    """{controller: controller_summary} in the order of controllers (those with runs)."""
    summary = collections.OrderedDict()
    for name in controllers:
        mine = [row for row in rows if row['controller'] == name]
        if mine:
            summary[name] = controller_summary(mine)
    return summary


def setup_table(rows):
    # type: (Sequence[Mapping]) -> Dict[Tuple[str, str, float], Dict[str, Dict[str, float]]]
    """{(route, budget_level, rd_des_m): {controller: {duration_s, rtt, ebu, overruns, runs}, 'oracle': ...}};
    overruns: on the seeds whose budget is feasible."""
    groups = collections.OrderedDict()  # type: Dict[tuple, Dict[str, List[Mapping]]]
    for row in rows:
        key = (row['route'], row['budget_level'], row['rd_des_m'])
        groups.setdefault(key, collections.OrderedDict()).setdefault(row['controller'], []).append(row)
    table = collections.OrderedDict()  # type: Dict[Tuple[str, str, float], Dict[str, Dict[str, float]]]
    for key, by_controller in groups.items():
        cells = collections.OrderedDict()  # type: Dict[str, Dict[str, float]]
        for name, mine in by_controller.items():
            # Overruns are counted where the budget is feasible, as in the summary's overrun rate.
            cells[name] = {'duration_s': mean(r['duration_s'] for r in mine), 'rtt': mean(r['rtt'] for r in mine),
                           'ebu': mean(r['ebu'] for r in mine),
                           'overruns': sum(1 for r in mine if r['overrun'] and r['feasible']), 'runs': len(mine)}
        # The oracle is the same for every controller of a seed: take it from any one controller's rows.
        any_rows = next(iter(by_controller.values()))
        feasible = [r for r in any_rows if r['feasible']]
        cells['oracle'] = {'duration_s': mean(r['oracle_duration_s'] for r in feasible),
                           'ebu': mean(r['oracle_energy_j'] / r['budget_j'] for r in feasible),
                           'runs': len(feasible)}
        table[key] = cells
    return table


def target_checks(summary_of_controller):
    # type: (Optional[Mapping[str, float]]) -> List[Dict[str, object]]
    """Issue 13's targets for PECC-cal over the runs with a feasible budget, each with its measured value
    and whether it is met (a value that could not be measured, NaN, is not met)."""
    if not summary_of_controller:
        return []
    s = summary_of_controller
    checks = [
        ('mean EBU over the runs with a feasible budget at least %.2f' % TARGET_MEAN_EBU, s['mean_ebu_feasible'],
         s['mean_ebu_feasible'] >= TARGET_MEAN_EBU),
        ('overrun (EBU > %.2f) in at most %.0f %% of runs with a feasible budget'
         % (OVERRUN_EBU, 100 * TARGET_OVERRUN_RATE), s['overrun_rate_feasible'],
         s['overrun_rate_feasible'] <= TARGET_OVERRUN_RATE),
        ('no run with a feasible budget above EBU %.2f (largest EBU)' % TARGET_MAX_EBU, s['max_ebu_feasible'],
         s['max_ebu_feasible'] <= TARGET_MAX_EBU),
        ('mean travel time / the oracle\'s at most %.2f' % TARGET_ORACLE_TIME_RATIO, s['mean_time_ratio_oracle'],
         s['mean_time_ratio_oracle'] <= TARGET_ORACLE_TIME_RATIO),
        # Where the fastest RD-feasible pair fits the budget, the oracle drives it: so should PECC-cal.
        ('drives the fastest RD-feasible pair from the start where it fits the budget (share of those %d runs)'
         % s['fastest_fits_runs'], s['started_fastest_rate'], s['started_fastest_rate'] >= 1.0),
    ]
    return [{'target': name, 'measured': float(value), 'met': bool(met and math.isfinite(value))}
            for name, value, met in checks]
