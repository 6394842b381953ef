"""The grid on a dask.distributed LocalCluster gives the same runs as the local worker processes; Ctrl-C
there writes what finished, marked partial."""
import collections
import io
import json
import os
import signal
import subprocess
import sys
import time

import pytest

from pecc_ros1.evaluation import grid, report
from pecc_ros1.evaluation.cluster import parse_scheduler
from pecc_ros1.evaluation.worlds import World
from pecc_ros1.profile import Profile

from test_evaluation_bad_input import GRID, ROOT, UNIT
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
    process = subprocess.Popen([sys.executable, '-c', code, '--out', out, '--profile', profile_csv,
                                '--scheduler', 'local:1'] + GRID, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               universal_newlines=True, start_new_session=True, env=environment)
    deadline = time.time() + 90.0
    while not os.path.exists(marker) and process.poll() is None and time.time() < deadline:
        time.sleep(0.02)
    assert os.path.exists(marker), process.communicate()
    os.killpg(process.pid, signal.SIGINT)  # as Ctrl-C does: the whole foreground group, workers included
    stdout, stderr = process.communicate(timeout=90)
    assert process.returncode == 130, stderr
    assert 'Traceback' not in stderr and 'KeyboardInterrupt' not in stderr, stderr
    assert 'pecc_evaluate: interrupted: the runs that finished are in %s, marked partial' % out in stderr
    summary = json.load(io.open(os.path.join(out, report.SUMMARY_JSON), encoding='utf-8'))
    assert summary['partial'] is True
    # What had come back when the signal came (seeds 0 and 1 may or may not have), never seed 2's.
    assert summary['controllers'].get('EE', {}).get('runs', 0) in (0, 3, 6)
    assert 'Partial: the grid was interrupted' in io.open(os.path.join(out, report.REPORT_MD), encoding='utf-8').read()
