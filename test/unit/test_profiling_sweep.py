"""The profiling sweep loop: grid, order, resume after a crash, skip finished runs, progress, errors."""
import io
import math

import pytest

from pecc_ros1.pair_grid import XAVIER_CARMEL_FREQUENCIES_KHZ
from pecc_ros1.profiling import cli, grid, sweep
from pecc_ros1.profiling.goals import Pose2D, load_route_goals
from pecc_ros1.profiling.recorder import RunRecorder
from pecc_ros1.profiling.sim_backend import SimSweepBackend
from pecc_ros1.sweep_log import SweepLog, SweepLogError, read_runs, run_key

XAVIER_HZ = [khz * 1000.0 for khz in XAVIER_CARMEL_FREQUENCIES_KHZ]


class Crash(Exception):
    """Stands for the process dying mid-run (power cut, kill -9 seen from inside)."""


class FakeBackend(object):
    """Records the calls; a run's measurements are a function of the pair, so rows can be checked."""

    def __init__(self, crash_at_call=None, fail_pairs=(), rails=('CPU', 'MOTORS'), route_name='loop',
                 available_hz=XAVIER_HZ):
        self.calls = []
        self.crash_at_call = crash_at_call
        self.fail_pairs = set(fail_pairs)
        self.rails = list(rails)
        self.route_name = route_name
        self.available_hz = available_hz
        self.closed = 0

    def available_frequencies_hz(self):
        return self.available_hz

    def rail_names(self):
        return list(self.rails)

    def run_pair(self, f_hz, s_max_mps, run_index):
        self.calls.append((f_hz, s_max_mps, run_index))
        if self.crash_at_call is not None and len(self.calls) == self.crash_at_call:
            raise Crash('died during run %r' % ((f_hz, s_max_mps, run_index),))
        succeeded = (f_hz, s_max_mps) not in self.fail_pairs
        power_w = 10.0 + f_hz / 1e9 + 5.0 * s_max_mps
        record = {'duration_s': 100.0 / s_max_mps, 'distance_m': 100.0, 'power_w': power_w,
                  'energy_j': power_w * 100.0 / s_max_mps, 'latency_mean_s': 0.4, 'latency_p95_s': 0.5,
                  'latency_max_s': 0.6, 'avg_speed_mps': 0.9 * s_max_mps, 'rd_m': 0.4 * s_max_mps,
                  'succeeded': succeeded}
        for rail in self.rails:
            record['power_%s_w' % rail] = power_w / len(self.rails)
        return record

    def close(self):
        self.closed += 1


def keys_of(points):
    return [run_key(*point) for point in points]


# ---------------------------------------------------------------------- the grid
def test_default_grid_is_the_xavier_frequencies_in_the_paper_window():
    f_hz_list = grid.frequencies_in_window(XAVIER_HZ)
    assert len(f_hz_list) == 16
    assert f_hz_list[0] == 1113600000.0 and f_hz_list[-1] == 2265600000.0
    assert f_hz_list == sorted(f_hz_list)


def test_window_with_no_available_frequency_is_an_error_naming_them():
    with pytest.raises(sweep.SweepError, match=r'no available frequency lies in 1\.11\.\.2\.27 GHz.*729600000'):
        grid.frequencies_in_window([652800000.0, 729600000.0])


def test_empty_grid_and_bad_runs_are_errors():
    with pytest.raises(sweep.SweepError, match='grid is empty'):
        grid.sweep_plan([], [0.4], 5)
    with pytest.raises(sweep.SweepError, match='grid is empty'):
        grid.sweep_plan([1.2e9], [], 5)
    with pytest.raises(sweep.SweepError, match='--runs must be at least 1'):
        grid.sweep_plan([1.2e9], [0.4], 0)


def test_speed_lists_and_ranges():
    assert grid.parse_speeds('0.4:2.4:0.4') == [0.4, 0.8, 1.2, 1.6, 2.0, 2.4]
    assert grid.parse_speeds('1.2, 0.4,0.8') == [0.4, 0.8, 1.2]
    with pytest.raises(sweep.SweepError, match='whole number'):
        grid.parse_speeds('0.4:2.4:0.3')
    with pytest.raises(sweep.SweepError, match='positive'):
        grid.parse_speeds('0.4,-0.8')
    with pytest.raises(sweep.SweepError, match='not a comma-separated list'):
        grid.parse_speeds('fast')


def test_explicit_frequencies_are_in_hz_and_must_be_available():
    assert grid.parse_frequencies('1190400000,1113600000') == [1113600000.0, 1190400000.0]
    with pytest.raises(sweep.SweepError, match='below 10 MHz'):
        grid.parse_frequencies('1113600')  # kHz by mistake
    with pytest.raises(sweep.SweepError,
                       match='1500000000 Hz is not an available frequency \\(nearest 1497600000 Hz\\)'):
        grid.check_against_available([1.5e9], XAVIER_HZ)
    assert grid.check_against_available([1.5e9], None) == [1.5e9]  # a bounds-only driver takes any value


def test_run_order_covers_the_grid_before_repeating_and_pair_order_groups_runs():
    by_run = grid.sweep_plan([2e9, 1e9], [0.8, 0.4], 2, 'run')
    assert by_run[:4] == [(1e9, 0.4, 0), (1e9, 0.8, 0), (2e9, 0.4, 0), (2e9, 0.8, 0)]
    assert [point[2] for point in by_run[4:]] == [1, 1, 1, 1]
    by_pair = grid.sweep_plan([2e9, 1e9], [0.8, 0.4], 2, 'pair')
    assert by_pair[:2] == [(1e9, 0.4, 0), (1e9, 0.4, 1)]
    assert sorted(by_pair) == sorted(by_run)


def test_run_seeds_are_reproducible_and_distinct():
    seeds = {grid.run_seed(0, f, s, r) for f in XAVIER_HZ[13:] for s in grid.DEFAULT_S_MAX_LIST_MPS for r in range(5)}
    assert len(seeds) == 16 * 6 * 5
    assert grid.run_seed(0, 1113600000.0, 0.4, 3) == grid.run_seed(0, 1113600000.0, 0.4 + 1e-9, 3)
    assert grid.run_seed(0, 1113600000.0, 0.4, 3) != grid.run_seed(1, 1113600000.0, 0.4, 3)


# ---------------------------------------------------------------------- the loop
def test_sweep_records_one_row_per_run(tmp_path):
    path = str(tmp_path / 'sweep.csv')
    plan = grid.sweep_plan([1113600000.0, 2265600000.0], [0.4, 2.4], 2)
    backend = FakeBackend(fail_pairs={(2265600000.0, 2.4)})
    result = sweep.run_sweep(backend, SweepLog(path), plan, progress=False)
    assert (result.planned, result.already_done, result.recorded, result.failed) == (8, 0, 8, 2)
    assert result.complete
    runs = read_runs(path)
    assert keys_of([(r['f_hz'], r['s_max_mps'], r['run']) for r in runs]) == keys_of(plan)
    assert {r['route'] for r in runs} == {'loop'}
    first = runs[0]
    assert first['power_CPU_w'] == pytest.approx((10.0 + 1.1136 + 2.0) / 2)
    assert [r['succeeded'] for r in runs].count(False) == 2


def test_resume_after_a_crash_mid_sweep_loses_only_the_run_in_progress(tmp_path):
    path = str(tmp_path / 'sweep.csv')
    plan = grid.sweep_plan([1113600000.0, 1190400000.0, 1267200000.0], [0.4, 1.2], 2)
    crashing = FakeBackend(crash_at_call=5)
    with pytest.raises(Crash):
        sweep.run_sweep(crashing, SweepLog(path), plan, progress=False)
    assert len(read_runs(path)) == 4  # the four finished runs survive; the fifth was in progress

    resumed = FakeBackend()
    result = sweep.run_sweep(resumed, SweepLog(path), plan, progress=False)
    assert (result.already_done, result.recorded) == (4, len(plan) - 4)
    assert resumed.calls == plan[4:]  # starts with the run that crashed, drives nothing twice
    assert sorted(keys_of([(r['f_hz'], r['s_max_mps'], r['run']) for r in read_runs(path)])) == sorted(keys_of(plan))


def test_resume_after_a_crash_mid_write_redrives_the_truncated_run(tmp_path):
    path = str(tmp_path / 'sweep.csv')
    plan = grid.sweep_plan([1113600000.0], [0.4, 0.8, 1.2], 1)
    sweep.run_sweep(FakeBackend(), SweepLog(path), plan[:2], progress=False)
    with open(path, 'a') as stream:
        stream.write('1113600000,1.2,0,loop,83.3')  # the process died while writing the third row
    backend = FakeBackend()
    result = sweep.run_sweep(backend, SweepLog(path), plan, progress=False)
    assert backend.calls == [plan[2]] and result.already_done == 2
    assert len(read_runs(path)) == 3


def test_a_finished_sweep_drives_nothing(tmp_path):
    path = str(tmp_path / 'sweep.csv')
    plan = grid.sweep_plan([1113600000.0], [0.4, 0.8], 3)
    sweep.run_sweep(FakeBackend(), SweepLog(path), plan, progress=False)
    again = FakeBackend()
    result = sweep.run_sweep(again, SweepLog(path), plan, progress=False)
    assert again.calls == [] and result.recorded == 0 and result.already_done == 6 and result.complete


def test_a_larger_grid_resumes_around_the_runs_it_has(tmp_path):
    path = str(tmp_path / 'sweep.csv')
    sweep.run_sweep(FakeBackend(), SweepLog(path), grid.sweep_plan([1113600000.0], [0.4], 2), progress=False)
    bigger = grid.sweep_plan([1113600000.0, 1190400000.0], [0.4], 3)
    backend = FakeBackend()
    sweep.run_sweep(backend, SweepLog(path), bigger, progress=False)
    assert sorted(backend.calls) == sorted(set(bigger) - {(1113600000.0, 0.4, 0), (1113600000.0, 0.4, 1)})


def test_a_log_of_another_route_or_other_rails_is_refused(tmp_path):
    path = str(tmp_path / 'sweep.csv')
    plan = grid.sweep_plan([1113600000.0], [0.4], 2)
    sweep.run_sweep(FakeBackend(), SweepLog(path), plan[:1], progress=False)
    with pytest.raises(sweep.SweepError, match="holds runs of route 'loop'; this sweep drives 'AB'"):
        sweep.run_sweep(FakeBackend(route_name='AB'), SweepLog(path), plan, progress=False)
    with pytest.raises(sweep.SweepError, match='recorded with the rails power_CPU_w, power_MOTORS_w'):
        sweep.run_sweep(FakeBackend(rails=('VDD_IN',)), SweepLog(path), plan, progress=False)


def test_a_backend_record_that_breaks_the_log_stops_the_sweep(tmp_path):
    class Negative(FakeBackend):
        def run_pair(self, f_hz, s_max_mps, run_index):
            record = FakeBackend.run_pair(self, f_hz, s_max_mps, run_index)
            record['energy_j'] = -1.0
            return record

    with pytest.raises(SweepLogError, match='energy_j must not be negative'):
        sweep.run_sweep(Negative(), SweepLog(str(tmp_path / 's.csv')), grid.sweep_plan([1.2e9], [0.4], 1),
                        progress=False)


# ---------------------------------------------------------------------- command line
def parse(argv):
    return cli.build_parser(cli.add_sim_arguments).parse_args(argv)


def test_cli_sweeps_with_a_backend_and_closes_it(tmp_path):
    out = str(tmp_path / 'sweep.csv')
    backend = FakeBackend()
    stream = io.StringIO()
    status = cli.run_cli(parse(['--out', out, '--f-hz', '1113600000,2265600000', '--s-max-list', '0.4,2.4',
                               '--runs', '1', '--quiet']), backend, stream)
    assert status == 0 and backend.closed == 1
    assert len(read_runs(out)) == 4
    assert '2 frequencies (1.114..2.266 GHz) x 2 speed caps (0.4..2.4 m/s) x 1 runs = 4 runs' in stream.getvalue()


def test_cli_default_grid_is_16_by_6_by_5(tmp_path):
    stream = io.StringIO()
    status = cli.run_cli(parse(['--out', str(tmp_path / 's.csv'), '--dry-run']), FakeBackend(), stream)
    text = stream.getvalue()
    assert status == 0
    assert 'S [m/s]: 0.4,0.8,1.2,1.6,2,2.4' in text
    assert '480 runs, 0 already in' in text and '480 to drive' in text
    assert text.count(',', text.index('F [Hz]:'), text.index('\n')) == 15


def test_cli_reports_bad_input_and_backend_errors_with_a_status(tmp_path):
    stream = io.StringIO()
    backend = FakeBackend(available_hz=[652800000.0])
    assert cli.run_cli(parse(['--out', str(tmp_path / 's.csv')]), backend, stream) == 2
    assert 'no available frequency lies in' in stream.getvalue() and backend.closed == 1

    class Unreachable(FakeBackend):
        def run_pair(self, f_hz, s_max_mps, run_index):
            raise sweep.BackendError('move_base action server not available')

    stream = io.StringIO()
    status = cli.run_cli(parse(['--out', str(tmp_path / 's.csv'), '--quiet']), Unreachable(), stream)
    assert status == 1 and 'move_base action server not available' in stream.getvalue()
    assert 'run the same command to go on' in stream.getvalue()


def test_cli_needs_frequencies_when_the_backend_cannot_list_them(tmp_path):
    stream = io.StringIO()
    status = cli.run_cli(parse(['--out', str(tmp_path / 's.csv')]), FakeBackend(available_hz=None), stream)
    assert status == 2 and 'give --f-hz' in stream.getvalue()


def test_requested_backend_is_found_without_parsing_everything():
    assert cli.requested_backend(['--out', 'x.csv']) == 'sim'
    assert cli.requested_backend(['--out', 'x.csv', '--backend', 'ros', '--goals', 'g.yaml']) == 'ros'


# ---------------------------------------------------------------------- the simulated AGR
def test_sim_backend_drives_a_small_real_grid(tmp_path):
    out = str(tmp_path / 'sim.csv')
    argv = ['--out', out, '--route', 'RS', '--f-hz', '1113600000,2265600000', '--s-max-list', '0.4,2.4',
            '--runs', '1', '--quiet']
    assert cli.main(argv) == 0
    runs = read_runs(out)
    assert len(runs) == 4 and all(r['succeeded'] and r['route'] == 'RS' for r in runs)
    by_pair = {(r['f_hz'], r['s_max_mps']): r for r in runs}
    slow_fast = by_pair[(1113600000.0, 2.4)], by_pair[(2265600000.0, 2.4)]
    assert slow_fast[0]['latency_mean_s'] > slow_fast[1]['latency_mean_s']  # lower f: slower planning
    assert by_pair[(1113600000.0, 0.4)]['rd_m'] < slow_fast[0]['rd_m']  # RD grows with the cap
    assert all(math.isclose(r['power_w'], r['energy_j'] / r['duration_s'], rel_tol=1e-9) for r in runs)
    assert any(name.startswith('power_') and name.endswith('_w') and name != 'power_w' for name in runs[0])
    again = read_runs(out)
    assert cli.main(argv) == 0 and read_runs(out) == again  # resumed: nothing driven twice, same rows


def test_sim_backend_runs_are_reproducible(tmp_path):
    backend = SimSweepBackend('RS', base_seed=7)
    assert backend.run_pair(1113600000.0, 1.2, 2) == backend.run_pair(1113600000.0, 1.2, 2)
    assert backend.run_pair(1113600000.0, 1.2, 2) != backend.run_pair(1113600000.0, 1.2, 3)


def test_sim_backend_refuses_an_unknown_route():
    with pytest.raises(sweep.SweepError, match="--route: unknown route 'nowhere'"):
        SimSweepBackend('nowhere')


# ---------------------------------------------------------------------- the ros backend's ROS-free parts
ROUTE_YAML = """name: AB
frame_id: map
start: {x: 0.0, y: 0.0, yaw: 0.0}
goals:
  - {x: 12.5, y: 0.0, yaw: 0.0}
  - {x: 12.5, y: 8, yaw: 1.5708}
"""


def write(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def test_route_goals_file(tmp_path):
    route = load_route_goals(write(tmp_path, 'ab.yaml', ROUTE_YAML))
    assert route.name == 'AB' and route.frame_id == 'map'
    assert route.start == Pose2D(0.0, 0.0, 0.0)
    assert route.goals == [Pose2D(12.5, 0.0, 0.0), Pose2D(12.5, 8.0, 1.5708)]
    bare = load_route_goals(write(tmp_path, 'corridor.yaml', 'goals:\n  - {x: 3, y: 4}\n'))
    assert bare.name == 'corridor' and bare.start is None and bare.goals == [Pose2D(3.0, 4.0, 0.0)]


@pytest.mark.parametrize('text, message', [
    ('name: AB\n', 'goals must be a non-empty list'),
    ('goals: []\n', 'goals must be a non-empty list'),
    ('goals:\n  - {x: 1}\n', r'goals\[0\]: expected \{x: .., y: .., yaw: ..\}'),
    ('goals:\n  - {x: 1, y: .nan}\n', r'goals\[0\]: y must be a finite number'),
    ('goals:\n  - {x: 1, y: 2, z: 0}\n', r'goals\[0\]: unknown field\(s\) z'),
    ('goals:\n  - {x: 1, y: 2}\nspeed: 3\n', r'unknown field\(s\) speed'),
    ('goals:\n  - {x: 1, y: 2}\nstart: here\n', 'start: expected'),
    ('goals: [\n', 'not valid YAML'),
    ('- 1\n- 2\n', 'expected a mapping'),
])
def test_route_goals_file_errors_name_the_file_and_field(tmp_path, text, message):
    path = write(tmp_path, 'bad.yaml', text)
    with pytest.raises(sweep.SweepError, match=message) as error:
        load_route_goals(path)
    assert path in str(error.value)


def test_route_goals_file_missing(tmp_path):
    with pytest.raises(sweep.SweepError, match='cannot read the route file'):
        load_route_goals(str(tmp_path / 'none.yaml'))


def test_shipped_route_files_load():
    import glob
    import os
    files = glob.glob(os.path.join(os.path.dirname(__file__), '..', '..', 'config', 'routes', '*.yaml'))
    assert files
    for path in files:
        assert load_route_goals(path).goals


def test_run_recorder_integrates_rails_over_exactly_the_run():
    recorder = RunRecorder(['CPU', 'MOTORS'], start_s=10.0, last_rail_power_w={'CPU': 4.0, 'MOTORS': 0.0})
    recorder.add_rail_sample('CPU', 9.5, 100.0)  # before the start: ignored
    for k in range(1, 20):
        recorder.add_rail_sample('CPU', 10.0 + 0.5 * k, 4.0)
        recorder.add_rail_sample('MOTORS', 10.0 + 0.5 * k, 20.0)
    recorder.stop(20.0)
    recorder.add_rail_sample('CPU', 20.2, 100.0)  # after the end: ignored
    record = recorder.record(True, 'AB')
    assert record['duration_s'] == 10.0
    assert record['power_CPU_w'] == pytest.approx(4.0)
    assert record['power_MOTORS_w'] == pytest.approx((0.5 * 20.0 * 0.5 + 20.0 * 9.5) / 10.0)  # ramp, then held
    assert record['energy_j'] == pytest.approx(record['power_w'] * 10.0)
    assert record['succeeded'] is True and record['route'] == 'AB'


def test_run_recorder_distance_speed_latency_and_rd():
    recorder = RunRecorder(['CPU'], start_s=0.0, last_rail_power_w={'CPU': 5.0})
    recorder.add_odometry(0.0, 0.0, 0.0, 0.0)
    for k in range(1, 101):  # 1 m/s along x for 10 s, odometry at 10 Hz
        recorder.add_odometry(0.1 * k, 0.1 * k, 0.0, 1.0)
    for k in range(10):
        recorder.add_latency(1.0 + k, 0.3 + 0.01 * k)
    recorder.add_odometry(10.05, 10.0, 0.0, float('nan'))  # counted as bad, not a step
    recorder.stop(10.0)
    recorder.add_latency(10.5, 5.0)  # closed after the end: not this run's
    record = recorder.record(True, 'x')
    assert record['distance_m'] == pytest.approx(10.0)
    assert record['avg_speed_mps'] == pytest.approx(1.0)
    assert record['latency_mean_s'] == pytest.approx(0.345)
    assert record['latency_max_s'] == pytest.approx(0.39)
    assert record['latency_p95_s'] == pytest.approx(0.39)
    assert record['rd_m'] == pytest.approx(1.0 * 0.345)
    assert recorder.bad_odometry == 1


def test_run_recorder_takes_the_step_to_the_end_pose_after_the_end():
    recorder = RunRecorder(['CPU'], start_s=0.0)
    recorder.add_odometry(0.0, 0.0, 0.0, 0.0)
    recorder.add_odometry(0.9, 0.9, 0.0, 1.0)
    recorder.stop(1.0)
    recorder.add_odometry(1.02, 1.0, 0.0, 0.0)  # the pose at the goal, reported just after the result
    recorder.add_odometry(1.04, 1.0, 0.5, 0.0)  # later motion belongs to no run
    assert recorder.record(True, 'x')['distance_m'] == pytest.approx(1.0)


def test_run_recorder_without_data_gives_nan_not_a_crash():
    recorder = RunRecorder(['CPU'], start_s=5.0)
    with pytest.raises(ValueError, match='before stop'):
        recorder.record(False, 'x')
    recorder.stop(7.0)
    record = recorder.record(False, 'x')
    assert math.isnan(record['energy_j']) and math.isnan(record['power_CPU_w'])
    assert math.isnan(record['latency_mean_s']) and math.isnan(record['rd_m'])
    assert record['distance_m'] == 0.0 and record['succeeded'] is False


# ---------------------------------------------------------------------- the reference profile pipeline
def test_make_reference_profile_sweeps_the_paper_grid_trains_and_writes_16_by_51(tmp_path, capsys):
    pytest.importorskip('torch', reason='torch trains the models: a development-machine package')
    from pecc_ros1.profile import Profile
    out = str(tmp_path / 'profiles' / 'reference.csv')
    work = str(tmp_path / 'work')
    argv = ['--out', out, '--work-dir', work, '--runs', '1', '--epochs', '30', '--quiet', '--no-plots']
    assert cli.make_reference_profile_main(argv) == 0
    runs = read_runs(str(tmp_path / 'work' / 'sweep.csv'))
    assert len(runs) == 16 * 6 and {r['route'] for r in runs} == {'profiling'}
    assert sorted({r['f_hz'] for r in runs}) == [khz * 1000.0 for khz in XAVIER_CARMEL_FREQUENCIES_KHZ[13:]]
    profile = Profile.from_csv(out)
    assert profile.pair_count == 16 * 51
    assert list(profile.s_max_mps[:3]) == [0.4, 0.44, 0.48]
    assert 'make_reference_profile: %s written' % out in capsys.readouterr().err
    # a second call resumes the sweep (nothing to drive) and trains again
    assert cli.make_reference_profile_main(argv) == 0
    assert len(read_runs(str(tmp_path / 'work' / 'sweep.csv'))) == 16 * 6
