"""The grid on a dask.distributed LocalCluster gives the same runs as the local worker processes."""
import collections

import pytest

from pecc_ros1.evaluation import grid
from pecc_ros1.evaluation.cluster import parse_scheduler
from pecc_ros1.evaluation.worlds import World
from pecc_ros1.profile import Profile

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
