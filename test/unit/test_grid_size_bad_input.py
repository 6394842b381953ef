"""A speed grid or a sweep beyond its stated size is refused at once, before anything is built."""
import os
import subprocess
import sys
import time

import pytest

from pecc_ros1.models.table import TableError, speed_grid
from pecc_ros1.pair_grid import MAX_SPEED_CAPS
from pecc_ros1.profiling.grid import MAX_SWEEP_RUNS, parse_speeds, sweep_plan
from pecc_ros1.profiling.sweep import SweepError

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), '..', '..'))


def run_script(name, *argv):
    env = dict(os.environ, PYTHONPATH=ROOT)
    started = time.time()
    result = subprocess.run([sys.executable, os.path.join(ROOT, 'scripts', name)] + list(argv),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, universal_newlines=True, env=env,
                            timeout=60)
    return result, time.time() - started


def test_speed_grid_bound():
    assert len(speed_grid(0.01, 10.0, (10.0 - 0.01) / (MAX_SPEED_CAPS - 1))) == MAX_SPEED_CAPS
    with pytest.raises(TableError, match='is 2e\\+07 speed caps, more than 1000: take a larger --s-step'):
        speed_grid(0.4, 2.4, 1e-7)
    with pytest.raises(TableError, match='more than 1000: take a larger ~table_s_step_mps'):
        speed_grid(0.4, 1e300, 0.04, ('~table_s_min_mps', '~table_s_max_mps', '~table_s_step_mps'))


def test_sweep_speed_range_and_plan_bounds():
    with pytest.raises(SweepError, match='^--s-max-list 0.4:2.4:1e-07 is 2e\\+07 speed caps, more than 1000'):
        parse_speeds('0.4:2.4:0.0000001')
    assert len(sweep_plan([1e9, 2e9], [0.4, 0.8], MAX_SWEEP_RUNS // 4)) == MAX_SWEEP_RUNS
    with pytest.raises(SweepError, match='2 frequencies x 2 speed caps x 25001 runs = 100004 runs, more than 100000'):
        sweep_plan([1e9, 2e9], [0.4, 0.8], MAX_SWEEP_RUNS // 4 + 1)


def test_models_table_refuses_a_fine_step_at_once(tmp_path):
    result, elapsed_s = run_script('models_table', '--models-dir', str(tmp_path), '--out', str(tmp_path / 'p.csv'),
                                   '--s-step', '0.0000001')
    assert result.returncode == 2 and elapsed_s < 20
    assert result.stderr == ('models_table: error: speed grid: 0.4..2.4 m/s in 1e-07 m/s steps is 2e+07 speed caps, '
                             'more than 1000: take a larger --s-step\n')


def test_profile_sweep_refuses_a_fine_step_at_once(tmp_path):
    result, elapsed_s = run_script('profile_sweep', '--out', str(tmp_path / 'sweep.csv'),
                                   '--s-max-list', '0.4:2.4:0.0000001', '--dry-run')
    assert result.returncode == 2 and elapsed_s < 20
    assert result.stderr == ('profile_sweep: error: --s-max-list 0.4:2.4:1e-07 is 2e+07 speed caps, more than '
                             '1000: take a larger STEP\n')
