#!/usr/bin/env python3
"""How close the task estimate (pecc_ros1.estimate, what ~estimate answers) comes to the driven runs.

On the simulated routes, with the reference profile: the estimate is made from the route's initial
plan length before the task, with the model's priors (no task in progress), as ~estimate answers
from make_plan's path. Then the task is driven in process (the evaluation runner: the same
TaskController as pecc_node) under ee, and under pecc_cal at budgets of EE's estimated energy x
each factor. Prints, per route and seed, estimate against the run, and the mean absolute error in %.

    python3 bench/estimate_accuracy.py [--routes PT QU RS] [--seeds 0 1 2] [--rd-des 0.5] [--factors 1.0 1.15 1.3]
"""
import argparse
import os
import statistics
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..'))

from pecc_ros1.estimate import estimate_task  # noqa: E402
from pecc_ros1.evaluation.backend import SimBackend  # noqa: E402
from pecc_ros1.evaluation.runner import run_task  # noqa: E402
from pecc_ros1.policy import Settings  # noqa: E402
from pecc_ros1.profile import REFERENCE_PROFILE, Profile  # noqa: E402
from pecc_ros1.sim.routes import KIND_BLOCKING, get_route, unknown_obstacles  # noqa: E402

PACKAGE = os.path.join(os.path.dirname(os.path.abspath(__file__)), '..')


def error_pct(estimate, measured):
    return 100.0 * (estimate - measured) / measured


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--routes', nargs='+', default=['PT', 'QU', 'RS'])
    parser.add_argument('--seeds', nargs='+', type=int, default=[0, 1, 2])
    parser.add_argument('--rd-des', type=float, default=0.5)
    parser.add_argument('--factors', nargs='+', type=float, default=[1.0, 1.15, 1.3])
    args = parser.parse_args()
    profile = Profile.from_csv(os.path.join(PACKAGE, REFERENCE_PROFILE))
    backend = SimBackend()
    errors = {}
    print('route seed  what            estimate   driven   error')
    for route in args.routes:
        length_m = get_route(route).length_m
        for seed in args.seeds:
            settings = Settings(mode='ee', rd_des_m=args.rd_des)
            estimate = estimate_task(profile, settings, length_m)
            ee = run_task(backend, route, seed, profile, settings, 1e9)
            rows = [('EE energy J', estimate.ee.energy_j, ee.energy_j),
                    ('EE time s', estimate.ee.time_s, ee.duration_s)]
            for factor in args.factors:
                budget_j = factor * estimate.ee.energy_j
                cal_settings = Settings(mode='pecc_cal', rd_des_m=args.rd_des)
                priced = estimate_task(profile, cal_settings, length_m, budget_j)
                run = run_task(backend, route, seed, profile, cal_settings, budget_j)
                rows.append(('cal x%.2f time s' % factor, priced.cal_time_s, run.duration_s))
                rows.append(('cal x%.2f EBU' % factor, priced.cal_ebu, run.energy_j / budget_j))
            blocked = any(obstacle.kind == KIND_BLOCKING for obstacle in unknown_obstacles(route, seed))
            for what, guess, driven in rows:
                errors.setdefault(what, []).append((blocked, abs(error_pct(guess, driven))))
                print('%-5s %4d  %-15s %9.2f %8.2f %+6.1f %%' % (route, seed, what, guess, driven,
                                                               error_pct(guess, driven)))
    print('mean |error| (max) over %d route x seed runs: all; without / with an obstacle blocking the path'
          % (len(args.routes) * len(args.seeds)))
    for what, values in errors.items():
        parts = [[error for _, error in values]] + [[e for b, e in values if b == flag] for flag in (False, True)]
        print('  %-16s' % what + '  '.join('%5.1f %% (%4.1f %%)' % (statistics.mean(part), max(part))
                                          if part else '  -' for part in parts))


if __name__ == '__main__':
    main()
