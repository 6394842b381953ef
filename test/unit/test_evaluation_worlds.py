"""Worlds: --sim-param and --worlds parsing, the shipped world files, a world reaching the simulator,
and the report with a section per world."""
import collections
import csv
import glob
import io
import json
import os

import pytest

from pecc_ros1.evaluation import cli, grid, worlds
from pecc_ros1.evaluation.backend import SimBackend
from pecc_ros1.evaluation.runner import carried_power_ratio, run_task
from pecc_ros1.policy import Settings
from pecc_ros1.profile import Profile
from pecc_ros1.sim.params import SimParams

from test_evaluation_fakes import FakeBackend, fake_profile

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
WORLD_FILES = sorted(glob.glob(os.path.join(REPO, 'config', 'worlds', '*.yaml')))


@pytest.mark.parametrize('text, expected', [
    ('mass_kg=30', ('mass_kg', 30.0)), ('camera_w = 4.5', ('camera_w', 4.5)),
    ('static_rail_w=[[CPU, 0], [SOC, 2.0]]', ('static_rail_w', (('CPU', 0.0), ('SOC', 2.0)))),
])
def test_sim_param_values_take_the_type_of_the_default(text, expected):
    name, value = worlds.parse_sim_param(text)
    assert (name, value) == expected
    assert type(value) is type(expected[1])


@pytest.mark.parametrize('text', ['mass=30', 'mass_kg', 'mass_kg=', 'mass_kg=heavy', 'mass_kg=.nan',
                                  'mass_kg=true', 'watchdog_release_s=5'])
def test_bad_sim_params_are_refused(text):
    with pytest.raises(worlds.WorldError):
        worlds.sim_overrides([text])


@pytest.mark.parametrize('flags', [['--sim-param', 'no_such_field=1'], ['--sim-param', 'mass_kg'],
                                   ['--worlds', '/nonexistent/worlds.yaml'], ['--scheduler', 'local:0'],
                                   ['--scheduler', 'local'], ['--through-ros', '1', '--sim-param', 'mass_kg=30']])
def test_the_cli_refuses_them_with_exit_2(flags, tmp_path, capsys):
    with pytest.raises(SystemExit) as exit_info:
        cli.parse(['--out', str(tmp_path)] + flags)
    assert exit_info.value.code == 2
    assert 'pecc_evaluate: error' in capsys.readouterr().err


def test_sim_params_apply_on_top_of_every_world(tmp_path):
    path = tmp_path / 'w.yaml'
    path.write_text(u'worlds:\n  a: {set: {mass_kg: 30.0}}\n  b: {scale: {camera_w: 2.0}}\n')
    chosen = worlds.worlds_from_args(str(path), ['lidar_w=3.0', 'mass_kg=31'])
    assert [w.name for w in chosen] == ['a', 'b']
    assert chosen[0].overrides == {'lidar_w': 3.0, 'mass_kg': 31.0}
    assert chosen[1].overrides == {'camera_w': 2.0 * SimParams.camera_w, 'lidar_w': 3.0, 'mass_kg': 31.0}
    assert worlds.worlds_from_args(None, []) [0].overrides == {}


@pytest.mark.parametrize('text', [u'', u'worlds: []\n', u'worlds:\n  a: {sett: {mass_kg: 1}}\n',
                                  u'worlds:\n  a: {scale: {static_rail_w: 2}}\n',
                                  u'worlds:\n  a: {set: {mass_kg: 30}, scale: {mass_kg: 2}}\n',
                                  u'worlds:\n  "a b": {}\n', u'worlds:\n  a: {set: {mass_kg: -1}}\n'])
def test_bad_world_files_are_refused(text, tmp_path):
    path = tmp_path / 'w.yaml'
    path.write_text(text)
    with pytest.raises(worlds.WorldError):
        worlds.load_worlds(str(path))


def test_the_shipped_worlds_load_and_differ_from_the_profiled_robot():
    assert len(WORLD_FILES) >= 2
    names = []
    for path in WORLD_FILES:
        for world in worlds.load_worlds(path):
            names.append(world.name)
            assert world.description
            assert world.name == 'nominal' or world.overrides, world.name
            world.params()
    assert len(names) == len(set(names))
    assert {'heavy_payload', 'rough_floor', 'hot_cpu', 'sensor_draw'} <= set(names)


def test_motor_and_compute_terms_are_off_by_20_to_50_percent():
    off = worlds.load_worlds(os.path.join(REPO, 'config', 'worlds', 'profile_off.yaml'))
    assert any(w.overrides.get('motor_energized_w', 9.0) > 9.0 for w in off)
    assert any(w.overrides.get('motor_energized_w', 9.0) < 9.0 for w in off)
    assert any(w.overrides.get('clock_w_per_ghz_v2', 8.3) > 8.3 for w in off)
    assert any(w.overrides.get('clock_w_per_ghz_v2', 8.3) < 8.3 for w in off)
    for world in off:
        for name, value in world.overrides.items():
            change = abs(value / getattr(SimParams, name) - 1.0)
            assert 0.2 - 1e-9 <= change <= 0.5 + 1e-9, (world.name, name)


def test_a_world_reaches_the_simulated_robot():
    # The same EE run with a camera drawing 2 W more: the same path and time, 2 W x the time more energy.
    profile = Profile.from_csv(cli.default_profile_path())
    settings = Settings(mode='ee', rd_des_m=0.5)
    nominal = run_task(SimBackend(), 'RS', 0, profile, settings, 1e9)
    hungry = run_task(worlds.World('hungry', {'camera_w': SimParams.camera_w + 2.0}).backend(), 'RS', 0,
                      profile, settings, 1e9)
    assert hungry.duration_s == pytest.approx(nominal.duration_s, rel=1e-9)
    assert hungry.energy_j - nominal.energy_j == pytest.approx(2.0 * nominal.duration_s, rel=0.01)


def test_a_dearer_robot_s_second_task_starts_from_what_its_first_measured():
    # Every power term +20 %: PECC-cal's first task learns about 1.2 and carries it; the second task,
    # started from it, takes a slower first pair than a first task does on the same budget.
    profile = Profile.from_csv(cli.default_profile_path())
    scale = dict((name, getattr(SimParams, name) * 1.2) for name in (
        'motor_energized_w', 'clock_w_per_ghz_v2', 'activity_w_per_ghz_v2', 'cpu_leakage_w_per_v2', 'lidar_w',
        'camera_w'))
    backend = worlds.World('dearer', scale).backend()
    settings = Settings(mode='pecc_cal', rd_des_m=0.5)
    carried = carried_power_ratio(backend, 'PT', 99, profile, settings, 4000.0)
    assert 1.1 < carried < 1.25
    assert carried_power_ratio(SimBackend(), 'PT', 99, profile, settings, 4000.0) == pytest.approx(1.0, abs=0.02)
    budget_j = 1.2 * run_task(SimBackend(), 'RS', 0, profile, Settings(mode='ee', rd_des_m=0.5), 1e9).energy_j
    first = run_task(backend, 'RS', 0, profile, settings, budget_j)
    second = run_task(backend, 'RS', 0, profile, settings, budget_j, power_ratio_prior=carried)
    assert second.first_s_max_mps < first.first_s_max_mps


@pytest.fixture(scope='module')
def two_worlds(tmp_path_factory):
    pytest.importorskip('matplotlib', reason='matplotlib draws the plots: a development-machine package')
    spec = grid.GridSpec(routes=('A',), rd_des_m=(0.31,), budget_factors=(1.0, 1.3), seeds=2,
                         controllers=('ee', 'pecc0', 'pecc_delta', 'pecc_cal'))
    backends = collections.OrderedDict([('first', FakeBackend()), ('second', FakeBackend())])
    results = grid.run_worlds(spec, fake_profile(), backends, jobs=1)
    out = tmp_path_factory.mktemp('worlds')
    worlds.write_outputs(results, str(out), plots=True)
    return results, out


def test_every_world_has_its_own_outputs_and_a_report_section(two_worlds):
    results, out = two_worlds
    assert list(results) == ['first', 'second']
    text = io.open(str(out / 'report.md'), encoding='utf-8').read()
    for name in ('first', 'second'):
        assert '## World %s' % name in text and '(%s/vs_oracle.png)' % name in text
        with open(str(out / name / 'vs_oracle.png'), 'rb') as stream:
            assert stream.read(4) == b'\x89PNG'
        assert '## World %s' % name in io.open(str(out / name / 'report.md'), encoding='utf-8').read()
    for label in ('EE', 'PECC-0', 'PECC-10', 'PECC-cal'):
        assert '%s t/oracle' % label in text
    document = json.load(io.open(str(out / 'summary.json'), encoding='utf-8'))
    assert list(document['worlds']) == ['first', 'second']
    with io.open(str(out / 'runs.csv'), encoding='utf-8') as stream:
        rows = list(csv.DictReader(stream))
    assert len(rows) == 2 * len(results['first'].rows)
    assert {row['world'] for row in rows} == {'first', 'second'}


def test_the_oracle_table_compares_on_feasible_seeds_only(two_worlds):
    result = two_worlds[0]['first']
    table = worlds.oracle_table(result)
    for (route, level, rd), cells in table.items():
        rows = [r for r in result.rows if r['controller'] == 'PECC-cal' and r['feasible']
                and (r['route'], r['budget_level'], r['rd_des_m']) == (route, level, rd)]
        assert cells['PECC-cal']['runs'] == len(rows) == cells['oracle']['runs']
        assert cells['PECC-cal']['time_ratio'] == pytest.approx(
            sum(r['duration_s'] / r['oracle_duration_s'] for r in rows) / len(rows))


def test_a_fake_backend_cannot_take_worlds(tmp_path):
    profile = tmp_path / 'p.csv'
    fake_profile().write_csv(str(profile))
    code = cli.main(['--out', str(tmp_path), '--profile', str(profile), '--routes', 'A', '--seeds', '1',
                     '--sim-param', 'mass_kg=30', '--quiet', '--jobs', '1'], backend=FakeBackend())
    assert code == 2


def test_the_tuning_section_names_the_seeds_and_flags_an_overlap():
    record = {'method': 'grid search', 'tuning_grid': {'seeds': [100, 101, 102], 'setups': 'PT x 0.5 x 1.0'},
              'search_space': {'TAIL_Z': [0.25, 0.75]}, 'chosen': {'TAIL_Z': 0.25}, 'command': 'tune'}
    apart = worlds.tuning_markdown(grid.GridSpec(seeds=5), record)
    assert 'Tuned on seeds 100..102' in ' '.join(apart) and 'none of them tuned on' in ' '.join(apart)
    assert '| TAIL_Z | 0.25, 0.75 | 0.25 |' in apart
    overlapping = worlds.tuning_markdown(grid.GridSpec(seeds=5, seed_offset=99), record)
    assert '**overlapping the tuning seeds [100, 101, 102]**' in ' '.join(overlapping)
    assert worlds.tuning_markdown(grid.GridSpec(seeds=5), {}) == []


@pytest.mark.parametrize('record', [
    {'method': 'grid search', 'tuning_grid': {'seeds': '100-135', 'setups': 'PT'}, 'search_space': {}, 'chosen': {}},
    {'method': 'grid search', 'tuning_grid': {'seeds': [100], 'setups': 'PT'}, 'search_space': {'TAIL_Z': [1]},
     'chosen': {}},
    ['not', 'a', 'mapping'],
])
def test_a_tuning_record_that_cannot_be_read_is_named_not_raised(record):
    lines = worlds.tuning_markdown(grid.GridSpec(seeds=5), record)
    assert lines[0] == '## PECC-cal tuning'
    assert 'config/pecc_cal_tuning.yaml cannot be read' in lines[-1]


def test_a_tuning_file_that_is_not_yaml_is_named_not_raised(monkeypatch, tmp_path):
    bad = tmp_path / 'tuning.yaml'
    bad.write_text('method: [unclosed\n')
    read = worlds.tuning_record
    monkeypatch.setattr(worlds, 'tuning_record', lambda: read(str(bad)))
    lines = worlds.tuning_markdown(grid.GridSpec(seeds=5))
    assert 'cannot be read' in lines[-1]


def test_the_shipped_tuning_record_lists_every_tuned_constant():
    # report.md prints this record as what PECC-cal runs with: every constant, at the code's value.
    from pecc_ros1.policy import CalibratedPolicy
    record = worlds.tuning_record()
    assert record is not None
    assert set(record['chosen']) == set(record['search_space']) == set(CalibratedPolicy.TUNABLES)
    for name, value in record['chosen'].items():
        assert getattr(CalibratedPolicy, name) == value, name
        assert value in record['search_space'][name]
