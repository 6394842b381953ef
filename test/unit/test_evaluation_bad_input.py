"""pecc_evaluate: an unusable --out or profile is refused before the grid runs (one line, exit 2); runs
that did not reach the goal are counted and said; Ctrl-C writes what finished, marked partial (exit 130)."""
import io
import json
import os
import signal
import subprocess
import sys
import threading
import time

import pytest

from pecc_ros1.evaluation import cli, report
from test_evaluation_fakes import FakeBackend, FakeSim, fake_profile

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), '..', '..'))
UNIT = os.path.dirname(os.path.abspath(__file__))
GRID = ['--routes', 'A', '--rd-des', '0.31', '--seeds', '3', '--quiet', '--no-plots']


class UnusedBackend(FakeBackend):
    def make_sim(self, route, seed, f_hz, s_max_mps):
        raise AssertionError('the grid ran although its inputs are unusable')


class NeverArrives(FakeSim):
    @property
    def succeeded(self):
        return False


class FailingBackend(FakeBackend):
    def make_sim(self, route, seed, f_hz, s_max_mps):
        return NeverArrives(route, seed, f_hz, s_max_mps)


class InterruptingBackend(FakeBackend):
    """Ctrl-C (as KeyboardInterrupt) when seed's EE run starts: in process, as with --jobs 1."""

    def __init__(self, seed):
        FakeBackend.__init__(self)
        self.seed = seed

    def make_sim(self, route, seed, f_hz, s_max_mps):
        if seed == self.seed:
            raise KeyboardInterrupt()
        return FakeBackend.make_sim(self, route, seed, f_hz, s_max_mps)


class BlockingBackend(FakeBackend):
    """seed's sim never comes: it leaves a marker file and blocks (a run that takes too long)."""

    def __init__(self, seed, marker):
        FakeBackend.__init__(self)
        self.seed = seed
        self.marker = marker

    def make_sim(self, route, seed, f_hz, s_max_mps):
        if seed == self.seed:
            io.open(self.marker, 'w').close()
            threading.Event().wait(120.0)
        return FakeBackend.make_sim(self, route, seed, f_hz, s_max_mps)


@pytest.fixture
def profile_csv(tmp_path):
    path = str(tmp_path / 'fake_profile.csv')
    fake_profile().write_csv(path)
    return path


def one_error_line(capsys):
    err = capsys.readouterr().err
    assert err.count('\n') == 1 and err.startswith('pecc_evaluate: error: ') and 'Traceback' not in err, err
    return err[len('pecc_evaluate: error: '):-1]


def test_out_is_a_file(tmp_path, capsys, profile_csv):
    out = tmp_path / 'taken'
    out.write_text('x')
    assert cli.main(['--out', str(out), '--profile', profile_csv] + GRID, backend=UnusedBackend()) == 2
    assert one_error_line(capsys) == '%s: --out: exists and is not a directory' % out


@pytest.mark.parametrize('out', ['/proc/pecc_evaluate_out', '/proc/self/pecc_evaluate_out/x'])
def test_out_under_proc(capsys, profile_csv, out):
    assert cli.main(['--out', out, '--profile', profile_csv] + GRID, backend=UnusedBackend()) == 2
    assert one_error_line(capsys).startswith('%s: --out: cannot write the outputs there: ' % out)


def test_out_is_created_before_the_grid(tmp_path, profile_csv):
    out = tmp_path / 'new' / 'eval'
    assert cli.main(['--out', str(out), '--profile', profile_csv] + GRID, backend=FakeBackend()) == 0
    assert (out / report.SUMMARY_JSON).is_file()


def test_a_khz_profile_is_refused_before_the_grid(tmp_path, capsys):
    khz = tmp_path / 'khz.csv'
    khz.write_text('f_hz,s_max,power_w,rd_m\n1113600,0.4,10,0.1\n2265600,0.4,14,0.05\n')
    assert cli.main(['--out', str(tmp_path / 'out'), '--profile', str(khz)] + GRID, backend=UnusedBackend()) == 2
    assert one_error_line(capsys).startswith('%s:2: f_hz: 1.1136e+06 Hz is outside the plausible range' % khz)


def test_runs_that_never_arrive_are_counted_said_and_exit_1(tmp_path, capsys, profile_csv):
    out = tmp_path / 'out'
    assert cli.main(['--out', str(out), '--profile', profile_csv] + GRID, backend=FailingBackend()) == 1
    captured = capsys.readouterr()
    assert 'pecc_evaluate: EE: 9 of 9 runs did not reach the goal; its RTT and EBU include them\n' in captured.err
    assert 'pecc_evaluate: error: a controller reached the goal in no run' in captured.err
    assert '(9 runs, 9 failed)' in captured.out
    summary = json.load(io.open(str(out / report.SUMMARY_JSON), encoding='utf-8'))
    assert summary['controllers']['PECC-0']['succeeded'] == 0 and summary['partial'] is False
    text = io.open(str(out / report.REPORT_MD), encoding='utf-8').read()
    assert '**Runs that did not reach the goal: EE 9 of 9, PECC-0 9 of 9' in text


def test_ctrl_c_in_process_writes_what_finished_marked_partial(tmp_path, capsys, profile_csv):
    out = tmp_path / 'out'
    code = cli.main(['--out', str(out), '--profile', profile_csv, '--jobs', '1'] + GRID,
                    backend=InterruptingBackend(seed=2))
    assert code == 130
    summary = json.load(io.open(str(out / report.SUMMARY_JSON), encoding='utf-8'))
    assert summary['partial'] is True
    assert summary['controllers']['EE']['runs'] == 2 * 3  # seeds 0 and 1 finished, x 3 budgets
    assert list(summary['controllers']) == ['EE']  # the controllers' runs had not started
    text = io.open(str(out / report.REPORT_MD), encoding='utf-8').read()
    assert '**Partial: the grid was interrupted (Ctrl-C); only the 6 runs that finished are here' in text
    assert 'marked partial' in capsys.readouterr().err


def start_in_session(argv, log_dir, **popen_options):
    """A child process in a session of its own (a terminal's process group), its output in files: a pipe
    would also wait for any grandchild that inherited it."""
    stdout = io.open(os.path.join(log_dir, 'stdout.txt'), 'w')
    stderr = io.open(os.path.join(log_dir, 'stderr.txt'), 'w')
    process = subprocess.Popen(argv, stdout=stdout, stderr=stderr, universal_newlines=True, start_new_session=True,
                               **popen_options)
    process.stderr_path = stderr.name
    return process


def interrupt_once_blocked(process, marker, out, timeout_s):
    """Ctrl-C to a pecc_evaluate process (its whole process group, as a terminal sends it) once a run
    has blocked at marker; checks the exit, the one-line message, that no process of the group is left,
    and the partial mark; returns the summary it wrote."""
    deadline = time.time() + timeout_s
    while not os.path.exists(marker) and process.poll() is None and time.time() < deadline:
        time.sleep(0.02)
    assert os.path.exists(marker), (process.poll(), _output(process))
    group = [pid for pid in _group_pids(process.pid) if pid != process.pid]
    os.killpg(process.pid, signal.SIGINT)
    try:
        process.wait(timeout_s)
    except subprocess.TimeoutExpired:
        left = _group_pids(process.pid)
        os.killpg(process.pid, signal.SIGKILL)
        raise AssertionError('pecc_evaluate still running %.0f s after Ctrl-C; its children %s; %s'
                             % (timeout_s, left, _output(process)))
    stderr = _output(process)
    assert process.returncode == 130, stderr
    assert 'Traceback' not in stderr and 'KeyboardInterrupt' not in stderr, stderr
    assert 'pecc_evaluate: interrupted: the runs that finished are in %s, marked partial' % out in stderr
    alive = _wait_gone(group, 20.0)
    for pid in alive:
        os.kill(pid, signal.SIGKILL)
    assert not alive, 'worker processes left 20 s after pecc_evaluate ended: %s' % alive
    summary = json.load(io.open(os.path.join(out, report.SUMMARY_JSON), encoding='utf-8'))
    assert summary['partial'] is True
    return summary


def _group_pids(group_id):
    """The live processes of a process group (Linux /proc; zombies, which hold nothing, left out)."""
    pids = []
    for entry in os.listdir('/proc'):
        if not entry.isdigit():
            continue
        try:
            with io.open('/proc/%s/stat' % entry) as stream:
                fields = stream.read().rsplit(')', 1)[1].split()
        except (IOError, OSError):
            continue
        if int(fields[2]) == group_id and fields[0] != 'Z':
            pids.append(int(entry))
    return pids


def _wait_gone(pids, timeout_s):
    """The pids still alive after waiting up to timeout_s for them to end."""
    deadline = time.time() + timeout_s
    alive = list(pids)
    while alive and time.time() < deadline:
        time.sleep(0.1)
        alive = [pid for pid in alive if pid in _group_pids(_group_of(pid))]
    return alive


def _group_of(pid):
    try:
        return os.getpgid(pid)
    except OSError:
        return -1


def _output(process):
    with io.open(process.stderr_path) as stream:
        return stream.read()


def test_ctrl_c_stops_the_worker_processes_and_writes_what_finished(tmp_path, profile_csv):
    out, marker = str(tmp_path / 'out'), str(tmp_path / 'blocked')
    # Ctrl-C's handler by name: a process started from a background job inherits SIGINT ignored.
    code = ('import signal, sys; signal.signal(signal.SIGINT, signal.default_int_handler)\n'
            'sys.path[:0] = [%r, %r]\n'
            'from test_evaluation_bad_input import BlockingBackend\n'
            'from pecc_ros1.evaluation import cli\n'
            'sys.exit(cli.main(sys.argv[1:], backend=BlockingBackend(2, %r)))\n' % (UNIT, ROOT, marker))
    process = start_in_session([sys.executable, '-c', code, '--out', out, '--profile', profile_csv, '--jobs', '2']
                               + GRID, str(tmp_path))
    summary = interrupt_once_blocked(process, marker, out, 60.0)
    # Seeds 0 and 1 finished before seed 2 blocked; whether their results had reached the parent when
    # the signal came is the pool's timing: what is written is what had arrived, never more.
    assert summary['controllers'].get('EE', {}).get('runs', 0) in (0, 3, 6)
