"""The paper's metrics and the grid's aggregates.

Per run (one controller on one seed of one setup = route x RD_des x budget):
  RTT      = EE's travel time / the controller's, on the same seed and setup (> 1: faster than EE);
  EBU      = energy used / budget;
  overrun  = EBU > OVERRUN_EBU (a 2 % tolerance, sensor noise and the last metres);
  feasible = the oracle found a constant pair within the budget on that seed;
  time ratio to the oracle = the controller's travel time / the oracle's (feasible runs only);
  fastest fits = the fastest RD-feasible pair (the oracle's fastest candidate) reached the goal within
  the budget: the oracle's pair is then that pair, and a controller should drive it from the start;
  binding = feasible and the fastest pair does not fit: the budget, not the pair grid, limits the speed;
  time ratio to the dynamic oracle = the travel time / the fastest split of the path over the
  candidates within budget (pecc_ros1.evaluation.oracle.dynamic_oracle_choice; feasible runs only).
Budgets are fixed before the controllers run, from EE's mean energy over the seeds of a route and
RD_des, times each budget factor.
"""
import collections
import math
from typing import Dict, Iterable, List, Mapping, Optional, Sequence, Tuple

OVERRUN_EBU = 1.02
DEFAULT_BUDGET_FACTORS = (1.0, 1.15, 1.3)
BUDGET_LEVEL_NAMES = ('low', 'medium', 'high')

# The targets PECC-cal is held to (issue 21), over the runs with a feasible budget: the mean EBU over the
# binding runs only (where the fastest pair fits, spending less is no loss), and the start on the fastest
# pair where it fits with a margin (a pair that only just fits is a hindsight call).
TARGET_MEAN_EBU = 0.98
TARGET_OVERRUN_RATE = 0.02
TARGET_MAX_EBU = 1.05
TARGET_ORACLE_TIME_RATIO = 1.00
TARGET_DYNAMIC_ORACLE_TIME_RATIO = 1.01
TARGET_STARTED_FASTEST_RATE = 0.95
FASTEST_FITS_MARGIN = 0.03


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
    binding = [row for row in feasible if not row.get('fastest_fits')]
    with_margin = [row for row in fits if fits_with_margin(row)]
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
        ('mean_time_ratio_dynamic_oracle', mean(row['dynamic_oracle_time_ratio'] for row in feasible)),
        ('fastest_fits_runs', len(fits)),
        ('started_fastest_rate', started_fastest_rate(fits)),
        ('fastest_fits_margin_runs', len(with_margin)),
        ('started_fastest_rate_margin', started_fastest_rate(with_margin)),
        ('mean_time_ratio_fastest', mean(row['oracle_time_ratio'] for row in fits)),
        ('binding_runs', len(binding)),
        ('mean_ebu_binding', mean(row['ebu'] for row in binding)),
        ('mean_duration_s', mean(row['duration_s'] for row in rows)),
        ('mean_energy_j', mean(row['energy_j'] for row in rows)),
    ])


def fits_with_margin(row):
    # type: (Mapping) -> bool
    """The fastest RD-feasible pair fits the row's budget with FASTEST_FITS_MARGIN to spare."""
    return bool(row.get('fastest_fits')) and row['fastest_ebu'] <= 1.0 - FASTEST_FITS_MARGIN


def started_fastest_rate(fits_rows):
    # type: (Sequence[Mapping]) -> float
    """The share of rows (the fastest pair fits: the oracle's pair is it) whose first pair was the oracle's."""
    started = [row for row in fits_rows if (row['first_f_hz'], row['first_s_max_mps'])
               == (row['oracle_f_hz'], row['oracle_s_max_mps'])]
    return len(started) / float(len(fits_rows)) if fits_rows else math.nan


def oracle_summary(rows):
    # type: (Sequence[Mapping]) -> Dict[str, float]
    """What the hindsight oracle reaches on the feasible runs (taken from EE's rows: one per seed and
    setup): the reference for what any controller could reach with a constant pair."""
    feasible = [row for row in rows if row['mode'] == 'ee' and row['feasible']]
    binding = [row for row in feasible if not row.get('fastest_fits')]
    return collections.OrderedDict([
        ('feasible_runs', len(feasible)),
        ('mean_rtt', mean(row['ee_duration_s'] / row['oracle_duration_s'] for row in feasible)),
        ('mean_ebu', mean(row['oracle_energy_j'] / row['budget_j'] for row in feasible)),
        ('binding_runs', len(binding)),
        ('mean_ebu_binding', mean(row['oracle_energy_j'] / row['budget_j'] for row in binding)),
        ('ebu_ceiling', ebu_ceiling(feasible)),
        ('dynamic_mean_rtt', mean(row['ee_duration_s'] / row['dynamic_oracle_duration_s'] for row in feasible)),
        ('dynamic_mean_ebu_binding', mean(row['dynamic_oracle_ebu'] for row in binding)),
        # how much the dynamic oracle gains on the constant one (< 1: faster)
        ('dynamic_time_ratio_oracle', mean(row['dynamic_oracle_duration_s'] / row['oracle_duration_s']
                                           for row in feasible)),
    ])


def ebu_ceiling(feasible_rows):
    # type: (Sequence[Mapping]) -> float
    """The highest mean EBU a controller can reach without driving slower than the fastest RD-feasible
    pair where that pair fits the budget: that pair's own EBU there (a faster robot spends no more), and
    exactly 1.0 on every other run (the binding runs, where TARGET_MEAN_EBU applies)."""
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
    """Issue 21's targets for PECC-cal, each with a key, its measured value and whether it is met (a value
    that could not be measured, NaN, is not met)."""
    if not summary_of_controller:
        return []
    s = summary_of_controller
    checks = [
        ('started_fastest', 'drives the fastest RD-feasible pair from the start where it fits the budget with '
         '%.0f %% to spare (share of those %d runs) at least %.2f'
         % (100 * FASTEST_FITS_MARGIN, s['fastest_fits_margin_runs'], TARGET_STARTED_FASTEST_RATE),
         s['started_fastest_rate_margin'], s['started_fastest_rate_margin'] >= TARGET_STARTED_FASTEST_RATE),
        ('ebu_binding', 'mean EBU over the %d binding runs (feasible, the fastest pair does not fit) at least %.2f'
         % (s['binding_runs'], TARGET_MEAN_EBU), s['mean_ebu_binding'], s['mean_ebu_binding'] >= TARGET_MEAN_EBU),
        ('overrun', 'overrun (EBU > %.2f) in at most %.0f %% of runs with a feasible budget'
         % (OVERRUN_EBU, 100 * TARGET_OVERRUN_RATE), s['overrun_rate_feasible'],
         s['overrun_rate_feasible'] <= TARGET_OVERRUN_RATE),
        ('max_ebu', 'no run with a feasible budget above EBU %.2f (largest EBU)' % TARGET_MAX_EBU,
         s['max_ebu_feasible'], s['max_ebu_feasible'] <= TARGET_MAX_EBU),
        ('time_oracle', 'mean travel time / the constant-pair oracle\'s at most %.3f' % TARGET_ORACLE_TIME_RATIO,
         s['mean_time_ratio_oracle'], s['mean_time_ratio_oracle'] <= TARGET_ORACLE_TIME_RATIO),
        ('time_dynamic_oracle', 'mean travel time / the dynamic oracle\'s at most %.2f'
         % TARGET_DYNAMIC_ORACLE_TIME_RATIO, s['mean_time_ratio_dynamic_oracle'],
         s['mean_time_ratio_dynamic_oracle'] <= TARGET_DYNAMIC_ORACLE_TIME_RATIO),
    ]
    return [{'key': key, 'target': name, 'measured': float(value), 'met': bool(met and math.isfinite(value))}
            for key, name, value, met in checks]
