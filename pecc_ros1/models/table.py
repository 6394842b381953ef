"""The lookup table from saved models, built with numpy alone.

One implementation for train_models (it writes its profile.csv through profile_from_models, from the
files it has just saved), models_table (a table for another grid, e.g. on the robot) and pecc_node
(~models_dir: the table built at start over the robot's frequencies).

A models directory is what train_models writes::

    power_model.json, rd_model.json   required
    avg_speed_model.json              optional: the column avg_speed_mps (the evaluation's oracle)
    training_report.json              optional: where the models come from (the profile's provenance
                                      lines), their classes, the profiled frequencies and ranges

Without training_report.json the models load with the default class (or the one given) and the
provenance says their training is unknown. Nothing here imports torch, nor does anything it imports
(the robot has none).
"""
import datetime
import io
import json
import logging
import math
import os
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

from pecc_ros1.hardware.cpufreq import CpuFreq, CpuFreqError
from pecc_ros1.models.base import (DEFAULT_MODEL_SPEC, ModelError, check_model, load_model, predict_checked,
                                   resolve_model_class)
from pecc_ros1.pair_grid import F_MATCH_TOLERANCE_HZ, F_WINDOW_HZ, MAX_SPEED_CAPS, MIN_PLAUSIBLE_F_HZ, PAPER_S_RANGE_MPS
from pecc_ros1.profile import Profile, rails_comment

LOGGER = logging.getLogger(__name__)

# target -> the file train_models saves its model in
MODEL_FILES = (('power_w', 'power_model.json'), ('rd_m', 'rd_model.json'),
               ('avg_speed_mps', 'avg_speed_model.json'))
REQUIRED_TARGETS = ('power_w', 'rd_m')
REPORT_FILE = 'training_report.json'
PROFILE_FILE = 'profile.csv'
UNITS = {'power_w': 'W', 'rd_m': 'm', 'avg_speed_mps': 'm/s'}
DEFAULT_S_MIN_MPS, DEFAULT_S_MAX_MPS = PAPER_S_RANGE_MPS
DEFAULT_S_STEP_MPS = 0.04
POWER_FLOOR_W = 1e-3
SPEED_FLOOR_MPS = 1e-3

# What provenance_lines() and the frequency choice read from training_report.json, checked at load:
# (dotted field name, its JSON type or _NUMBER).
_NUMBER = 'a number'
_Fields = Tuple[Tuple[str, Union[type, str]], ...]
_REPORT_FIELDS = (('date', str), ('runs_file', str), ('runs_sha256', str), ('runs', int), ('succeeded', int),
                  ('pairs_profiled', int), ('profiled_f_hz', list), ('model_specs', dict), ('models', dict)
                  )  # type: _Fields
_TARGET_REPORT_FIELDS = (('model', str), ('seed', int), ('train', dict), ('train.mae', _NUMBER),
                         ('train.mape_pct', _NUMBER), ('run_noise_mae', _NUMBER), ('f_hz_range', list),
                         ('s_max_mps_range', list))  # type: _Fields
_VALIDATION_FIELDS = (('pairs', int), ('mae', _NUMBER), ('mape_pct', _NUMBER))  # type: _Fields


class TableError(ValueError):
    """A grid or a models directory that cannot make a table; the message names the option or file."""


class ModelSet(object):
    """The models of one directory: {target: model}, their files, and training_report.json (or None)."""

    def __init__(self, directory, models, files, report):
        # type: (str, Dict[str, Any], Dict[str, str], Optional[Dict[str, Any]]) -> None
        self.directory = directory
        self.models = models
        self.files = files
        self.report = report

    def profiled_range(self, key):
        # type: (str) -> Optional[Tuple[float, float]]
        """The (low, high) of key ('f_hz_range' or 's_max_mps_range') over every model's training data,
        from the report, else from the models' own training metadata (MlpModel keeps it); None if unknown."""
        ranges = []
        for target, model in self.models.items():
            if self.report is not None:
                candidate = self.report['models'][target].get(key)
            else:
                training = getattr(model, 'training', None)
                candidate = training.get(key) if isinstance(training, dict) else None
            if _is_range(candidate):
                ranges.append((float(candidate[0]), float(candidate[1])))
        if not ranges:
            return None
        return min(r[0] for r in ranges), max(r[1] for r in ranges)


# ---------------------------------------------------------------------- loading
def load_models_dir(directory, model_spec=None):
    # type: (str, Optional[str]) -> ModelSet
    """The models train_models saved in directory; model_spec ('module:Class') overrides the classes the
    report names (default MlpModel without a report). ModelError/TableError name the file and the field."""
    if not os.path.isdir(directory):
        raise TableError('%s: the models directory does not exist' % directory)
    report = read_training_report(os.path.join(directory, REPORT_FILE))
    if report is not None:
        targets = sorted(report['models'])
    else:
        targets = [t for t, name in MODEL_FILES
                   if t in REQUIRED_TARGETS or os.path.exists(os.path.join(directory, name))]
    models, files = {}, {}
    for target in targets:
        path = os.path.join(directory, dict(MODEL_FILES)[target])
        if not os.path.exists(path):
            raise TableError('%s: missing (the %s model%s)' % (
                path, target, ', listed in %s' % REPORT_FILE if report is not None else ''))
        model = load_model(_model_spec(directory, target, report, model_spec, path), path)
        check_model(model, path, expected_target=target)
        models[target], files[target] = model, path
    return ModelSet(directory, models, files, report)


def _model_spec(directory, target, report, model_spec, path):
    # type: (str, str, Optional[Dict[str, Any]], Optional[str], str) -> str
    """The class spec for target's model, checked to resolve; a bad one is a ModelError naming where it
    was given: the report's field model_specs.<target>, else the model file."""
    reported = report['model_specs'].get(target) if report is not None and not model_spec else None
    spec = model_spec or reported or DEFAULT_MODEL_SPEC
    try:
        resolve_model_class(spec)
    except ModelError as error:
        where = '%s: field model_specs.%s' % (os.path.join(directory, REPORT_FILE), target) if reported else path
        raise ModelError('%s: %s' % (where, error))
    return spec


def read_training_report(path):
    # type: (str) -> Optional[Dict[str, Any]]
    """training_report.json checked for the fields the table uses; None when there is none."""
    if not os.path.exists(path):
        return None
    try:
        with io.open(path, 'r', encoding='utf-8') as stream:
            document = json.load(stream)
    except (IOError, OSError) as error:
        raise ModelError('%s: cannot read it: %s' % (path, error))
    except (ValueError, RecursionError) as error:  # RecursionError: nested deeper than json can parse
        raise ModelError('%s: not valid JSON: %s' % (path, error))
    if not isinstance(document, dict):
        raise ModelError('%s: expected a JSON object' % path)
    for name, kind in _REPORT_FIELDS:
        _report_field(document, name, kind, path)
    known = dict(MODEL_FILES)
    for target, report in document['models'].items():
        if target not in known:
            raise ModelError('%s: field models.%s: not a target (%s)' % (path, target, ', '.join(sorted(known))))
        if not isinstance(report, dict):
            raise ModelError('%s: field models.%s: expected an object' % (path, target))
        for name, kind in _TARGET_REPORT_FIELDS:
            _report_field(document, 'models.%s.%s' % (target, name), kind, path)
        if report.get('validation') is not None:
            for name, kind in _VALIDATION_FIELDS:
                _report_field(document, 'models.%s.validation.%s' % (target, name), kind, path)
    absent = [t for t in REQUIRED_TARGETS if t not in document['models']]
    if absent:
        raise ModelError('%s: field models lacks %s' % (path, ', '.join(absent)))
    rails = document.get('rails')
    if rails is not None and not (isinstance(rails, list) and all(isinstance(name, str) for name in rails)):
        raise ModelError('%s: field rails: expected a list of rail names, got %r' % (path, rails))
    bad_specs = [t for t, spec in document['model_specs'].items() if not isinstance(spec, str)]
    if bad_specs:
        raise ModelError('%s: field model_specs.%s: expected a module:Class string' % (path, bad_specs[0]))
    if not all(_is_number(f) for f in document['profiled_f_hz']) or not document['profiled_f_hz']:
        raise ModelError('%s: field profiled_f_hz: expected a non-empty list of numbers [Hz]' % path)
    return document


def _report_field(document, dotted_name, kind, path):
    # type: (Dict[str, Any], str, Any, str) -> Any
    value = document  # type: Any
    for name in dotted_name.split('.'):
        if not isinstance(value, dict) or name not in value:
            raise ModelError('%s: field %s is missing' % (path, dotted_name))
        value = value[name]
    if kind is _NUMBER:
        ok = _is_number(value)
    elif kind is int:
        ok = isinstance(value, int) and not isinstance(value, bool)
    else:
        ok = isinstance(value, kind)
    if not ok:
        expected = kind if kind is _NUMBER else 'a JSON %s' % {str: 'string', int: 'integer', list: 'list',
                                                               dict: 'object'}[kind]
        raise ModelError('%s: field %s: expected %s, got %r' % (path, dotted_name, expected, value))
    return value


# ---------------------------------------------------------------------- the grid
def parse_f_hz_list(text, option='--f-hz'):
    # type: (str, str) -> List[float]
    """Comma-separated frequencies [Hz] -> ascending distinct values; TableError naming option."""
    try:
        values = [float(cell) for cell in str(text).split(',') if cell.strip()]
    except ValueError:
        raise TableError('%s: %r is not a comma-separated list of numbers' % (option, text))
    return check_f_hz_list(values, option)


def check_f_hz_list(values, option):
    # type: (Sequence[float], str) -> List[float]
    if not values:
        raise TableError('%s: no frequency given' % option)
    implausible = [v for v in values if not (math.isfinite(v) and v >= MIN_PLAUSIBLE_F_HZ)]
    if implausible:
        raise TableError('%s: %g is below 10 MHz: give frequencies in Hz (sysfs kHz x 1000)' % (option, implausible[0]))
    return sorted({float(v) for v in values})


def speed_grid(s_min_mps, s_max_mps, s_step_mps, options=('--s-min', '--s-max', '--s-step')):
    # type: (float, float, float, Sequence[str]) -> List[float]
    """S = s_min, s_min + step, ..., s_max; the span must be a whole number of steps."""
    if not (s_min_mps > 0 and s_max_mps >= s_min_mps and s_step_mps > 0 and math.isfinite(s_max_mps)):
        raise TableError('speed grid: need 0 < %s <= %s and %s > 0, got %g, %g, %g'
                         % (options[0], options[1], options[2], s_min_mps, s_max_mps, s_step_mps))
    steps = (s_max_mps - s_min_mps) / s_step_mps
    if steps + 1 > MAX_SPEED_CAPS:
        raise TableError('speed grid: %g..%g m/s in %g m/s steps is %.4g speed caps, more than %d: take a larger %s'
                         % (s_min_mps, s_max_mps, s_step_mps, steps + 1, MAX_SPEED_CAPS, options[2]))
    if abs(steps - round(steps)) > 1e-6:
        raise TableError('speed grid: %g..%g m/s is not a whole number of %g m/s steps'
                         % (s_min_mps, s_max_mps, s_step_mps))
    return [round(s_min_mps + s_step_mps * k, 6) for k in range(int(round(steps)) + 1)]


def frequencies_from_cpufreq(cpufreq_root, window_hz):
    # type: (str, Tuple[float, float]) -> List[float]
    """The robot's scaling_available_frequencies [Hz] within window_hz (the models' profiled range: outside
    it they extrapolate); TableError when they cannot be read or none lies in the window."""
    try:
        cpufreq = CpuFreq(cpufreq_root)
        available = cpufreq.available_frequencies_hz()
        has_table = cpufreq.has_frequency_table()
    except CpuFreqError as error:
        raise TableError('the robot\'s frequencies: %s' % error)
    if not has_table:
        raise TableError('%s: the cpufreq driver lists no scaling_available_frequencies (only bounds)'
                         % cpufreq_root)
    low, high = window_hz
    chosen = [f for f in available if low - F_MATCH_TOLERANCE_HZ <= f <= high + F_MATCH_TOLERANCE_HZ]
    if not chosen:
        raise TableError('%s: no available frequency lies in the profiled range %.0f..%.0f Hz (available: %s)'
                         % (cpufreq_root, low, high, ', '.join('%.0f' % f for f in available)))
    return chosen


# ---------------------------------------------------------------------- the table
def profile_from_models(models_dir, f_hz_list=None, cpufreq_root=None, s_min_mps=DEFAULT_S_MIN_MPS,
                        s_max_mps=DEFAULT_S_MAX_MPS, s_step_mps=DEFAULT_S_STEP_MPS, model_spec=None,
                        tool='models_table', speed_options=('--s-min', '--s-max', '--s-step'),
                        f_advice='give --f-hz'):
    # type: (str, Optional[Sequence[float]], Optional[str], float, float, float, Optional[str], str, Sequence[str], str) -> Profile
    """The Profile over F x S from the models saved in models_dir.

    F: f_hz_list if given; else the robot's available frequencies under cpufreq_root within the models'
    profiled frequency range (the paper's 1.11..2.27 GHz when unknown); else the profiled frequencies
    (training_report.json). S: s_min..s_max in s_step. Raises TableError or ModelError; speed_options
    name the speeds in messages, f_advice says where else to take the frequencies from.
    """
    s_list_mps = speed_grid(s_min_mps, s_max_mps, s_step_mps, speed_options)
    model_set = load_models_dir(models_dir, model_spec)
    if f_hz_list is not None:
        f_hz = check_f_hz_list(list(f_hz_list), 'frequencies')
    elif cpufreq_root is not None:
        try:
            f_hz = frequencies_from_cpufreq(cpufreq_root, model_set.profiled_range('f_hz_range') or F_WINDOW_HZ)
        except TableError as error:
            raise TableError('%s; %s' % (error, f_advice))
    elif model_set.report is not None:
        f_hz = sorted(float(f) for f in model_set.report['profiled_f_hz'])
    else:
        raise TableError('%s: no %s to take the profiled frequencies from; %s'
                         % (models_dir, REPORT_FILE, f_advice))
    return table_from_model_set(model_set, f_hz, s_list_mps, tool)


def table_from_model_set(model_set, f_hz_list, s_list_mps, tool):
    # type: (ModelSet, Sequence[float], Sequence[float], str) -> Profile
    _warn_extrapolation(model_set, f_hz_list, s_list_mps)
    comments = provenance_lines(model_set, f_hz_list, s_list_mps, tool)
    extra = {t: m for t, m in model_set.models.items() if t not in REQUIRED_TARGETS}
    return lookup_table(model_set.models['power_w'], model_set.models['rd_m'], f_hz_list, s_list_mps,
                        extra_models=extra, source='models in %s' % os.path.abspath(model_set.directory),
                        comments=comments)


def provenance_lines(model_set, f_hz_list, s_list_mps, tool):
    # type: (ModelSet, Sequence[float], Sequence[float], str) -> List[str]
    """The profile's '#' lines: where the models come from and how good they are, the grid, and who built
    the table when (train_models' own table has the same lines)."""
    report = model_set.report
    directory = os.path.abspath(model_set.directory)
    if report is not None:
        lines = ['generated by pecc_ros1 train_models on %s' % report['date'],
                 'runs: %s (sha256 %s): %d runs, %d succeeded, %d pairs'
                 % (report['runs_file'], report['runs_sha256'], report['runs'], report['succeeded'],
                    report['pairs_profiled'])]
    else:
        lines = ['models: %s (no %s: their training is not known)' % (directory, REPORT_FILE)]
    if report is not None and report.get('platform'):
        lines.append(str(report['platform']))   # 'platform: nvpmodel mode 0 MAXN; cpus online 0-7 of 8'
    lines.append('grid: %d frequencies %.0f..%.0f Hz x %d speeds %g..%g m/s'
                 % (len(f_hz_list), f_hz_list[0], f_hz_list[-1], len(s_list_mps), s_list_mps[0], s_list_mps[-1]))
    if report is not None and report.get('rails'):
        lines.append(rails_comment(report['rails']))   # 'rails: cpu, motors': what power_w sums
    for target in sorted(model_set.models):
        if report is not None:
            lines.append(target_line(target, report['models'][target]))
        else:
            lines.append('%s: %s from %s' % (target, type(model_set.models[target]).__name__,
                                             model_set.files[target]))
    lines.append('table: built by pecc_ros1 %s on %s from the models in %s' % (tool, utc_now(), directory))
    return lines


def target_line(target, report):
    # type: (str, Dict[str, Any]) -> str
    """One model's provenance line: its class, seed and errors (train, validation, run noise)."""
    unit = UNITS.get(target, '')
    text = '%s: %s seed %d; train MAE %.4g %s, MAPE %.2f %%' % (
        target, report['model'], report['seed'], report['train']['mae'], unit, report['train']['mape_pct'])
    if report.get('validation'):
        text += '; validation (%d unseen pairs) MAE %.4g %s, MAPE %.2f %%' % (
            report['validation']['pairs'], report['validation']['mae'], unit, report['validation']['mape_pct'])
    return text + '; run noise MAE %.4g %s' % (report['run_noise_mae'], unit)


def lookup_table(power_model, rd_model, f_hz_list, s_list_mps, extra_models=None, source='<models>',
                 comments=None):
    # type: (Any, Any, Sequence[float], Sequence[float], Any, str, Optional[List[str]]) -> Profile
    """The Profile over F x S from the models: power clipped > 0, rd and extra columns clipped >= 0.

    extra_models: a list of models (each becomes the column named by its target) or a dict
    {column: model}. avg_speed_mps is also clipped to <= s_max (the cap bounds the average speed).
    """
    check_model(power_model, 'the power model', expected_target='power_w')
    check_model(rd_model, 'the reaction-distance model', expected_target='rd_m')
    f_hz = np.asarray(f_hz_list, dtype=float)
    s_max_mps = np.asarray(s_list_mps, dtype=float)
    f_grid, s_grid = np.meshgrid(f_hz, s_max_mps, indexing='ij')
    power_w = _clipped('power_w', predict_checked(power_model, f_grid, s_grid), POWER_FLOOR_W, None)
    rd_m = _clipped('rd_m', predict_checked(rd_model, f_grid, s_grid), 0.0, None)
    extra = {}
    for name, model in _named_models(extra_models):
        if name in ('power_w', 'rd_m', 'f_hz', 's_max'):
            raise ModelError('extra model column %s clashes with a profile column' % name)
        check_model(model, 'the %s model' % name)
        values = predict_checked(model, f_grid, s_grid)
        if name == 'avg_speed_mps':
            extra[name] = _clipped(name, values, SPEED_FLOOR_MPS, s_grid)
        else:
            extra[name] = _clipped(name, values, 0.0, None)
    return Profile(f_hz, s_max_mps, power_w, rd_m, extra=extra, source=source, comments=comments)


def utc_now():
    # type: () -> str
    return datetime.datetime.now(datetime.timezone.utc).strftime('%Y-%m-%dT%H:%M:%SZ')


def _warn_extrapolation(model_set, f_hz_list, s_list_mps):
    # type: (ModelSet, Sequence[float], Sequence[float]) -> None
    for name, table, key, unit in (('frequencies', f_hz_list, 'f_hz_range', 'Hz'),
                                   ('speeds', s_list_mps, 's_max_mps_range', 'm/s')):
        profiled = model_set.profiled_range(key)
        if profiled is None:
            continue
        low, high = profiled
        outside = [v for v in table if v < low * (1 - 1e-9) or v > high * (1 + 1e-9)]
        if outside:
            LOGGER.warning('%d table %s lie outside the profiled range %g..%g %s: the models extrapolate there',
                           len(outside), name, low, high, unit)


def _named_models(extra_models):
    if not extra_models:
        return []
    if isinstance(extra_models, dict):
        return sorted(extra_models.items())
    return [(model.target, model) for model in extra_models]


def _clipped(name, values, low, high):
    # type: (str, np.ndarray, float, Any) -> np.ndarray
    clipped = np.maximum(values, low)
    if high is not None:
        clipped = np.minimum(clipped, high)
    changed = int(np.sum(clipped != values))
    if changed:
        LOGGER.warning('lookup table: %d of %d %s predictions clipped into the physical range',
                       changed, values.size, name)
    return clipped


def _is_number(value):
    # type: (Any) -> bool
    """A JSON number a float holds finitely: not a bool, NaN, infinity, nor an integer past 1e308."""
    if not isinstance(value, (int, float)) or isinstance(value, bool):
        return False
    try:
        return math.isfinite(value)
    except OverflowError:
        return False


def _is_range(value):
    # type: (Any) -> bool
    return isinstance(value, (list, tuple)) and len(value) == 2 and all(_is_number(v) for v in value)
