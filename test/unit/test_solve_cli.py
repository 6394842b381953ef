import json
import os
import subprocess
import sys

import pytest

from pecc_ros1.decide import choose_ee, choose_pecc
from pecc_ros1.profile import Profile
from pecc_ros1.solve_cli import JSON_KEYS, main

ROOT = os.path.join(os.path.dirname(__file__), '..', '..')
REFERENCE = os.path.join(ROOT, 'config', 'profiles', 'xavier_reference.csv')


def test_json_output_has_the_documented_keys(capsys):
    assert main(['--profile', REFERENCE, '--rd-des', '0.5', '--ebpm', '22', '--json']) == 0
    record = json.loads(capsys.readouterr().out)
    assert sorted(record) == sorted(JSON_KEYS)
    expected = choose_pecc(Profile.from_csv(REFERENCE), 0.5, 22.0)
    assert record['f_hz'] == expected.f_hz and record['s_max'] == expected.s_max_mps


@pytest.mark.parametrize('solver', ['exact', 'milp'])
def test_solvers_agree_from_the_command_line(capsys, solver):
    assert main(['--profile', REFERENCE, '--rd-des', '0.6', '--ebpm', '24', '--solver', solver, '--json']) == 0
    record = json.loads(capsys.readouterr().out)
    expected = choose_pecc(Profile.from_csv(REFERENCE), 0.6, 24.0)
    assert (record['f_hz'], record['s_max']) == (expected.f_hz, expected.s_max_mps)


def test_ee_policy(capsys):
    assert main(['--profile', REFERENCE, '--rd-des', '0.5', '--policy', 'ee', '--json']) == 0
    record = json.loads(capsys.readouterr().out)
    assert record['j_per_m'] == pytest.approx(choose_ee(Profile.from_csv(REFERENCE), 0.5).j_per_m)


def test_bad_profile_exits_2_with_the_validation_message(tmp_path):
    bad = tmp_path / 'bad.csv'
    bad.write_text('f_hz,s_max,power_w,rd_m\n1e9,0.4,-3,0.1\n')
    script = os.path.join(ROOT, 'scripts', 'pecc_solve')
    env = dict(os.environ, PYTHONPATH=os.path.abspath(ROOT))
    result = subprocess.run([sys.executable, script, '--profile', str(bad), '--rd-des', '0.5', '--ebpm', '10'],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, universal_newlines=True, env=env)
    assert result.returncode == 2
    assert str(bad) in result.stderr and '%s:2: power_w: ' % bad in result.stderr


def test_nan_argument_exits_2(capsys):
    assert main(['--profile', REFERENCE, '--rd-des', 'nan', '--ebpm', '10']) == 2
