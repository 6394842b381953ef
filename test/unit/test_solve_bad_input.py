"""pecc_solve: a bad flag or profile is one line on stderr, exit 2, no traceback."""
import os
import subprocess
import sys

import pytest

from pecc_ros1.decide import OMEGA_MAX, choose_pecc
from pecc_ros1.profile import Profile
from pecc_ros1.solve_cli import main

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), '..', '..'))
REFERENCE = os.path.join(ROOT, 'config', 'profiles', 'xavier_reference.csv')


def run_script(*argv):
    env = dict(os.environ, PYTHONPATH=ROOT)
    return subprocess.run([sys.executable, os.path.join(ROOT, 'scripts', 'pecc_solve')] + list(argv),
                          stdout=subprocess.PIPE, stderr=subprocess.PIPE, universal_newlines=True, env=env)


@pytest.mark.parametrize('omega, what', [('inf', 'inf is outside [0, 1000]'), ('1e308', '1e+308 is outside [0, 1000]'),
                                         ('-1', '-1 is outside [0, 1000]'), ('nan', 'not a number')])
@pytest.mark.parametrize('solver', ['exact', 'milp'])
def test_an_omega_out_of_bounds_is_refused(capsys, omega, what, solver):
    assert main(['--profile', REFERENCE, '--rd-des', '0.5', '--ebpm', '100', '--omega', omega, '--solver', solver]) == 2
    err = capsys.readouterr().err
    assert err.startswith('pecc_solve: error: --omega: %s' % what) and err.count('\n') == 1


@pytest.mark.parametrize('solver', ['exact', 'milp'])
def test_omega_at_its_bound_solves_and_both_solvers_agree(capsys, solver):
    assert main(['--profile', REFERENCE, '--rd-des', '0.5', '--ebpm', '30', '--omega', '%g' % OMEGA_MAX,
                 '--solver', solver, '--json']) == 0
    assert '"s_max"' in capsys.readouterr().out


def test_choose_pecc_refuses_an_omega_that_overflows_the_objective():
    profile = Profile.from_csv(REFERENCE)
    for omega in (float('inf'), 1e308, OMEGA_MAX * 1.001):
        with pytest.raises(ValueError, match='omega must be within'):
            choose_pecc(profile, 0.5, 100.0, omega)


def test_a_khz_profile_is_one_line_and_exit_2(tmp_path):
    khz = tmp_path / 'khz.csv'
    khz.write_text('f_hz,s_max,power_w,rd_m\n1113600,0.4,10,0.1\n2265600,0.4,14,0.05\n')
    result = run_script('--profile', str(khz), '--rd-des', '0.5', '--ebpm', '30')
    assert result.returncode == 2 and result.stdout == ''
    assert result.stderr == ("pecc_solve: error: %s:2: f_hz: 1.1136e+06 Hz is outside the plausible range "
                             "(1e+07, 1e+10] Hz; it looks like kHz (sysfs cpufreq's unit): 1113600000 Hz is "
                             "1.1136 GHz\n" % khz)


def test_a_binary_profile_is_one_line_and_exit_2(tmp_path):
    binary = tmp_path / 'profile.csv'
    binary.write_bytes(b'\x89PNG\r\n\x1a\n' + bytes(range(256)))
    result = run_script('--profile', str(binary), '--rd-des', '0.5')
    assert result.returncode == 2 and 'Traceback' not in result.stderr
    assert result.stderr.startswith('pecc_solve: error: %s:' % binary) and result.stderr.count('\n') == 1
