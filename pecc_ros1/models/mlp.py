"""The default model: a small multilayer perceptron over (f, s_max), evaluated with numpy.

Forward pass, with x = (f_hz, s_max_mps)::

    z0 = (x - input_offset) / input_scale                   (standardised inputs)
    z(k+1) = act(W_k z_k + b_k)  for the hidden layers;   y_n = W_last z + b_last
    y = output_offset + output_scale * y_n                   (output_transform 'identity')
    y = exp(output_offset + output_scale * y_n)              (output_transform 'log': y > 0 always)

The saved format is one JSON file (torch-free, readable on the robot with numpy alone)::

    {"format": "pecc_ros1.mlp", "format_version": 1, "target": "power_w",
     "inputs": ["f_hz", "s_max_mps"], "input_offset": [..2], "input_scale": [..2],
     "output_transform": "log", "output_offset": .., "output_scale": ..,
     "activation": "tanh", "layers": [{"weight": [[..]], "bias": [..]}, ...],
     "training": {MAE, MAPE, data hash, seed, date, ...}}

Each weight is (outputs x inputs), as torch.nn.Linear stores it. MlpModel.fit prepares the data here and
trains with torch in pecc_ros1.models.mlp_torch, imported only then: loading and predicting never import
torch. The training around it (splits, reports, plots) is pecc_ros1.models.training.
"""
import io
import json
import math
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

from pecc_ros1.models.base import ModelError, PairModel

FORMAT_NAME = 'pecc_ros1.mlp'
FORMAT_VERSION = 1
INPUT_NAMES = ('f_hz', 's_max_mps')
ACTIVATIONS = {
    'tanh': np.tanh,
    'relu': lambda values: np.maximum(values, 0.0),
}  # type: Dict[str, Callable[[np.ndarray], np.ndarray]]
OUTPUT_TRANSFORMS = ('identity', 'log')
DEFAULT_HIDDEN = (64, 64)
DEFAULT_EPOCHS = 1500
DEFAULT_LR = 0.01
DEFAULT_ACTIVATION = 'tanh'

Layer = Tuple[np.ndarray, np.ndarray]
Floats = Union[Sequence[float], np.ndarray]


class MlpModel(PairModel):
    """An MLP for one target; layers is a list of (weight (out x in), bias (out,)) arrays."""

    def __init__(self, target, layers, activation='tanh', input_offset=(0.0, 0.0), input_scale=(1.0, 1.0),
                 output_offset=0.0, output_scale=1.0, output_transform='identity', training=None,
                 source='<memory>'):
        # type: (str, Sequence[Layer], str, Floats, Floats, float, float, str, Optional[Dict[str, Any]], str) -> None
        self.target = target
        self.layers = [(np.array(w, dtype=float), np.array(b, dtype=float)) for w, b in layers]
        self.activation = activation
        self.input_offset = np.array(input_offset, dtype=float)
        self.input_scale = np.array(input_scale, dtype=float)
        self.output_offset = float(output_offset)
        self.output_scale = float(output_scale)
        self.output_transform = output_transform
        self.training = dict(training or {})
        _validate(self, source)

    @property
    def hidden_sizes(self):
        # type: () -> List[int]
        return [int(w.shape[0]) for w, _ in self.layers[:-1]]

    def predict(self, f_hz, s_max_mps):
        # type: (np.ndarray, np.ndarray) -> np.ndarray
        f_hz, s_max_mps = np.broadcast_arrays(np.asarray(f_hz, dtype=float), np.asarray(s_max_mps, dtype=float))
        inputs = np.stack([f_hz.ravel(), s_max_mps.ravel()], axis=1)
        return self.predict_normalised_output(self.normalise_inputs(inputs), denormalise=True).reshape(f_hz.shape)

    def normalise_inputs(self, inputs):
        # type: (np.ndarray) -> np.ndarray
        """(n x 2) array of (f_hz, s_max_mps) -> the network's standardised inputs."""
        return (inputs - self.input_offset) / self.input_scale

    def predict_normalised_output(self, normalised_inputs, denormalise=False):
        # type: (np.ndarray, bool) -> np.ndarray
        """The network on standardised inputs (n x 2): its raw output (n,), or the target if denormalise."""
        activation = ACTIVATIONS[self.activation]
        values = normalised_inputs.T
        for weight, bias in self.layers[:-1]:
            values = activation(weight.dot(values) + bias[:, None])
        weight, bias = self.layers[-1]
        raw = (weight.dot(values) + bias[:, None])[0]
        if not denormalise:
            return raw
        return self.output_from_normalised(raw)

    def output_from_normalised(self, raw):
        # type: (np.ndarray) -> np.ndarray
        value = self.output_offset + self.output_scale * raw
        return np.exp(value) if self.output_transform == 'log' else value

    @classmethod
    def fit(cls, f_hz, s_max_mps, values, target, seed=0, progress=False, hidden=DEFAULT_HIDDEN,
            epochs=DEFAULT_EPOCHS, lr=DEFAULT_LR, activation=DEFAULT_ACTIVATION, output_transform='auto',
            progress_label=None):
        # type: (np.ndarray, np.ndarray, np.ndarray, str, int, bool, Sequence[int], int, float, str, str, Optional[str]) -> MlpModel
        """Train on one value per run with torch (Adam, MSE, full batch, cosine-decayed lr); the model
        returned is torch-free.

        output_transform 'auto' trains on log(values) when all values are positive: the loss then weighs
        relative errors, so small reaction distances are fitted as well as large ones.
        """
        inputs = np.stack([np.asarray(f_hz, float), np.asarray(s_max_mps, float)], axis=1)
        values = np.asarray(values, dtype=float)
        if inputs.shape[0] != values.size or values.size == 0:
            raise ModelError('MlpModel.fit(%s): %d inputs for %d values' % (target, inputs.shape[0], values.size))
        if int(epochs) < 1:
            raise ModelError('MlpModel.fit(%s): epochs must be at least 1, got %r' % (target, epochs))
        transform = _choose_transform(output_transform, values, target)
        outputs = np.log(values) if transform == 'log' else values
        input_offset, input_scale = _standardisation(inputs)
        output_offset, output_scale = _standardisation(outputs[:, None])
        model = cls(target, _initial_layers(hidden), activation, input_offset, input_scale,
                    float(output_offset[0]), float(output_scale[0]), transform)
        from pecc_ros1.models import mlp_torch  # lazily: only training needs torch
        layers, loss_value, torch_version = mlp_torch.train_layers(
            model.normalise_inputs(inputs), (outputs - model.output_offset) / model.output_scale, hidden, activation,
            epochs, lr, seed, progress, progress_label or target)
        if not math.isfinite(loss_value):
            raise ModelError('MlpModel.fit(%s): training diverged (loss %r); try a lower lr' % (target, loss_value))
        model.layers = layers
        model.training = {'hidden': list(hidden), 'epochs': int(epochs), 'lr': float(lr), 'activation': activation,
                          'optimiser': 'Adam', 'loss': 'mse', 'final_loss_normalised': loss_value,
                          'torch_version': torch_version}
        return model

    # ------------------------------------------------------------------ persistence
    def to_json_dict(self):
        # type: () -> Dict[str, Any]
        return {
            'format': FORMAT_NAME,
            'format_version': FORMAT_VERSION,
            'target': self.target,
            'inputs': list(INPUT_NAMES),
            'input_offset': self.input_offset.tolist(),
            'input_scale': self.input_scale.tolist(),
            'output_transform': self.output_transform,
            'output_offset': self.output_offset,
            'output_scale': self.output_scale,
            'activation': self.activation,
            'layers': [{'weight': w.tolist(), 'bias': b.tolist()} for w, b in self.layers],
            'training': self.training,
        }

    def save(self, path):
        # type: (str) -> None
        # One top-level field per line: the metadata stays readable, the weights stay compact.
        document = self.to_json_dict()
        fields = [u'%s: %s' % (json.dumps(name), json.dumps(document[name], sort_keys=True))
                  for name in sorted(document)]
        with io.open(path, 'w', encoding='utf-8') as stream:
            stream.write(u'{\n ' + u',\n '.join(fields) + u'\n}\n')

    @classmethod
    def load(cls, path):
        # type: (str) -> MlpModel
        try:
            with io.open(path, 'r', encoding='utf-8') as stream:
                document = json.load(stream)
        except (IOError, OSError) as error:
            raise ModelError('%s: cannot read the model: %s' % (path, error))
        except (ValueError, RecursionError) as error:  # RecursionError: nested deeper than json can parse
            raise ModelError('%s: not valid JSON: %s' % (path, error))
        return cls.from_json_dict(document, source=path)

    @classmethod
    def from_json_dict(cls, document, source='<json>'):
        # type: (Any, str) -> MlpModel
        if not isinstance(document, dict):
            raise ModelError('%s: expected a JSON object' % source)
        if document.get('format') != FORMAT_NAME:
            raise ModelError('%s: field format: expected %r, got %r' % (source, FORMAT_NAME, document.get('format')))
        if document.get('format_version') != FORMAT_VERSION:
            raise ModelError('%s: field format_version: this code reads version %d, got %r'
                             % (source, FORMAT_VERSION, document.get('format_version')))
        if document.get('inputs') != list(INPUT_NAMES):
            raise ModelError('%s: field inputs: expected %s, got %r'
                             % (source, list(INPUT_NAMES), document.get('inputs')))
        layers_field = _field(document, 'layers', list, source)
        layers = []
        for index, layer in enumerate(layers_field):
            if not isinstance(layer, dict) or 'weight' not in layer or 'bias' not in layer:
                raise ModelError('%s: field layers[%d]: expected an object with weight and bias' % (source, index))
            layers.append((_array(layer['weight'], 'layers[%d].weight' % index, 2, source),
                           _array(layer['bias'], 'layers[%d].bias' % index, 1, source)))
        training = document.get('training', {})
        if not isinstance(training, dict):
            raise ModelError('%s: field training: expected an object' % source)
        return cls(
            target=_field(document, 'target', str, source),
            layers=layers,
            activation=_field(document, 'activation', str, source),
            input_offset=_array(document.get('input_offset'), 'input_offset', 1, source),
            input_scale=_array(document.get('input_scale'), 'input_scale', 1, source),
            output_offset=_number(document.get('output_offset'), 'output_offset', source),
            output_scale=_number(document.get('output_scale'), 'output_scale', source),
            output_transform=_field(document, 'output_transform', str, source),
            training=training,
            source=source)


def _initial_layers(hidden):
    # type: (Sequence[int]) -> List[Layer]
    """Zero placeholders of the right shapes, so the model validates before training fills it."""
    sizes = [len(INPUT_NAMES)] + [int(h) for h in hidden] + [1]
    return [(np.zeros((sizes[i + 1], sizes[i])), np.zeros(sizes[i + 1])) for i in range(len(sizes) - 1)]


def _standardisation(columns):
    # type: (np.ndarray) -> Tuple[np.ndarray, np.ndarray]
    offset = np.mean(columns, axis=0)
    scale = np.std(columns, axis=0)
    # A constant column (one frequency profiled) keeps a scale of its own magnitude: inputs stay O(1).
    constant = scale <= 1e-12 * np.maximum(np.abs(offset), 1.0)
    scale[constant] = np.maximum(np.abs(offset[constant]), 1.0)
    return offset, scale


def _choose_transform(requested, values, target):
    # type: (str, np.ndarray, str) -> str
    if requested == 'auto':
        return 'log' if np.all(values > 0) else 'identity'
    if requested == 'log' and np.any(values <= 0):
        raise ModelError('MlpModel.fit(%s): output_transform log needs positive values' % target)
    if requested not in ('log', 'identity'):
        raise ModelError("MlpModel.fit(%s): output_transform must be 'auto', 'log' or 'identity', got %r"
                         % (target, requested))
    return requested


def _validate(model, source):
    # type: (MlpModel, str) -> None
    if not isinstance(model.target, str) or not model.target:
        raise ModelError('%s: field target must be a non-empty name' % source)
    if model.activation not in ACTIVATIONS:
        raise ModelError('%s: field activation: %r is not one of %s' % (source, model.activation, sorted(ACTIVATIONS)))
    if model.output_transform not in OUTPUT_TRANSFORMS:
        raise ModelError('%s: field output_transform: %r is not one of %s'
                         % (source, model.output_transform, list(OUTPUT_TRANSFORMS)))
    for name in ('input_offset', 'input_scale'):
        values = getattr(model, name)
        if values.shape != (len(INPUT_NAMES),) or not np.all(np.isfinite(values)):
            raise ModelError('%s: field %s must be %d finite numbers' % (source, name, len(INPUT_NAMES)))
    if np.any(model.input_scale <= 0) or not model.output_scale > 0:
        raise ModelError('%s: fields input_scale and output_scale must be positive' % source)
    if not math.isfinite(model.output_offset) or not math.isfinite(model.output_scale):
        raise ModelError('%s: fields output_offset and output_scale must be finite' % source)
    _validate_layers(model.layers, source)


def _validate_layers(layers, source):
    # type: (List[Layer], str) -> None
    if not layers:
        raise ModelError('%s: field layers is empty' % source)
    width = len(INPUT_NAMES)
    for index, (weight, bias) in enumerate(layers):
        if weight.ndim != 2 or weight.shape[1] != width:
            raise ModelError('%s: field layers[%d].weight has shape %s, expected (n, %d)'
                             % (source, index, weight.shape, width))
        if bias.shape != (weight.shape[0],):
            raise ModelError('%s: field layers[%d].bias has shape %s, expected (%d,)'
                             % (source, index, bias.shape, weight.shape[0]))
        if not (np.all(np.isfinite(weight)) and np.all(np.isfinite(bias))):
            raise ModelError('%s: field layers[%d] holds non-finite numbers' % (source, index))
        width = weight.shape[0]
    if width != 1:
        raise ModelError('%s: field layers[%d] has %d outputs, expected 1' % (source, len(layers) - 1, width))


def _field(document, name, kind, source):
    # type: (Dict[str, Any], str, type, str) -> Any
    if name not in document:
        raise ModelError('%s: field %s is missing' % (source, name))
    value = document[name]
    if not isinstance(value, kind):
        raise ModelError('%s: field %s: expected %s, got %r' % (source, name, kind.__name__, value))
    return value


def _number(value, name, source):
    # type: (Any, str, str) -> float
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ModelError('%s: field %s: expected a number, got %r' % (source, name, value))
    try:
        return float(value)
    except OverflowError:  # an integer past 1e308
        raise ModelError('%s: field %s: %d digits, too large for a float' % (source, name, len(str(value))))


def _array(value, name, ndim, source):
    # type: (Any, str, int, str) -> np.ndarray
    if value is None:
        raise ModelError('%s: field %s is missing' % (source, name))
    try:
        array = np.array(value, dtype=float)
    except (TypeError, ValueError, OverflowError):  # OverflowError: an integer past 1e308
        raise ModelError('%s: field %s: not a rectangular array of numbers' % (source, name))
    if array.ndim != ndim:
        raise ModelError('%s: field %s: expected a %d-d array, got shape %s' % (source, name, ndim, array.shape))
    return array
