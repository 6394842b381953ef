"""Which rails add up to the robot's power: a module input rail already contains the module's other rails.

On the Xavier NX and the Orin NX/Nano the first INA3221 channel, VDD_IN, is the whole module's input
and VDD_CPU_GPU_CV and VDD_SOC are parts of it (on the Nano and the TX1 the input is POM_5V_IN); summing
every rail counts the module 1.4-1.6 times. Where a module input is present, the power is that input
plus the rails outside the module (the INA260 on the motor supply); elsewhere (AGX Xavier, AGX Orin,
which have no input rail) it is the sum of the rails. Source of the rail layouts: NVIDIA Jetson Linux
Developer Guide, Platform Power and Performance, "Power monitoring"; jetson_stats jtop/core/power.py
(total_power) takes VDD_IN or POM_5V_IN as the total in the same way.

A rail is taken as on the module when its name is a module rail's: VDD_*, VDDQ_*, VIN_*, POM_*, or the
AGX Xavier's JetPack 4 names (GPU, CPU, SOC, CV, VDDRQ, SYS5V). Any other name (MOTORS) is outside.
A <rail>_REGEN rail (the INA260's power flowing back while braking) is never summed into the power and
is refused in a metered rail list: it is energy returned, its own figure.
"""
import re
from typing import Iterable, List, Mapping, Optional

MODULE_INPUT_RAILS = ('VDD_IN', 'POM_5V_IN')
_MODULE_RAIL = re.compile(r'^(VDD|VDDQ|VIN|POM)_', re.IGNORECASE)
_XAVIER_JP4_RAILS = ('GPU', 'CPU', 'SOC', 'CV', 'VDDRQ', 'SYS5V')
REGENERATION_SUFFIX = '_REGEN'   # as pecc_ros1.hardware.ina names the INA260's regeneration rail


class RailSetError(ValueError):
    """A rail list that would count some power twice; the message names the rails and the fix."""


def is_regeneration_rail(name):
    # type: (str) -> bool
    return name.upper().endswith(REGENERATION_SUFFIX)


def is_module_input(name):
    # type: (str) -> bool
    return name.upper() in MODULE_INPUT_RAILS


def is_module_rail(name):
    # type: (str) -> bool
    """A rail measured on the Jetson module (inside its input rail where it has one)."""
    return bool(_MODULE_RAIL.match(name)) or name.upper() in _XAVIER_JP4_RAILS


def module_input_rail(names):
    # type: (Iterable[str]) -> Optional[str]
    """The module input rail among names (VDD_IN before POM_5V_IN), or None."""
    by_upper = {name.upper(): name for name in names}
    for wanted in MODULE_INPUT_RAILS:
        if wanted in by_upper:
            return by_upper[wanted]
    return None


def summed_rails(names):
    # type: (Iterable[str]) -> List[str]
    """The rails whose sum is the power, in the order given: the module input and the rails outside the
    module when there is an input rail, else every rail."""
    names = [name for name in names if not is_regeneration_rail(name)]
    total = module_input_rail(names)
    if total is None:
        return names
    return [name for name in names if name == total or not is_module_rail(name)]


def inner_rails(names):
    # type: (Iterable[str]) -> List[str]
    """The rails already inside the module input rail (empty when there is none)."""
    names = list(names)
    kept = set(summed_rails(names))
    return [name for name in names if name not in kept and not is_regeneration_rail(name)]


def total_power_w(values_w):
    # type: (Mapping[str, float]) -> float
    """The power [W] of {rail: W}: the module input plus the rails outside the module, or the sum."""
    return sum(values_w[name] for name in summed_rails(values_w))


def check_rail_set(names, param='~rails'):
    # type: (Iterable[str], str) -> None
    """Refuse a metered rail list with a module input beside rails inside it (RailSetError). A *_REGEN rail
    is allowed: it is never summed (summed_rails), and pecc_node meters it on its own as regeneration."""
    names = [name for name in names if not is_regeneration_rail(name)]
    inner = inner_rails(names)
    if inner:
        total = module_input_rail(names)
        outside = [name for name in names if not is_module_rail(name)]
        raise RailSetError(
            '%s: %s is the whole module\'s input and already contains %s: metering both counts that power '
            'twice. List %s alone%s, or the module rails without %s' % (
                param, total, ', '.join(inner), total,
                ' with the rails outside the module (%s)' % ', '.join(outside) if outside else
                ' (plus rails outside the module, such as MOTORS)', total))
