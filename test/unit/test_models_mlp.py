"""MlpModel: the numpy forward pass equals torch's, the JSON format round-trips and is validated."""
import json
import os
import subprocess
import sys

import numpy as np
import pytest

from pecc_ros1.models.base import ModelError
from pecc_ros1.models.mlp import MlpModel

torch = pytest.importorskip('torch')
REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def torch_mlp(hidden, activation, seed):
    torch.manual_seed(seed)
    layers, width = [], 2
    for size in hidden:
        layers += [torch.nn.Linear(width, size), torch.nn.Tanh() if activation == 'tanh' else torch.nn.ReLU()]
        width = size
    layers.append(torch.nn.Linear(width, 1))
    return torch.nn.Sequential(*layers).double()


def numpy_twin(network, activation, **normalisation):
    layers = [(m.weight.detach().numpy().copy(), m.bias.detach().numpy().copy())
              for m in network if isinstance(m, torch.nn.Linear)]
    return MlpModel('power_w', layers, activation=activation, **normalisation)


@pytest.mark.parametrize('seed', range(4))
@pytest.mark.parametrize('hidden, activation', [((32, 32), 'tanh'), ((64, 48), 'relu'), ((7,), 'tanh'),
                                                ((16, 16, 16), 'relu')])
def test_numpy_forward_equals_torch_forward_on_random_weights(seed, hidden, activation):
    network = torch_mlp(hidden, activation, seed)
    model = numpy_twin(network, activation)
    inputs = np.random.RandomState(seed).uniform(-3, 3, size=(200, 2))
    with torch.no_grad():
        expected = network(torch.from_numpy(inputs)).numpy()[:, 0]
    actual = model.predict_normalised_output(inputs)
    np.testing.assert_allclose(actual, expected, rtol=0, atol=1e-6)
    assert np.max(np.abs(expected)) > 1e-3  # the comparison is not between two near-zero vectors


@pytest.mark.parametrize('transform', ['identity', 'log'])
def test_predict_applies_the_input_and_output_normalisation(transform):
    network = torch_mlp((16, 16), 'tanh', seed=1)
    model = numpy_twin(network, 'tanh', input_offset=(1.6e9, 1.4), input_scale=(3.5e8, 0.7),
                       output_offset=2.5, output_scale=0.4, output_transform=transform)
    f_hz = np.array([1.1136e9, 1.5e9, 2.2656e9])
    s_max_mps = np.array([0.4, 1.3, 2.4])
    normalised = np.stack([(f_hz - 1.6e9) / 3.5e8, (s_max_mps - 1.4) / 0.7], axis=1)
    with torch.no_grad():
        raw = network(torch.from_numpy(normalised)).numpy()[:, 0]
    expected = 2.5 + 0.4 * raw
    if transform == 'log':
        expected = np.exp(expected)
    np.testing.assert_allclose(model.predict(f_hz, s_max_mps), expected, rtol=1e-12)


def test_predict_broadcasts_and_keeps_the_grid_shape():
    model = numpy_twin(torch_mlp((8,), 'tanh', 0), 'tanh', input_offset=(1.6e9, 1.4), input_scale=(3e8, 0.7))
    f_grid, s_grid = np.meshgrid([1.2e9, 1.6e9, 2.0e9], [0.4, 0.8, 1.2, 1.6], indexing='ij')
    grid = model.predict(f_grid, s_grid)
    assert grid.shape == (3, 4)
    assert model.predict(1.6e9, np.array([0.4, 0.8, 1.2, 1.6])).shape == (4,)
    np.testing.assert_allclose(model.predict(1.6e9, np.array([0.4, 0.8, 1.2, 1.6])), grid[1])


def test_save_load_round_trip_is_exact(tmp_path):
    model = numpy_twin(torch_mlp((32, 32), 'relu', 3), 'relu', input_offset=(1.6e9, 1.4),
                       input_scale=(3e8, 0.7), output_offset=-0.6, output_scale=1.1, output_transform='log')
    model.training = {'mae': 0.01, 'seed': 3}
    path = str(tmp_path / 'rd_model.json')
    model.save(path)
    loaded = MlpModel.load(path)
    f_hz = np.linspace(1.1e9, 2.3e9, 30)
    s_max_mps = np.linspace(0.4, 2.4, 30)
    assert np.array_equal(loaded.predict(f_hz, s_max_mps), model.predict(f_hz, s_max_mps))
    assert loaded.target == 'power_w' and loaded.activation == 'relu' and loaded.output_transform == 'log'
    assert loaded.training == {'mae': 0.01, 'seed': 3}
    assert loaded.hidden_sizes == [32, 32]
    document = json.loads((tmp_path / 'rd_model.json').read_text())
    assert document['format'] == 'pecc_ros1.mlp' and document['format_version'] == 1


def saved_document(tmp_path):
    model = numpy_twin(torch_mlp((4, 3), 'tanh', 0), 'tanh')
    path = tmp_path / 'model.json'
    model.save(str(path))
    return path, json.loads(path.read_text())


@pytest.mark.parametrize('change, field', [
    (lambda d: d['layers'][1].update(weight=[[0.0] * 5] * 3), 'layers[1].weight'),
    (lambda d: d['layers'][0].update(bias=[0.0] * 3), 'layers[0].bias'),
    (lambda d: d['layers'].pop(), 'layers[1]'),
    (lambda d: d.update(activation='sigmoid'), 'activation'),
    (lambda d: d.update(format_version=2), 'format_version'),
    (lambda d: d.update(input_scale=[1.0, 0.0]), 'input_scale'),
    (lambda d: d.update(output_transform='sqrt'), 'output_transform'),
    (lambda d: d.pop('target'), 'target'),
    (lambda d: d['layers'][0].update(weight=[[1.0, 2.0], [3.0]]), 'layers[0].weight'),
])
def test_load_names_the_file_and_the_bad_field(tmp_path, change, field):
    path, document = saved_document(tmp_path)
    change(document)
    path.write_text(json.dumps(document))
    with pytest.raises(ModelError) as error:
        MlpModel.load(str(path))
    assert str(path) in str(error.value)
    assert field in str(error.value)


def test_load_of_a_non_json_or_missing_file_is_a_model_error(tmp_path):
    path = tmp_path / 'model.json'
    path.write_text('{"format": ')
    with pytest.raises(ModelError, match='not valid JSON'):
        MlpModel.load(str(path))
    with pytest.raises(ModelError, match='cannot read'):
        MlpModel.load(str(tmp_path / 'absent.json'))


def test_the_runtime_path_never_imports_torch(tmp_path):
    # The node side (load a model, predict, build a table) must work where torch is not installed.
    model = numpy_twin(torch_mlp((8,), 'tanh', 0), 'tanh', input_offset=(1.6e9, 1.4), input_scale=(3e8, 0.7),
                       output_transform='log')
    path = str(tmp_path / 'model.json')
    model.save(path)
    rd_model = MlpModel.load(path)
    rd_model.target = 'rd_m'
    rd_path = str(tmp_path / 'rd.json')
    rd_model.save(rd_path)
    script = (
        'import sys\n'
        'from pecc_ros1.models import base, cli, mlp, training\n'
        'from pecc_ros1 import sweep_log\n'
        'power = base.load_model("pecc_ros1.models.mlp:MlpModel", %r)\n'
        'rd = base.load_model("pecc_ros1.models.mlp:MlpModel", %r)\n'
        'table = training.lookup_table(power, rd, [1.2e9, 2.0e9], [0.4, 0.8])\n'
        'assert table.pair_count == 4\n'
        'assert "torch" not in sys.modules, "torch was imported"\n' % (path, rd_path))
    environment = dict(os.environ, PYTHONPATH=REPO)
    subprocess.check_call([sys.executable, '-c', script], env=environment, cwd=str(tmp_path))
