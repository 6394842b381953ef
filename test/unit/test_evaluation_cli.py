"""pecc_evaluate: flags, and the files it writes (summary.json, runs.csv, report.md, plots)."""
import csv
import io
import json
import os
import subprocess
import sys

import pytest

from pecc_ros1.evaluation import cli, grid, report

from test_evaluation_fakes import FakeBackend

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def test_defaults_are_the_papers_grid():
    args, spec = cli.parse(['--out', 'x'])
    assert spec.routes == ('PT', 'QU', 'RS') and spec.rd_des_m == (0.25, 0.5, 0.75)
    assert spec.budget_factors == (1.0, 1.15, 1.3) and spec.budget_levels == ['low', 'medium', 'high']
    assert spec.seed_list == list(range(25)) and spec.delta_s == 10.0
    assert spec.controllers == ('ee', 'pecc0', 'pecc_delta', 'pecc_cal')
    assert args.jobs == grid.default_jobs() and args.profile.endswith('config/profiles/xavier_reference.csv')
    assert os.path.isfile(args.profile)


def test_flags_select_subsets():
    args, spec = cli.parse(['--out', 'x', '--routes', 'PT,QU', '--rd-des', '0.5', '0.75', '--budget-factors',
                            '1.1', '--seeds', '3', '--seed-offset', '7', '--controllers', 'ee', 'pecc_cal',
                            '--delta', '5', '--jobs', '2', '--profile', 'p.csv'])
    assert spec.routes == ('PT', 'QU') and spec.rd_des_m == (0.5, 0.75) and spec.budget_factors == (1.1,)
    assert spec.seed_list == [7, 8, 9] and spec.controllers == ('ee', 'pecc_cal') and spec.delta_s == 5.0
    assert args.jobs == 2 and args.profile == 'p.csv' and spec.label('pecc_delta') == 'PECC-5'


@pytest.mark.parametrize('bad', [['--controllers', 'turbo'], ['--seeds', '0'], ['--rd-des', 'x'],
                                 ['--jobs', '0'], ['--budget-factors', '-1'], ['--carry', '--through-ros', '1']])
def test_bad_flags_exit_with_usage(bad, capsys):
    with pytest.raises(SystemExit) as error:
        cli.parse(['--out', 'x'] + bad)
    assert error.value.code == 2
    assert 'usage' in capsys.readouterr().err


def test_a_missing_profile_is_reported(tmp_path, capsys):
    code = cli.main(['--out', str(tmp_path), '--profile', str(tmp_path / 'none.csv')], backend=FakeBackend())
    assert code == 2 and 'none.csv' in capsys.readouterr().err


@pytest.fixture(scope='module')
def written(tmp_path_factory):
    pytest.importorskip('matplotlib', reason='matplotlib draws the plots: a development-machine package')
    out = tmp_path_factory.mktemp('eval')
    profile = out / 'fake_profile.csv'
    from test_evaluation_fakes import fake_profile
    fake_profile().write_csv(str(profile))
    code = cli.main(['--out', str(out), '--profile', str(profile), '--routes', 'A', 'B', '--rd-des', '0.31',
                     '--seeds', '2', '--jobs', '2', '--quiet'], backend=FakeBackend())
    assert code == 0
    return out


def test_summary_json(written):
    document = json.load(io.open(str(written / report.SUMMARY_JSON), encoding='utf-8'))
    assert list(document['controllers']) == ['EE', 'PECC-0', 'PECC-10', 'PECC-cal']
    for summary in document['controllers'].values():
        assert summary['runs'] == 2 * 3 * 2
        for key in ('mean_rtt', 'mean_ebu', 'overrun_rate_feasible', 'mean_time_ratio_oracle',
                    'mean_time_ratio_dynamic_oracle', 'mean_ebu_binding', 'started_fastest_rate'):
            assert key in summary
    assert document['controllers']['EE']['mean_rtt'] == 1.0
    assert len(document['budgets']) == 2 * 3
    assert [check['met'] in (True, False) for check in document['targets']['PECC-cal']] == [True] * 6
    assert document['grid']['seeds'] == [0, 1]
    assert document['oracle']['feasible_runs'] <= 2 * 3 * 2


def test_runs_csv_has_every_run(written):
    with io.open(str(written / report.RUNS_CSV), encoding='utf-8') as stream:
        rows = list(csv.DictReader(stream))
    assert len(rows) == 2 * 3 * 2 * 4
    assert {'controller', 'route', 'rd_des_m', 'budget_level', 'seed', 'duration_s', 'energy_j', 'rtt', 'ebu',
            'overrun', 'feasible', 'oracle_time_ratio', 'dynamic_oracle_duration_s', 'dynamic_oracle_ebu',
            'dynamic_oracle_time_ratio'} <= set(rows[0])


def test_report_md_has_the_tables_and_the_targets(written):
    text = io.open(str(written / report.REPORT_MD), encoding='utf-8').read()
    assert "Table I" in text and "Fig. 3" in text
    assert '| low | A |' in text and '| high | B |' in text
    assert 'binding runs (feasible, the fastest pair does not fit) at least 0.98' in text
    assert 'overrun (EBU > 1.02) in at most 2 % of runs' in text and 'above EBU 1.05' in text
    assert "travel time / the constant-pair oracle's at most 1.000" in text
    assert "travel time / the dynamic oracle's at most 1.01" in text
    assert 'fastest RD-feasible pair from the start where it fits the budget with 3 % to spare' in text
    assert '| mean EBU (binding) |' in text and '| mean time / dynamic oracle |' in text
    assert 'mean RTT over EE' not in text
    for name in report.PLOT_FILES:
        assert '(%s)' % name in text


def test_carry_reports_first_and_later_tasks(tmp_path):
    from test_evaluation_fakes import fake_profile
    profile = tmp_path / 'fake_profile.csv'
    fake_profile().write_csv(str(profile))
    out = tmp_path / 'carry'
    assert cli.parse(['--out', 'x', '--carry'])[1].carry and not cli.parse(['--out', 'x'])[1].carry
    code = cli.main(['--out', str(out), '--profile', str(profile), '--routes', 'A', '--rd-des', '0.31', '--seeds', '2',
                     '--controllers', 'ee', 'pecc_cal', '--jobs', '1', '--quiet', '--no-plots', '--carry'],
                    backend=FakeBackend())
    assert code == 0
    document = json.load(io.open(str(out / report.SUMMARY_JSON), encoding='utf-8'))
    assert list(document['controllers']) == ['EE', 'PECC-cal', 'PECC-cal later'] and document['grid']['carry']
    assert list(document['targets']) == ['PECC-cal', 'PECC-cal later']
    assert len(document['targets']['PECC-cal later']) == 6
    text = io.open(str(out / report.REPORT_MD), encoding='utf-8').read()
    assert '| target (PECC-cal) |' in text and '| target (PECC-cal later) |' in text
    assert '| PECC-cal later | 6 |' in text and 'warm-up PECC-cal task' in text
    with io.open(str(out / report.RUNS_CSV), encoding='utf-8') as stream:
        later = [row for row in csv.DictReader(stream) if row['task'] == 'later']
    assert len(later) == 6 and all(float(row['power_ratio_prior']) != 1.0 for row in later)


def test_plots_are_pngs(written):
    for name in report.PLOT_FILES:
        with open(str(written / name), 'rb') as stream:
            assert stream.read(8) == b'\x89PNG\r\n\x1a\n'


def test_the_rosrun_script_runs(tmp_path):
    env = dict(os.environ, PYTHONPATH=REPO + os.pathsep + os.environ.get('PYTHONPATH', ''))
    result = subprocess.run([sys.executable, os.path.join(REPO, 'scripts', 'pecc_evaluate'), '--help'],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env, timeout=60)
    assert result.returncode == 0 and b'--budget-factors' in result.stdout


def test_rows_through_ros_put_pecc_cal_first_and_the_ee_baseline_last():
    rows = [{'mode': 'ee', 'seed': 0}, {'mode': 'pecc0', 'seed': 0}, {'mode': 'ee', 'seed': 1},
            {'mode': 'pecc_cal', 'seed': 0}, {'mode': 'pecc0', 'seed': 1}]
    ordered = cli.ros_first_rows(rows)
    assert [(row['mode'], row['seed']) for row in ordered] == [
        ('pecc_cal', 0), ('pecc0', 0), ('pecc0', 1), ('ee', 0), ('ee', 1)]
