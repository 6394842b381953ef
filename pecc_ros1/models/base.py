"""The model plugin interface: a model predicts one quantity of the robot for any (f, s_max) pair.

PECC needs, for every pair of the table P = F x S, the total power [W] and the reaction distance [m]
(and, for the evaluation's oracle, the average speed [m/s]). Each quantity comes from its own model, so
a user can replace one without touching the others. A model class is named by a spec 'module:Class'
(e.g. 'pecc_ros1.models.mlp:MlpModel', the default) and provides:

``target`` (str, an instance attribute)
    The column it predicts: 'power_w', 'rd_m' or 'avg_speed_mps'.
``predict(f_hz, s_max_mps) -> numpy.ndarray``
    Vectorised: f_hz [Hz] and s_max_mps [m/s] are float arrays of one shape (or broadcastable);
    returns floats of the broadcast shape, in the target's unit. Runs with numpy only (never torch):
    tables are built from it on the robot.
``save(path)``
    Writes the model to path (one file; siblings with the same stem are allowed).
``load(path)`` (classmethod)
    Reads what save() wrote and returns the model; raises ModelError naming the file and the field.
``fit(f_hz, s_max_mps, values, target, seed=0, progress=False, **options)`` (classmethod, optional)
    Trains a model on one value per run (arrays of equal length); needed only to train the class with
    ``train_models --model-class module:Class``. It may import heavy libraries (torch) inside.

Subclassing PairModel is optional: load_model() checks the methods, not the ancestry.
"""
import importlib
from typing import Any

import numpy as np

DEFAULT_MODEL_SPEC = 'pecc_ros1.models.mlp:MlpModel'
KNOWN_TARGETS = ('power_w', 'rd_m', 'avg_speed_mps')


class ModelError(ValueError):
    """A model that cannot be loaded or used; the message names the spec or the file and the field."""


class PairModel(object):
    """Base class for models of one quantity over (f_hz, s_max_mps); see the module docstring."""

    target = ''  # type: str

    def predict(self, f_hz, s_max_mps):
        # type: (np.ndarray, np.ndarray) -> np.ndarray
        raise NotImplementedError('%s does not implement predict()' % type(self).__name__)

    def save(self, path):
        # type: (str) -> None
        raise NotImplementedError('%s does not implement save()' % type(self).__name__)

    @classmethod
    def load(cls, path):
        # type: (str) -> PairModel
        raise NotImplementedError('%s does not implement load()' % cls.__name__)


def resolve_model_class(spec, require_fit=False):
    # type: (str, bool) -> Any
    """The class named by spec 'module:Class'; ModelError (naming the spec) if missing or incomplete."""
    module_name, separator, class_name = str(spec).partition(':')
    if not separator or not module_name or not class_name:
        raise ModelError("model spec %r: expected 'module:Class', e.g. %r" % (spec, DEFAULT_MODEL_SPEC))
    try:
        module = importlib.import_module(module_name)
    except (ImportError, TypeError) as error:  # TypeError: a relative name ('.mlp')
        raise ModelError('model spec %r: cannot import module %s: %s' % (spec, module_name, error))
    model_class = getattr(module, class_name, None)
    if model_class is None:
        raise ModelError('model spec %r: module %s has no attribute %s' % (spec, module_name, class_name))
    if not isinstance(model_class, type):
        raise ModelError('model spec %r: %s is not a class' % (spec, class_name))
    required = ('predict', 'save', 'load') + (('fit',) if require_fit else ())
    lacking = [name for name in required if not _implements(model_class, name)]
    if lacking:
        raise ModelError('model spec %r: class %s does not implement %s (see pecc_ros1.models.base)'
                         % (spec, class_name, ', '.join(lacking)))
    return model_class


def load_model(spec, path):
    # type: (str, str) -> Any
    """Load the model saved at path with the class named by spec, and check that it is usable."""
    model_class = resolve_model_class(spec)
    model = model_class.load(path)
    check_model(model, where='%s (loaded with %s)' % (path, spec))
    return model


def check_model(model, where, expected_target=None):
    # type: (Any, str, Any) -> None
    """Raise ModelError unless model has a target name (the expected one, if given) and a predict()."""
    target = getattr(model, 'target', None)
    if not isinstance(target, str) or not target:
        raise ModelError('%s: the model has no target name (power_w, rd_m or avg_speed_mps)' % where)
    if expected_target is not None and target != expected_target:
        raise ModelError('%s: the model predicts %s, expected %s' % (where, target, expected_target))
    if not callable(getattr(model, 'predict', None)):
        raise ModelError('%s: the model has no predict()' % where)


def predict_checked(model, f_hz, s_max_mps):
    # type: (Any, np.ndarray, np.ndarray) -> np.ndarray
    """model.predict() with its output checked: finite floats of the inputs' broadcast shape."""
    f_hz = np.asarray(f_hz, dtype=float)
    s_max_mps = np.asarray(s_max_mps, dtype=float)
    shape = np.broadcast(f_hz, s_max_mps).shape
    values = np.asarray(model.predict(f_hz, s_max_mps), dtype=float)
    if values.shape != shape:
        raise ModelError('model %s (%s): predict() returned shape %s for inputs of shape %s'
                         % (type(model).__name__, model.target, values.shape, shape))
    if not np.all(np.isfinite(values)):
        raise ModelError('model %s (%s): predict() returned %d non-finite value(s)'
                         % (type(model).__name__, model.target, int(np.sum(~np.isfinite(values)))))
    return values


def _implements(model_class, name):
    # type: (Any, str) -> bool
    """True if model_class defines name itself, not only through PairModel's NotImplementedError."""
    attribute = getattr(model_class, name, None)
    if not callable(attribute):
        return False
    for klass in model_class.__mro__:
        if name in vars(klass):
            return klass is not PairModel
    return False
