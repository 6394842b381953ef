#!/usr/bin/env python3
"""Wall time of the default evaluation grid (3 routes x 3 RD_des x 3 budgets x 25 seeds, EE, PECC-0,
PECC-10, PECC-cal, the oracle included), run here and now, or read from a finished pecc_evaluate run.

    .venv/bin/python bench/evaluation_wall_time.py [--jobs N] [--out DIR] [pecc_evaluate flags...]
    .venv/bin/python bench/evaluation_wall_time.py --from-summary DIR/summary.json

The first form runs pecc_evaluate in this process (outputs in --out, a temporary directory by default)
and prints the wall time it measured: process start to the last file written. The second prints the
grid's wall time that a pecc_evaluate run recorded in its summary.json (the grid only, outputs not
included), saying so. Target (issue 6): under 15 minutes on this 2-core machine.
"""
import argparse
import io
import json
import os
import shutil
import sys
import tempfile
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..'))
from pecc_ros1.evaluation import cli  # noqa: E402

TARGET_S = 15 * 60.0


def verdict(wall_s):
    return '%.1f s (%.1f min): %s the 15 min target' % (
        wall_s, wall_s / 60.0, 'meets' if wall_s < TARGET_S else 'misses')


def from_summary(path):
    with io.open(path, encoding='utf-8') as stream:
        document = json.load(stream)
    grid = document['grid']
    runs = sum(summary['runs'] for summary in document['controllers'].values())
    print('from %s (grid of %d routes x %d RD_des x %d budgets x %d seeds, %d rows; measured by that run):'
          % (path, len(grid['routes']), len(grid['rd_des_m']), len(grid['budget_factors']), len(grid['seeds']), runs))
    print('grid wall time %s' % verdict(document['wall_time_s']))
    print('phases: %s' % ', '.join('%s %.1f s' % item for item in document['phase_wall_s'].items()))
    return 0


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0], add_help=True)
    parser.add_argument('--from-summary', help='print the wall time recorded in this summary.json instead')
    parser.add_argument('--out', help='where pecc_evaluate writes (default: a temporary directory, removed)')
    args, rest = parser.parse_known_args(argv)
    if args.from_summary:
        return from_summary(args.from_summary)
    out = args.out or tempfile.mkdtemp(prefix='pecc_eval_bench_')
    started = time.time()
    try:
        code = cli.main(['--out', out, '--quiet'] + rest)
        wall_s = time.time() - started
        print('measured now: pecc_evaluate %s, start to last file: %s' % (' '.join(rest) or '(default grid)',
                                                                         verdict(wall_s)))
        if code == 0:
            from_summary(os.path.join(out, 'summary.json'))
        return code
    finally:
        if not args.out:
            shutil.rmtree(out, ignore_errors=True)


if __name__ == '__main__':
    sys.exit(main())
