"""Validation of pecc_node's private parameters, and the mapping of its dynamic_reconfigure config.

ROS-free (no rospy import): the node reads the raw values from the parameter server and hands them here,
so a bad value is refused at start with a message naming the parameter, and the rules are unit-tested
without a master. A raw value is typed Any: it may be anything the parameter server holds.
"""
import math
from collections.abc import Mapping as MappingType
from typing import Any, Dict, List, Mapping, Optional, Sequence

from pecc_ros1.hardware import rail_sets
from pecc_ros1.models import table
from pecc_ros1.policy import MODES, Settings

RAIL_TYPES = ('Float32', 'Float64', 'BatteryState', 'RailPowers')
# The one rail type whose topic carries several rails: each rail picks its name out of every message.
MULTI_RAIL_TYPE = 'RailPowers'
_RAIL_TYPE_ALIASES = {
    'float32': 'Float32', 'std_msgs/float32': 'Float32',
    'float64': 'Float64', 'std_msgs/float64': 'Float64',
    'batterystate': 'BatteryState', 'sensor_msgs/batterystate': 'BatteryState',
    'railpowers': 'RailPowers', 'pecc_ros1/railpowers': 'RailPowers',
}
POSE_SOURCES = ('auto', 'tf', 'feedback')
FREQUENCY_BACKENDS = ('cpufreq', 'nvpmodel', 'nvpmodel_cpufreq', 'none')
CPUFREQ_METHODS = ('userspace', 'minmax')
SOLVERS = ('exact', 'milp')
# The speeds S of a table built from ~models_dir: (parameter, default [m/s]) for s_min, s_max, s_step.
TABLE_SPEED_PARAMS = (('~table_s_min_mps', table.DEFAULT_S_MIN_MPS), ('~table_s_max_mps', table.DEFAULT_S_MAX_MPS),
                      ('~table_s_step_mps', table.DEFAULT_S_STEP_MPS))


class ConfigError(ValueError):
    """A private parameter that cannot be used; the message names the parameter."""


class RailSpec(object):
    """One power rail: its name (ledger, diagnostics), its topic and its message type."""

    __slots__ = ('name', 'topic', 'msg_type')

    def __init__(self, name, topic, msg_type):
        # type: (str, str, str) -> None
        self.name = name
        self.topic = topic
        self.msg_type = msg_type

    def __repr__(self):
        return 'RailSpec(%r, %r, %r)' % (self.name, self.topic, self.msg_type)


def parse_rail_type(value, where):
    # type: (Any, str) -> str
    key = str(value).strip().lower()
    if key not in _RAIL_TYPE_ALIASES:
        raise ConfigError('%s: type %r is not one of %s (std_msgs/Float32 and Float64 in W, '
                          'sensor_msgs/BatteryState as voltage x current, pecc_ros1/RailPowers: several '
                          'rails a message)' % (where, value, ', '.join(RAIL_TYPES)))
    return _RAIL_TYPE_ALIASES[key]


def parse_rails(value, param='~rails'):
    # type: (Any, str) -> List[RailSpec]
    """~rails: a non-empty list of {name, topic, type}; names unique; topic defaults to the name. Only
    RailPowers rails share a topic: two rails of another type on one topic would meter one reading twice."""
    if not isinstance(value, (list, tuple)) or not value:
        raise ConfigError('%s: expected a non-empty list of {name, topic, type}, got %r' % (param, value))
    rails = []  # type: List[RailSpec]
    for index, entry in enumerate(value):
        where = '%s[%d]' % (param, index)
        if not isinstance(entry, MappingType):
            raise ConfigError('%s: expected a mapping {name, topic, type}, got %r' % (where, entry))
        unknown = sorted(str(key) for key in set(entry) - {'name', 'topic', 'type'})  # YAML keys may be numbers
        if unknown:
            raise ConfigError('%s: unknown key(s) %s (allowed: name, topic, type)' % (where, ', '.join(unknown)))
        texts = [key for key in ('name', 'topic', 'type') if isinstance(entry.get(key), (list, tuple, MappingType))]
        if texts:
            raise ConfigError('%s: %s must be text, got %r' % (where, texts[0], entry[texts[0]]))
        name = str(entry.get('name', '')).strip()
        if not name:
            raise ConfigError('%s: a rail needs a non-empty name' % where)
        topic = str(entry.get('topic', name)).strip()
        if not topic:
            raise ConfigError('%s (%s): empty topic' % (where, name))
        msg_type = parse_rail_type(entry.get('type', 'Float64'), '%s (%s)' % (where, name))
        rails.append(RailSpec(name, topic, msg_type))
    names = [rail.name for rail in rails]
    duplicates = sorted(set(name for name in names if names.count(name) > 1))
    if duplicates:
        raise ConfigError('%s: rail names must be unique, repeated: %s' % (param, ', '.join(duplicates)))
    _check_shared_topics(rails, param)
    try:
        rail_sets.check_rail_set(names, param)   # VDD_IN beside its own sub-rails would count them twice
    except rail_sets.RailSetError as error:
        raise ConfigError(str(error))
    return rails


def _check_shared_topics(rails, param):
    # type: (List[RailSpec], str) -> None
    by_topic = {}  # type: Dict[str, List[RailSpec]]
    for rail in rails:
        by_topic.setdefault(rail.topic, []).append(rail)
    for topic, sharing in sorted(by_topic.items()):
        single = [rail.msg_type for rail in sharing if rail.msg_type != MULTI_RAIL_TYPE]
        if len(sharing) > 1 and single:
            raise ConfigError('%s: rails %s share topic %s, but a %s topic carries one rail (only %s topics carry '
                              'several)' % (param, ', '.join(rail.name for rail in sharing), topic, single[0],
                                            MULTI_RAIL_TYPE))


def check_choice(value, choices, param):
    # type: (Any, Sequence[str], str) -> str
    text = str(value)
    if text not in choices:
        raise ConfigError('%s: %r is not one of %s' % (param, value, ', '.join(choices)))
    return text


def _float(value):
    # type: (Any) -> float
    """float(value), an integer past 1e308 taken as +-inf: refused as not finite, not an OverflowError."""
    try:
        return float(value)
    except OverflowError:
        return math.inf if value > 0 else -math.inf


def _number(value, param):
    # type: (Any, str) -> float
    """value as a float (not yet checked finite); a bool or anything else float() refuses is a ConfigError."""
    if isinstance(value, bool):
        raise ConfigError('%s: expected a number, got %r' % (param, value))
    try:
        return _float(value)
    except (TypeError, ValueError):
        raise ConfigError('%s: expected a number, got %r' % (param, value))


def check_positive(value, param):
    # type: (Any, str) -> float
    number = _number(value, param)
    if not (math.isfinite(number) and number > 0):
        raise ConfigError('%s: must be a finite positive number, got %r' % (param, value))
    return number


def check_non_negative(value, param):
    # type: (Any, str) -> float
    number = _number(value, param)
    if not (math.isfinite(number) and number >= 0):
        raise ConfigError('%s: must be a finite number >= 0, got %r' % (param, value))
    return number


def check_int(value, param, minimum=None):
    # type: (Any, str, Optional[int]) -> int
    """An integer (an int, an integral float or a string of one), at least minimum when given."""
    if isinstance(value, bool):
        raise ConfigError('%s: expected an integer, got %r' % (param, value))
    try:
        number = int(value) if not isinstance(value, float) else None
    except (TypeError, ValueError):
        raise ConfigError('%s: expected an integer, got %r' % (param, value))
    if number is None:
        if not (math.isfinite(value) and float(value).is_integer()):
            raise ConfigError('%s: expected an integer, got %r' % (param, value))
        number = int(value)
    if minimum is not None and number < minimum:
        raise ConfigError('%s: must be at least %d, got %r' % (param, minimum, value))
    return number


def check_in_range(value, param, low, high, low_open=False, high_open=False, meaning=''):
    # type: (Any, str, float, float, bool, bool, str) -> float
    """A finite number in [low, high] ((low, ...] with low_open, [..., high) with high_open); meaning,
    when given, says in the refusal what the number is."""
    number = _number(value, param)
    above_low = number > low if low_open else number >= low
    below_high = number < high if high_open else number <= high
    if not (math.isfinite(number) and above_low and below_high):
        interval = '%s%g, %g%s' % ('(' if low_open else '[', low, high, ')' if high_open else ']')
        raise ConfigError('%s: %s in %s, got %r' % (param, meaning or 'must be a number', interval, value))
    return number


def check_bool(value, param):
    # type: (Any, str) -> bool
    """A boolean: true/false (YAML's, or the strings 'true'/'false' a command line gives), or 0/1."""
    if isinstance(value, bool):
        return value
    if isinstance(value, int) and value in (0, 1):
        return bool(value)
    text = str(value).strip().lower()
    if text in ('true', 'false'):
        return text == 'true'
    raise ConfigError('%s: expected true or false, got %r' % (param, value))


def check_text(value, param):
    # type: (Any, str) -> str
    """Any value, as a string (a path, a topic, a frame)."""
    return str(value)


def parse_nvpmodel_modes(value, param='~nvpmodel_modes'):
    # type: (Any, str) -> Optional[Dict[float, int]]
    """~nvpmodel_modes: {f_hz: mode id} (a mapping, or a list of [f_hz, mode id]); empty -> derive from the conf."""
    if value in (None, '', {}, []):
        return None
    items = value.items() if isinstance(value, MappingType) else value
    modes = {}  # type: Dict[float, int]
    try:
        for f_hz, mode_id in items:
            modes[check_positive(f_hz, '%s key' % param)] = int(mode_id)
    except (TypeError, ValueError) as error:
        if isinstance(error, ConfigError):
            raise
        raise ConfigError('%s: expected {f_hz: mode id}, got %r' % (param, value))
    return modes


def parse_table_f_hz(value, param='~table_f_hz'):
    # type: (Any, str) -> Optional[List[float]]
    """~table_f_hz: the frequencies [Hz] of the table built from ~models_dir, a list or a comma-separated
    string; empty -> None (the robot's own, from cpufreq)."""
    if value in (None, '', []):
        return None
    if isinstance(value, str):
        cells = [cell for cell in value.split(',') if cell.strip()]  # type: Sequence[object]
    elif isinstance(value, (list, tuple)):
        cells = value
    else:
        cells = [value]
    if any(isinstance(cell, bool) for cell in cells):
        raise ConfigError('%s: expected frequencies in Hz, got %r' % (param, value))
    values = [check_positive(cell, param) for cell in cells]
    try:
        return table.check_f_hz_list(values, param)
    except table.TableError as error:
        raise ConfigError(str(error))


# The numbers of cfg/PECC.cfg. dynamic_reconfigure clamps each to its limits, but NaN passes every
# comparison and so every clamp: a non-finite value must be refused here.
RECONFIGURE_NUMBERS = ('rd_des', 'omega', 'delta', 'budget', 'fixed_f_hz', 'fixed_s_max_mps', 'stale_after_s',
                       'cal_hysteresis')


def check_reconfigure(config):
    # type: (Mapping) -> None
    """ValueError naming every number of a PECCConfig that is not finite (NaN, inf), before any is used."""
    bad = []  # type: List[str]
    for name in RECONFIGURE_NUMBERS:
        if name not in config:
            continue
        value = config[name]
        try:
            finite = not isinstance(value, bool) and math.isfinite(_float(value))
        except (TypeError, ValueError):
            finite = False
        if not finite:
            bad.append('%s %r' % (name, value))
    if bad:
        raise ValueError('not a finite number: %s' % ', '.join(bad))


def settings_from_config(config, solver='exact', cal_margin=0.0):
    # type: (Mapping, str, float) -> Settings
    """The core's Settings from a PECCConfig (cfg/PECC.cfg names); ValueError for an unknown mode."""
    mode = str(config['mode'])
    if mode not in MODES:
        raise ValueError('mode %r is not one of %s' % (mode, ', '.join(MODES)))
    return Settings(mode=mode, rd_des_m=float(config['rd_des']), omega=float(config['omega']),
                    delta_s=float(config['delta']), fixed_f_hz=float(config['fixed_f_hz']),
                    fixed_s_max_mps=float(config['fixed_s_max_mps']),
                    cal_hysteresis=float(config['cal_hysteresis']), cal_margin=cal_margin, solver=solver)
