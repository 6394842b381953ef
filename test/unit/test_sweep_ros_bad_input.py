"""profile_sweep --backend ros: bad files and flags are refused before it waits for a ROS master, and
no master is a one-line error after --connect-timeout-s, never a hang."""
import os
import subprocess
import sys
import time

import pytest

from pecc_ros1.profiling.sweep import SweepError
from pecc_ros1.ros.tools.sweep_backend import check_caps

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), '..', '..'))
ROUTE = os.path.join(ROOT, 'config', 'routes', 'example.yaml')
NO_MASTER = 'http://127.0.0.1:9'  # the discard port: nothing answers XML-RPC there


def sweep_ros(tmp_path, *argv):
    env = dict(os.environ, PYTHONPATH=ROOT, ROS_MASTER_URI=NO_MASTER)
    started = time.monotonic()
    result = subprocess.run([sys.executable, os.path.join(ROOT, 'scripts', 'profile_sweep'), '--backend', 'ros']
                            + list(argv), stdout=subprocess.PIPE, stderr=subprocess.PIPE, universal_newlines=True,
                            env=env, timeout=60, cwd=str(tmp_path))
    return result, time.monotonic() - started


@pytest.mark.parametrize('argv, expected', [
    (['--goals', 'absent.yaml', '--out', 'sweep.csv'], 'absent.yaml: cannot read the route file: No such file'),
    (['--out', 'sweep.csv'], '--backend ros needs --goals ROUTE.yaml'),
    (['--goals', ROUTE, '--out', '/dev/full'], '/dev/full: not a regular file'),
    (['--goals', ROUTE, '--out', 'sweep.csv', '--rails', 'cpu'], "--rails 'cpu': expected NAME=TOPIC"),
    (['--goals', ROUTE, '--out', 'sweep.csv', '--s-max-list', '100'],
     '--s-max-list: 100 m/s is outside the plausible range (0.01, 10] m/s'),
    (['--goals', ROUTE, '--out', 'sweep.csv', '--f-hz', '2265600'], '--f-hz: 2.2656e+06 is below 10 MHz'),
], ids=['missing goals', 'no goals', 'device out', 'bad rails', 'speed', 'khz'])
def test_files_and_flags_are_checked_before_the_master(tmp_path, argv, expected):
    result, elapsed_s = sweep_ros(tmp_path, *(argv + ['--connect-timeout-s', '30']))
    assert result.returncode == 2 and elapsed_s < 25, (elapsed_s, result.stderr)
    assert result.stderr.startswith('profile_sweep: error: ') and result.stderr.count('\n') == 1, result.stderr
    assert expected in result.stderr


def test_no_master_is_one_line_after_the_timeout(tmp_path):
    result, elapsed_s = sweep_ros(tmp_path, '--goals', ROUTE, '--out', 'sweep.csv', '--connect-timeout-s', '1')
    assert result.returncode == 2 and elapsed_s < 25
    assert result.stderr == ('profile_sweep: error: no ROS master at %s after 1 s (is roscore running? '
                             'ROS_MASTER_URI?; --connect-timeout-s waits longer)\n' % NO_MASTER)
    assert not (tmp_path / 'sweep.csv').exists()


def test_a_cap_the_dwa_server_would_clamp_is_refused():
    check_caps([0.4, 2.4], (0.0, float('inf')), '/move_base/DWAPlannerROS')
    check_caps([0.4, 2.4], (0.4, 2.4), '/move_base/DWAPlannerROS')
    with pytest.raises(SweepError, match=r'^--s-max-list: 2.4 m/s is outside the caps /move_base/DWAPlannerROS '
                                         r'accepts \(max_vel_x, max_vel_trans within 0..2 m/s\)'):
        check_caps([0.4, 2.4], (0.0, 2.0), '/move_base/DWAPlannerROS')
