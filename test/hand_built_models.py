"""Hand-built models (numpy weights, no training, no torch), saved as train_models saves them.

Shared by the unit tests (test/unit) and the rostests (test/ros): a models directory a torch-free robot
could hold. The weights are written out, not fitted: power grows with f and s_max, RD falls with f and
grows with s_max, the average speed is about 0.9 s_max. ROS-free: numpy and the core only.
"""
import io
import json
import math
import os

from pecc_ros1.models.mlp import MlpModel
from pecc_ros1.models.table import MODEL_FILES, REPORT_FILE
from pecc_ros1.pair_grid import PAPER_F_HZ, PAPER_S_MPS

# The paper's grid: the Xavier's 16 Carmel frequencies 1113600..2265600 kHz, profiled at 0.4..2.4 m/s.
PROFILED_F_HZ = list(PAPER_F_HZ)
PROFILED_S_MPS = list(PAPER_S_MPS)
F_RANGE_HZ = [PROFILED_F_HZ[0], PROFILED_F_HZ[-1]]
S_RANGE_MPS = [PROFILED_S_MPS[0], PROFILED_S_MPS[-1]]
NORMALISATION = dict(input_offset=(1.69e9, 1.4), input_scale=(3.5e8, 0.6))
# Identity-ish first layer: unit 0 follows f, unit 1 follows s_max, unit 2 both.
FIRST_LAYER = ([[1.0, 0.0], [0.0, 1.0], [0.5, 0.5]], [0.0, 0.0, 0.0])


def models():
    """{target: MlpModel}: power_w [W] 17..36, rd_m [m] 0.1..0.9, avg_speed_mps ~ 0.9 s_max."""
    training = {'f_hz_range': F_RANGE_HZ, 's_max_mps_range': S_RANGE_MPS, 'hand_built': True}
    power = MlpModel('power_w', [FIRST_LAYER, ([[0.4, 0.6, 0.2]], [0.0])], 'tanh', output_offset=math.log(25.0),
                     output_scale=0.3, output_transform='log', training=training, **NORMALISATION)
    rd = MlpModel('rd_m', [FIRST_LAYER, ([[-0.5, 1.2, 0.1]], [0.0])], 'tanh', output_offset=math.log(0.3),
                  output_scale=0.6, output_transform='log', training=training, **NORMALISATION)
    # tanh(0.1 z) ~ 0.1 z: speed ~ 1.26 + 0.9 (s - 1.4) = 0.9 s.
    speed = MlpModel('avg_speed_mps', [([[0.0, 0.1]], [0.0]), ([[5.4]], [0.0])], 'tanh', output_offset=1.26,
                     output_scale=1.0, output_transform='identity', training=training, **NORMALISATION)
    return {'power_w': power, 'rd_m': rd, 'avg_speed_mps': speed}


def training_report(targets):
    """A training_report.json as train_models writes it, for these targets (hand-built: no runs)."""
    reports = {}
    for target in targets:
        reports[target] = {
            'target': target, 'model': 'pecc_ros1.models.mlp.MlpModel', 'seed': 0,
            'train': {'mae': 0.0, 'mape_pct': 0.0, 'max_abs_error': 0.0, 'pairs': 96, 'runs': 96},
            'validation': {'mae': 0.0, 'mape_pct': 0.0, 'max_abs_error': 0.0, 'pairs': 19, 'runs': 19},
            'run_noise_mae': 0.0, 'date': '2026-01-01T00:00:00Z',
            'f_hz_range': F_RANGE_HZ, 's_max_mps_range': S_RANGE_MPS,
        }
    return {'runs_file': '/hand/built/sweep.csv', 'runs_sha256': '0' * 64, 'runs': 96, 'succeeded': 96,
            'pairs_profiled': 96, 'profiled_f_hz': PROFILED_F_HZ, 'date': '2026-01-01T00:00:00Z',
            'model_specs': {t: 'pecc_ros1.models.mlp:MlpModel' for t in targets}, 'models': reports}


def write_models_dir(directory, with_speed=True, with_report=True):
    """Save the models (and training_report.json) into directory, as train_models would; returns it."""
    if not os.path.isdir(directory):
        os.makedirs(directory)
    built = models()
    targets = [t for t, _ in MODEL_FILES if with_speed or t != 'avg_speed_mps']
    for target, file_name in MODEL_FILES:
        if target in targets:
            built[target].save(os.path.join(directory, file_name))
    if with_report:
        with io.open(os.path.join(directory, REPORT_FILE), 'w', encoding='utf-8') as stream:
            stream.write(json.dumps(training_report(targets), indent=1, sort_keys=True) + u'\n')
    return directory
