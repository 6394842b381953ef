#!/usr/bin/env python3
"""Wall time of the default evaluation grid (3 routes x 3 RD_des x 3 budgets x 25 seeds, EE, PECC-0,
PECC-10, PECC-cal, the oracle included), run here and now, or read from a finished pecc_evaluate run.

    .venv/bin/python bench/evaluation_wall_time.py [--jobs N] [--workers N] [--out DIR] [pecc_evaluate flags...]
    .venv/bin/python bench/evaluation_wall_time.py --from-summary DIR/summary.json

The first form runs pecc_evaluate in this process twice, one after the other: with --jobs N local worker
processes (default 2), then on a dask.distributed LocalCluster of --workers N (default 2; 0 skips it),
and prints both wall times (process start to the last file written), their ratio, and whether the two
runs' summaries are identical (they must be: same seeds). The second form prints the grid's wall time
that a pecc_evaluate run recorded in its summary.json (the grid only, outputs not included), saying
so. Target (issue 6): under 15 minutes on this 2-core machine.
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


def timed_run(flags, out):
    """(exit code, wall time [s], the summary.json document or None) of one pecc_evaluate run."""
    started = time.time()
    code = cli.main(['--out', out, '--quiet'] + flags)
    wall_s = time.time() - started
    document = None
    if code == 0:
        with io.open(os.path.join(out, 'summary.json'), encoding='utf-8') as stream:
            document = json.load(stream)
    return code, wall_s, document


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0], add_help=True)
    parser.add_argument('--from-summary', help='print the wall time recorded in this summary.json instead')
    parser.add_argument('--out', help='where pecc_evaluate writes (default: a temporary directory, removed)')
    parser.add_argument('--jobs', type=int, default=2, help='local worker processes of the first run')
    parser.add_argument('--workers', type=int, default=2, help='LocalCluster workers of the second run (0: skip)')
    args, rest = parser.parse_known_args(argv)
    if args.from_summary:
        return from_summary(args.from_summary)
    out = args.out or tempfile.mkdtemp(prefix='pecc_eval_bench_')
    what = ' '.join(rest) or '(default grid)'
    try:
        code, local_s, local_doc = timed_run(['--jobs', str(args.jobs)] + rest, os.path.join(out, 'local'))
        print('measured now: pecc_evaluate %s --jobs %d, start to last file: %s' % (what, args.jobs, verdict(local_s)))
        if code != 0 or args.workers < 1:
            return code
        code, dask_s, dask_doc = timed_run(['--scheduler', 'local:%d' % args.workers] + rest, os.path.join(out, 'dask'))
        print('measured now: pecc_evaluate %s --scheduler local:%d, start to last file (cluster start included): %s'
              % (what, args.workers, verdict(dask_s)))
        if code == 0:
            print('LocalCluster / --jobs wall time: %.2f; summaries identical: %s' % (
                dask_s / local_s, 'yes' if _figures(dask_doc) == _figures(local_doc) else 'NO'))
        return code
    finally:
        if not args.out:
            shutil.rmtree(out, ignore_errors=True)


def _figures(document):
    """What must not depend on the executor: summary.json without its wall times (one world or several)."""
    if isinstance(document, dict):
        return dict((key, _figures(value)) for key, value in document.items()
                    if key not in ('wall_time_s', 'phase_wall_s'))
    return document


if __name__ == '__main__':
    sys.exit(main())
