"""Runs through ROS compared with the in-process runs of the same setups.

pecc_ros1.ros.tools.ros_eval drives some setups end to end through ROS (sim_agr + pecc_node + a master of their
own) and makes rows with the keys of grid.run_rows() (at least controller, route, rd_des_m, budget_level,
seed, duration_s, energy_j, ebu); compare_runs() sets them against their in-process twins (pecc_evaluate
--through-ros N does both). This module is ROS-free.
"""
import collections
import math
from typing import Dict, List, Mapping, Sequence, Tuple

KEY_FIELDS = ('controller', 'route', 'rd_des_m', 'budget_level', 'seed')
COMPARED_FIELDS = ('duration_s', 'energy_j', 'ebu')


def _key(row):
    # type: (Mapping) -> Tuple
    return tuple(row[name] for name in KEY_FIELDS)


def _relative(a, b):
    # type: (float, float) -> float
    return (b - a) / a if a != 0.0 else math.nan


def compare_runs(in_process_rows, ros_rows, fields=COMPARED_FIELDS):
    # type: (Sequence[Mapping], Sequence[Mapping], Sequence[str]) -> Dict[str, object]
    """Per ROS run, the relative difference (ros - in_process) / in_process of each field, and per field
    the mean and the largest absolute relative difference. ROS runs with no in-process twin are listed."""
    by_key = dict((_key(row), row) for row in in_process_rows)
    pairs = []
    unmatched = []
    for row in ros_rows:
        twin = by_key.get(_key(row))
        if twin is None:
            unmatched.append(_key(row))
            continue
        difference = collections.OrderedDict((name, value) for name, value in zip(KEY_FIELDS, _key(row)))
        for field in fields:
            difference[field + '_in_process'] = float(twin[field])
            difference[field + '_ros'] = float(row[field])
            difference[field + '_rel_diff'] = _relative(float(twin[field]), float(row[field]))
        pairs.append(difference)
    overall = collections.OrderedDict()
    for field in fields:
        diffs = [abs(p[field + '_rel_diff']) for p in pairs if math.isfinite(p[field + '_rel_diff'])]
        overall[field] = {'mean_abs_rel_diff': sum(diffs) / len(diffs) if diffs else math.nan,
                          'max_abs_rel_diff': max(diffs) if diffs else math.nan}
    return {'compared': len(pairs), 'unmatched': unmatched, 'fields': overall, 'runs': pairs}


def comparison_markdown(comparison):
    # type: (Mapping) -> List[str]
    """A short report section for compare_runs()'s result."""
    lines = ['%d run(s) through ROS compared with their in-process twins (%d without a twin).'
             % (comparison['compared'], len(comparison['unmatched'])), '',
             '| field | mean abs. rel. difference | max abs. rel. difference |', '|---|---|---|']
    for field, values in comparison['fields'].items():
        lines.append('| %s | %.4f | %.4f |' % (field, values['mean_abs_rel_diff'], values['max_abs_rel_diff']))
    return lines
