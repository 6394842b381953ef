"""pecc_ledger_report: pecc_node's task ledger as a table, two plots and the tasks to look at.

    rosrun pecc_ros1 pecc_ledger_report LEDGER --out DIR [--estimated-share-max 0.05] [--no-plots]

Writes DIR/tasks.csv (one row a task: budget, energy, EBU, time, distance, outcome, decisions, flags),
DIR/ebu_histogram.png and DIR/energy_vs_distance.png, and prints a summary: the overruns (EBU above 1)
and the tasks whose energy was largely estimated (a rail stale or silent) are flagged. An operator
reads a ledger that a crash or a hand edit may have damaged, so a bad line is reported by its line
number and skipped, and every failure is a one-line message, never a traceback. matplotlib (Agg) is
imported only when plots are written.

Exit status 0 with the report (bad lines included), 2 for a ledger or an output directory that
cannot be used.
"""
import argparse
import csv
import io
import math
import os
import sys
from typing import Dict, List, Optional, Sequence, Tuple

from pecc_ros1.ledger import _record as parse_ledger_line

TASKS_CSV = 'tasks.csv'
SUMMARY_TXT = 'summary.txt'
PLOT_FILES = ('ebu_histogram.png', 'energy_vs_distance.png')
COLUMNS = ('line', 'task_id', 'mode', 'budget_j', 'energy_j', 'ebu', 'duration_s', 'distance_m',
           'outcome', 'decisions', 'estimated_share', 'flags')
NUMBER_FIELDS = ('budget_j', 'energy_j', 'duration_s', 'distance_m', 'estimated_energy_j')
FLAG_OVERRUN = 'overrun'
FLAG_ESTIMATED = 'estimated'
DEFAULT_ESTIMATED_SHARE_MAX = 0.05
LISTED_MAX = 20  # flagged tasks and bad lines printed one by one; the rest are counted


class Row(object):
    """One task of the ledger, with the line it came from and its flags."""
    __slots__ = COLUMNS

    def __init__(self, line, task_id, mode, budget_j, energy_j, ebu, duration_s, distance_m, outcome, decisions,
                 estimated_share, flags):
        # type: (int, str, str, Optional[float], float, Optional[float], Optional[float], Optional[float], str, int, Optional[float], List[str]) -> None
        self.line = line
        self.task_id = task_id
        self.mode = mode
        self.budget_j = budget_j
        self.energy_j = energy_j
        self.ebu = ebu
        self.duration_s = duration_s
        self.distance_m = distance_m
        self.outcome = outcome
        self.decisions = decisions
        self.estimated_share = estimated_share
        self.flags = flags

    def as_list(self):
        # type: () -> List
        return [_cell(getattr(self, name)) for name in COLUMNS]


def _cell(value):
    if value is None:
        return ''
    if isinstance(value, float):
        return '%.6g' % value
    if isinstance(value, (list, tuple)):
        return ';'.join(value)
    return value


def _number(record, name):
    # type: (Dict, str) -> Optional[float]
    """record[name] as a finite float, None when absent or null; ValueError for anything else."""
    value = record.get(name)
    if value is None:
        return None
    try:
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise ValueError
        return float(value)
    except (ValueError, OverflowError):
        raise ValueError('%s is not a finite number: %s' % (name, _short(value)))


def _short(value):
    # type: (object) -> str
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + '...'


def _finite_or_none(value):
    # type: (float) -> Optional[float]
    return value if math.isfinite(value) else None


def task_row(line_number, record, estimated_share_max):
    # type: (int, Dict, float) -> Row
    """The report row of one ledger record; ValueError saying what is wrong with it."""
    numbers = {name: _number(record, name) for name in NUMBER_FIELDS}
    if numbers['energy_j'] is None:
        raise ValueError('no energy_j')
    decisions = record.get('decisions')
    if decisions is not None and not isinstance(decisions, list):
        raise ValueError('decisions is not a list: %s' % _short(decisions))
    budget_j, energy_j = numbers['budget_j'], numbers['energy_j']
    ebu = _finite_or_none(energy_j / budget_j) if budget_j else None
    share = None
    if numbers['estimated_energy_j'] is not None and energy_j > 0.0:
        share = _finite_or_none(numbers['estimated_energy_j'] / energy_j)
    flags = []
    if ebu is not None and ebu > 1.0:
        flags.append(FLAG_OVERRUN)
    if share is not None and share > estimated_share_max:
        flags.append(FLAG_ESTIMATED)
    return Row(line=line_number, task_id=str(record.get('task_id', '')), mode=str(record.get('mode', '')),
               budget_j=budget_j, energy_j=energy_j, ebu=ebu, duration_s=numbers['duration_s'],
               distance_m=numbers['distance_m'], outcome=str(record.get('outcome', '')),
               decisions=len(decisions or []), estimated_share=share, flags=flags)


def read_rows(path, estimated_share_max=DEFAULT_ESTIMATED_SHARE_MAX):
    # type: (str, float) -> Tuple[List[Row], List[Tuple[int, str]]]
    """The tasks of a ledger and its bad lines as (line number, what is wrong); IOError/OSError when
    the file cannot be read."""
    with io.open(path, 'rb') as stream:
        lines = stream.read().split(b'\n')
    rows, bad = [], []  # type: List[Row], List[Tuple[int, str]]
    for number, line in enumerate(lines, start=1):
        if not line.strip():
            continue
        try:
            rows.append(task_row(number, parse_ledger_line(line), estimated_share_max))
        except ValueError as error:
            bad.append((number, str(error)))
    return rows, bad


def write_table(rows, out_dir):
    # type: (Sequence[Row], str) -> str
    path = os.path.join(out_dir, TASKS_CSV)
    with io.open(path, 'w', encoding='utf-8', newline='') as stream:
        writer = csv.writer(stream)
        writer.writerow(COLUMNS)
        writer.writerows(row.as_list() for row in rows)
    return path


def summary_lines(path, rows, bad, estimated_share_max):
    # type: (str, Sequence[Row], Sequence[Tuple[int, str]], float) -> List[str]
    lines = ['%s: %d task(s), %d bad line(s) skipped' % (path, len(rows), len(bad))]
    ebus = sorted(row.ebu for row in rows if row.ebu is not None)
    if ebus:
        lines.append('EBU: median %.3f, max %.3f; energy %.1f J in all' % (
            ebus[len(ebus) // 2], ebus[-1], sum(row.energy_j for row in rows)))
    for flag, what in ((FLAG_OVERRUN, 'overrun (EBU > 1)'),
                       (FLAG_ESTIMATED, 'estimated energy above %.0f %%' % (100.0 * estimated_share_max))):
        flagged = [row for row in rows if flag in row.flags]
        lines.append('%d task(s) %s' % (len(flagged), what))
        for row in flagged[:LISTED_MAX]:
            lines.append('  line %d task %s: EBU %s, estimated share %s' % (
                row.line, row.task_id, _cell(row.ebu) or '-', _cell(row.estimated_share) or '-'))
        if len(flagged) > LISTED_MAX:
            lines.append('  ... and %d more (tasks.csv, column flags)' % (len(flagged) - LISTED_MAX))
    for number, problem in bad[:LISTED_MAX]:
        lines.append('%s:%d: skipped: %s' % (path, number, problem))
    if len(bad) > LISTED_MAX:
        lines.append('... and %d more bad line(s)' % (len(bad) - LISTED_MAX))
    return lines


def write_plots(rows, out_dir):
    # type: (Sequence[Row], str) -> List[str]
    import matplotlib
    matplotlib.use('Agg')
    from matplotlib import pyplot

    paths = [os.path.join(out_dir, name) for name in PLOT_FILES]
    ebus = [row.ebu for row in rows if row.ebu is not None]
    figure, axis = pyplot.subplots(figsize=(6.0, 3.6))
    axis.hist(ebus, bins=40, color='tab:blue')
    axis.axvline(1.0, color='tab:red', linewidth=0.8, linestyle='--', label='budget')
    axis.set_xlabel('EBU (energy / budget)')
    axis.set_ylabel('tasks')
    axis.legend(fontsize=7)
    figure.tight_layout()
    figure.savefig(paths[0], dpi=120)
    pyplot.close(figure)
    figure, axis = pyplot.subplots(figsize=(6.0, 3.6))
    for flagged, colour, label in ((False, 'tab:blue', 'within budget'), (True, 'tab:red', 'overrun')):
        chosen = [row for row in rows if row.distance_m is not None and (FLAG_OVERRUN in row.flags) == flagged]
        axis.scatter([row.distance_m for row in chosen], [row.energy_j for row in chosen], s=6,
                     color=colour, label='%s (%d)' % (label, len(chosen)))
    axis.set_xlabel('distance driven (m)')
    axis.set_ylabel('energy (J)')
    axis.legend(fontsize=7)
    figure.tight_layout()
    figure.savefig(paths[1], dpi=120)
    pyplot.close(figure)
    return paths


def build_parser():
    parser = argparse.ArgumentParser(prog='pecc_ledger_report',
                                     description="pecc_node's task ledger as a table, plots and flags.")
    parser.add_argument('ledger', help="pecc_node's ~ledger_path (JSON lines)")
    parser.add_argument('--out', required=True, help='directory for tasks.csv, summary.txt and the PNGs')
    parser.add_argument('--estimated-share-max', type=float, default=DEFAULT_ESTIMATED_SHARE_MAX,
                        help='flag a task whose estimated energy exceeds this share of its energy '
                             '(default %(default)g)')
    parser.add_argument('--no-plots', action='store_true', help='write the table and summary only')
    return parser


def report(args):
    # type: (argparse.Namespace) -> List[str]
    """Write the report; the summary lines. IOError/OSError for a file that cannot be read or written."""
    rows, bad = read_rows(args.ledger, args.estimated_share_max)
    if not os.path.isdir(args.out):
        os.makedirs(args.out)
    write_table(rows, args.out)
    lines = summary_lines(args.ledger, rows, bad, args.estimated_share_max)
    if not args.no_plots:
        try:
            write_plots(rows, args.out)
        except ImportError as error:
            lines.append('plots not written: %s (install python3-matplotlib)' % error)
        except Exception as error:  # noqa: BLE001  matplotlib fails on extreme values (1e308 J): table stands
            lines.append('plots not written: matplotlib: %s: %s' % (type(error).__name__, error))
    with io.open(os.path.join(args.out, SUMMARY_TXT), 'w', encoding='utf-8') as stream:
        stream.write(u'\n'.join(lines) + u'\n')
    return lines


def main(argv=None):
    args = build_parser().parse_args(argv)
    if not (math.isfinite(args.estimated_share_max) and args.estimated_share_max >= 0.0):
        sys.stderr.write('pecc_ledger_report: error: --estimated-share-max must be a number >= 0\n')
        return 2
    try:
        lines = report(args)
    except (IOError, OSError) as error:
        sys.stderr.write('pecc_ledger_report: error: %s: %s\n' % (
            getattr(error, 'filename', None) or args.ledger, error.strerror or error))
        return 2
    sys.stdout.write('\n'.join(lines) + '\n')
    return 0
