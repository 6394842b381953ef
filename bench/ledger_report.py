#!/usr/bin/env python3
"""Wall time of pecc_ledger_report on a ledger of 10,000 tasks (the issue asks for a few seconds).

Writes a synthetic ledger (records shaped as TaskController writes them, five decisions each, a few
overruns and estimated shares) to a temporary directory, then times the table alone and the whole
report with its two PNGs.

    python3 bench/ledger_report.py [--tasks N]
"""
import argparse
import json
import os
import random
import shutil
import sys
import tempfile
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..'))

from pecc_ros1.ledger_report import main as report_main  # noqa: E402
from pecc_ros1.ledger_report import read_rows  # noqa: E402


def record(index, rng):
    distance_m = rng.uniform(20.0, 120.0)
    budget_j = distance_m * rng.uniform(18.0, 30.0)
    energy_j = budget_j * rng.uniform(0.8, 1.05)
    decisions = [{'f_hz': 1113600000.0, 's_max_mps': 0.8, 'power_w': 20.0, 'rd_m': 0.4, 'j_per_m': 25.0,
                  't_s': 10.0 * step, 'energy_consumed_j': 200.0 * step, 'remaining_distance_m': 50.0,
                  'travelled_m': 8.0 * step, 'redecision': step > 0} for step in range(5)]
    return {'task_id': 'task-%d' % index, 'mode': 'pecc_cal', 'budget_j': budget_j, 'energy_j': energy_j,
            'estimated_energy_j': energy_j * rng.choice((0.0, 0.0, 0.0, 0.2)), 'ebu': energy_j / budget_j,
            'duration_s': distance_m / 0.8, 'distance_m': distance_m, 'outcome': 'succeeded',
            'decisions': decisions, 'rails': {'VDD_IN': {'samples': 1000, 'rejected': 0}}}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--tasks', type=int, default=10000)
    args = parser.parse_args()
    rng = random.Random(1)
    work = tempfile.mkdtemp(prefix='pecc_ledger_bench_')
    path = os.path.join(work, 'ledger.jsonl')
    with open(path, 'w') as stream:
        for index in range(args.tasks):
            stream.write(json.dumps(record(index, rng), sort_keys=True) + '\n')
    size_mb = os.path.getsize(path) / 1e6
    start = time.perf_counter()
    rows, bad = read_rows(path)
    read_s = time.perf_counter() - start
    start = time.perf_counter()
    with open(os.devnull, 'w') as sink:
        stdout, sys.stdout = sys.stdout, sink
        try:
            status = report_main([path, '--out', os.path.join(work, 'report')])
        finally:
            sys.stdout = stdout
    total_s = time.perf_counter() - start
    shutil.rmtree(work)
    print('%d tasks (%.1f MB), %d bad line(s): read into rows %.2f s; whole report with plots %.2f s (exit %d)'
          % (len(rows), size_mb, len(bad), read_s, total_s, status))


if __name__ == '__main__':
    main()
