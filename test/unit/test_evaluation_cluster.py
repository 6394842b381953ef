"""The grid on a dask.distributed LocalCluster gives the same runs as the local worker processes; Ctrl-C
there writes what finished, marked partial."""
import collections
import io
import os
import subprocess
import sys
import time

import pytest

from pecc_ros1.evaluation import cli, grid, report
from pecc_ros1.evaluation.cluster import ClusterError, DaskExecutor, parse_scheduler
from pecc_ros1.evaluation.worlds import World
from pecc_ros1.profile import Profile

from test_evaluation_bad_input import GRID, ROOT, UNIT, interrupt_once_blocked, start_in_session
from test_evaluation_fakes import FakeBackend, fake_profile

pytest.importorskip('distributed')


@pytest.mark.parametrize('text, expected', [('local:2', (2, None)), ('local:12', (12, None)),
                                            ('tcp://10.0.0.5:8786', (None, 'tcp://10.0.0.5:8786')),
                                            ('scheduler-host:8786', (None, 'scheduler-host:8786'))])
def test_scheduler_addresses(text, expected):
    assert parse_scheduler(text) == expected


@pytest.mark.parametrize('text', ['local:0', 'local', 'local:x', 'local:-1', '', 'tcp://a b'])
def test_bad_scheduler_addresses(text):
    with pytest.raises(ValueError):
        parse_scheduler(text)


def _comparable(result):
    # Wall times differ; every run's figures must not.
    return [dict(row) for row in result.rows], result.budgets_j, result.summary


class _CountingBar(object):
    def __init__(self):
        self.updates = []
        self.closed = False

    def update(self, done):
        self.updates.append(done)

    def close(self):
        self.closed = True


@pytest.fixture(scope='module')
def cluster_executor():
    """One LocalCluster of 2 worker processes for the module's tests (it takes a few seconds to start)."""
    from pecc_ros1.evaluation.cluster import DaskExecutor
    executor = DaskExecutor('local:2', grid._init_worker, (None, {}, None))
    with executor:
        yield executor


def _run_on(executor, spec, profile, backends):
    return grid.run_worlds(spec, profile, backends, executor=executor)


def test_a_fake_grid_on_a_local_cluster_is_the_local_grid(cluster_executor):
    spec = grid.GridSpec(routes=('A',), rd_des_m=(0.31,), budget_factors=(1.0, 1.3), seeds=3, seed_offset=2)
    backends = collections.OrderedDict([('nominal', FakeBackend())])
    local = grid.run_worlds(spec, fake_profile(), backends, jobs=1)
    on_cluster = _run_on(cluster_executor, spec, fake_profile(), backends)
    assert _comparable(on_cluster['nominal']) == _comparable(local['nominal'])


def test_simulated_worlds_on_a_local_cluster_are_the_local_ones(cluster_executor):
    from pecc_ros1.evaluation.cli import default_profile_path
    profile = Profile.from_csv(default_profile_path())
    spec = grid.GridSpec(routes=('RS',), rd_des_m=(0.5,), budget_factors=(1.15,), seeds=1, seed_offset=7,
                         controllers=('pecc_cal',))
    worlds = (World('nominal'), World('heavy', {'mass_kg': 36.0}))
    backends = collections.OrderedDict((w.name, w.backend()) for w in worlds)
    local = grid.run_worlds(spec, profile, backends, jobs=1)
    on_cluster = _run_on(cluster_executor, spec, profile, backends)
    for name in backends:
        assert _comparable(on_cluster[name]) == _comparable(local[name])
    assert local['heavy'].rows[0]['energy_j'] != local['nominal'].rows[0]['energy_j']


def test_the_cluster_map_keeps_unit_order_and_advances_the_progress_bar(cluster_executor):
    cluster_executor.set_context((None, {}, None))
    bar = _CountingBar()
    units = list(range(20, 0, -1))
    assert cluster_executor.map(abs, units, bar) == units
    assert sorted(bar.updates) == list(range(1, 21)) and bar.closed


def test_run_grid_starts_and_closes_its_own_local_cluster():
    spec = grid.GridSpec(routes=('A',), rd_des_m=(0.31,), budget_factors=(1.0,), seeds=1, controllers=('pecc0',))
    local = grid.run_grid(spec, fake_profile(), backend=FakeBackend(), jobs=1)
    on_cluster = grid.run_grid(spec, fake_profile(), backend=FakeBackend(), scheduler='local:1')
    assert _comparable(on_cluster) == _comparable(local)


def test_ctrl_c_on_a_cluster_writes_what_finished_marked_partial(tmp_path):
    """As the local path does (test_evaluation_bad_input): a real SIGINT to the process group while a
    LocalCluster worker is stuck in a run; the workers ignore it, pecc_evaluate writes what came back."""
    profile_csv, out, marker = str(tmp_path / 'profile.csv'), str(tmp_path / 'out'), str(tmp_path / 'blocked')
    fake_profile().write_csv(profile_csv)
    code = ('import signal, sys; signal.signal(signal.SIGINT, signal.default_int_handler)\n'
            'from test_evaluation_bad_input import BlockingBackend\n'
            'from pecc_ros1.evaluation import cli\n'
            'sys.exit(cli.main(sys.argv[1:], backend=BlockingBackend(2, %r)))\n' % marker)
    environment = dict(os.environ, PYTHONPATH=os.pathsep.join([UNIT, ROOT]))
    process = start_in_session([sys.executable, '-c', code, '--out', out, '--profile', profile_csv,
                                '--scheduler', 'local:1'] + GRID, str(tmp_path), env=environment)
    summary = interrupt_once_blocked(process, marker, out, 90.0)  # the LocalCluster's workers get it too
    # What had come back when the signal came (seeds 0 and 1 may or may not have), never seed 2's.
    assert summary['controllers'].get('EE', {}).get('runs', 0) in (0, 3, 6)
    assert 'Partial: the grid was interrupted' in io.open(os.path.join(out, report.REPORT_MD), encoding='utf-8').read()


def _cli_on(tmp_path, scheduler):
    profile_csv = str(tmp_path / 'profile.csv')
    fake_profile().write_csv(profile_csv)
    return cli.main(['--out', str(tmp_path / 'out'), '--profile', profile_csv, '--scheduler', scheduler] + GRID,
                    backend=FakeBackend())


def test_a_scheduler_that_cannot_be_reached_is_one_line_and_exit_2(tmp_path, capsys):
    import dask
    with dask.config.set({'distributed.comm.timeouts.connect': '1s'}):
        assert _cli_on(tmp_path, 'tcp://127.0.0.1:1') == 2
    err = capsys.readouterr().err
    assert err.startswith('pecc_evaluate: error: --scheduler tcp://127.0.0.1:1: no scheduler reached')
    assert err.count('\n') == 1 and 'Traceback' not in err


def _free_port():
    import socket
    with socket.socket() as probe:
        probe.bind(('127.0.0.1', 0))
        return probe.getsockname()[1]


def _wait_for_line(log_path, text, timeout_s=60.0):
    """Until a dask process's log (its stderr, a file: a pipe left unread could block it) has text."""
    deadline = time.time() + timeout_s
    while time.time() < deadline:
        with io.open(log_path, encoding='utf-8', errors='replace') as stream:
            if text in stream.read():
                return
        time.sleep(0.1)
    raise AssertionError('no %r in %s' % (text, log_path))


def test_a_cluster_without_the_package_is_named_in_one_line(tmp_path, capsys):
    """The mistake docs/tools.md warns of: dask scheduler and worker started without the package on
    PYTHONPATH (and outside the checkout) cannot unpickle the grid."""
    dask_cli = os.path.join(os.path.dirname(sys.executable), 'dask')
    if not os.path.exists(dask_cli):
        pytest.skip('no dask command beside %s' % sys.executable)
    environment = dict((k, v) for k, v in os.environ.items() if k != 'PYTHONPATH')
    address = 'tcp://127.0.0.1:%d' % _free_port()
    started = []
    try:
        for name, arguments, ready in (
                ('scheduler', ['--port', address.rsplit(':', 1)[1], '--no-dashboard'], 'Scheduler at'),
                ('worker', [address, '--nthreads', '1', '--no-dashboard'], 'Starting established')):
            log_path = str(tmp_path / (name + '.log'))
            with open(log_path, 'w') as log:
                started.append(subprocess.Popen([dask_cli, name] + arguments, cwd=str(tmp_path), env=environment,
                                                stderr=log, stdout=subprocess.DEVNULL))
            _wait_for_line(log_path, ready)
        assert _cli_on(tmp_path, address) == 2
    finally:
        for process in reversed(started):
            process.terminate()
            process.wait(30)
    err = capsys.readouterr().err
    assert 'cannot import the package' in err and 'PYTHONPATH' in err, err
    assert err.count('\n') == 1 and 'Traceback' not in err, err


def test_other_errors_on_the_cluster_are_not_renamed():
    executor = DaskExecutor('local:1', grid._init_worker, (None, {}, None))
    error = ValueError('a bug in a run')
    assert executor._worker_error(error, 'running the grid') is error
    named = executor._worker_error(Exception('ModuleNotFoundError("No module named \'pecc_ros1\'")'), 'x')
    assert isinstance(named, ClusterError) and '--scheduler local: x failed' in str(named)
