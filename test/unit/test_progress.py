"""What the sweep, training and evaluation ask of their tqdm progress bars: the resume offset (a resumed
sweep starts at the runs already done, so rate and ETA are this session's), off when asked, sparse into
a log file; and the CLI's duration text."""
import io

import pytest
from tqdm import tqdm

from pecc_ros1.evaluation import grid as evaluation_grid
from pecc_ros1.profiling import grid, sweep
from pecc_ros1.profiling.cli import format_seconds
from pecc_ros1.sweep_log import SweepLog

PLAN = grid.sweep_plan([1113600000.0, 1190400000.0], [0.4, 0.8], 2)  # 8 runs


class FakeBackend(object):
    route_name = 'loop'

    def run_pair(self, f_hz, s_max_mps, run_index):
        return {'duration_s': 10.0, 'distance_m': 10.0, 'energy_j': 200.0, 'power_w': 20.0, 'latency_mean_s': 0.4,
                'latency_p95_s': 0.5, 'latency_max_s': 0.6, 'avg_speed_mps': 1.0, 'rd_m': 0.4, 'succeeded': True}


class Tty(io.StringIO):
    def isatty(self):
        return True


@pytest.fixture
def bars(monkeypatch):
    """The bars the sweep makes, with the arguments it gave them."""
    made = []

    class Recording(tqdm):
        def __init__(self, *args, **kwargs):
            self.asked = kwargs
            made.append(self)
            tqdm.__init__(self, *args, **kwargs)

    monkeypatch.setattr(sweep, 'tqdm', Recording)
    return made


def half_done_log(tmp_path):
    log = SweepLog(str(tmp_path / 'sweep.csv'))
    sweep.run_sweep(FakeBackend(), log, PLAN[:4], progress=False)
    return SweepLog(log.path)


def test_a_resumed_sweep_starts_its_bar_at_the_runs_already_done(tmp_path, bars):
    stream = io.StringIO()
    sweep.run_sweep(FakeBackend(), half_done_log(tmp_path), PLAN, stream=stream)
    bar = bars[-1]  # the first is the disabled bar of the half sweep
    assert bar.asked['total'] == 8 and bar.asked['initial'] == 4 and bar.asked['file'] is stream
    assert bar.n == 8 and bar.format_dict['initial'] == 4   # tqdm's rate counts n - initial
    frames = [frame for frame in stream.getvalue().split('\r') if frame.strip()]
    assert frames[0].startswith('sweep:  50%') and ' 4/8 ' in frames[0] and 'resuming' in frames[0]
    assert frames[-1].startswith('sweep: 100%') and ' 8/8 ' in frames[-1]
    assert 'f 1.190 GHz s_max 0.80 run 1: ok' in frames[-1]


def test_no_bar_when_asked(tmp_path, bars):
    stream = io.StringIO()
    sweep.run_sweep(FakeBackend(), SweepLog(str(tmp_path / 'sweep.csv')), PLAN, progress=False, stream=stream)
    assert bars[0].asked['disable'] is True and stream.getvalue() == ''


def test_into_a_log_file_the_bar_writes_rarely_on_a_terminal_often(tmp_path, bars):
    log_file = io.StringIO()
    sweep.run_sweep(FakeBackend(), SweepLog(str(tmp_path / 'a.csv')), PLAN, stream=log_file)
    sweep.run_sweep(FakeBackend(), SweepLog(str(tmp_path / 'b.csv')), PLAN, stream=Tty())
    assert bars[0].asked['mininterval'] == sweep.BAR_INTERVAL_NOT_A_TTY_S >= 10.0
    assert bars[1].asked['mininterval'] == sweep.BAR_INTERVAL_S <= 0.2
    frames = [frame for frame in log_file.getvalue().split('\r') if frame.strip()]
    assert len(frames) == 2  # 8 quick runs: the start and the end, not a line per run


def test_the_evaluation_bar_takes_the_count_done_and_is_off_when_not_shown(capsys):
    assert evaluation_grid._progress(False, 10, 'controllers') is None
    bar = evaluation_grid._progress(True, 10, 'controllers')
    for done in (3, 7, 10):
        bar.update(done)
    assert bar.bar.n == 10
    bar.close()
    assert 'controllers: 100%' in capsys.readouterr().err


def test_training_asks_for_no_bar_when_progress_is_off(monkeypatch):
    pytest.importorskip('torch')
    import numpy as np
    from pecc_ros1.models import mlp_torch
    asked = []

    class Recording(tqdm):
        def __init__(self, *args, **kwargs):
            asked.append(kwargs)
            tqdm.__init__(self, *args, **kwargs)

    monkeypatch.setattr(mlp_torch, 'tqdm', Recording)
    inputs, outputs = np.array([[0.0, 0.0], [1.0, 1.0]]), np.array([0.0, 1.0])
    mlp_torch.train_layers(inputs, outputs, (2,), 'tanh', 3, 0.01, 0, progress=False)
    mlp_torch.train_layers(inputs, outputs, (2,), 'tanh', 3, 0.01, 0, progress=True, label='rd_m')
    assert asked[0]['disable'] is True and asked[0]['total'] == 3
    assert asked[1]['disable'] is False and asked[1]['desc'] == 'rd_m'


def test_format_seconds():
    assert format_seconds(float('nan')) == '?'
    assert format_seconds(42.4) == '42s'
    assert format_seconds(725) == '12m05s'
    assert format_seconds(3 * 3600 + 7 * 60 + 30) == '3h07m'
    assert format_seconds(-1) == '0s'
