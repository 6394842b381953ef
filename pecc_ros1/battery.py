"""Task budgets from the battery: what the pack holds above its reserve, shared over the tasks of a charge.

A fleet manager budgets a task from what the robot can still spend. A battery driver reports the charge
(sensor_msgs/BatteryState: voltage V, charge Ah, capacity and design_capacity Ah, percentage 0-1, NaN
where unmeasured); the energy left is charge x voltage, or percentage x design capacity x voltage. The
budget of the next task is

    (energy left - reserve) / tasks_per_charge,   reserve = max(reserve_wh, reserve_fraction x full pack)

(the full pack: capacity, else design capacity, x voltage; with neither, the fraction is of the energy
left). A reading that cannot be used (NaN or non-positive voltage, a percentage outside 0-1, neither a
charge nor a percentage with a capacity) is dropped and counted by reason; a battery silent for
timeout_s counts as no reading. With no usable reading the caller falls back to its own budget.
"""
import collections
import math
from typing import Dict, Optional, Tuple

J_PER_WH = 3600.0
BUDGET_SOURCE_TUNABLE = 'tunable'   # ~budget_source: the tunable budget (cfg/PECC.cfg)
BUDGET_SOURCE_BATTERY = 'battery'   # the battery's budget, the tunable one when it has none
BUDGET_SOURCES = (BUDGET_SOURCE_TUNABLE, BUDGET_SOURCE_BATTERY)


class BatteryError(ValueError):
    """A battery reading that cannot be used; the message says why, reason names the kind (a counter key)."""

    def __init__(self, reason, message):
        ValueError.__init__(self, message)
        self.reason = reason


def _finite_positive(value):
    # type: (float) -> bool
    return value is not None and math.isfinite(value) and value > 0.0


def energy_from_reading(voltage_v, charge_ah, capacity_ah, design_capacity_ah, percentage):
    # type: (float, float, float, float, float) -> Tuple[float, Optional[float]]
    """(energy left [J], full pack [J] or None) of one reading; BatteryError saying what is wrong."""
    if not _finite_positive(voltage_v):
        raise BatteryError('voltage', 'voltage %r V: not a positive number' % (voltage_v,))
    if math.isfinite(percentage) and not 0.0 <= percentage <= 1.0:
        raise BatteryError('percentage', 'percentage %r: outside 0-1' % (percentage,))
    full_ah = capacity_ah if _finite_positive(capacity_ah) else (
        design_capacity_ah if _finite_positive(design_capacity_ah) else None)
    full_j = None if full_ah is None else full_ah * voltage_v * J_PER_WH
    if math.isfinite(charge_ah) and charge_ah >= 0.0:
        return charge_ah * voltage_v * J_PER_WH, full_j
    if math.isfinite(percentage):
        scale_ah = design_capacity_ah if _finite_positive(design_capacity_ah) else full_ah
        if scale_ah is None:
            raise BatteryError('capacity', 'a percentage but no capacity or design capacity to scale it')
        return percentage * scale_ah * voltage_v * J_PER_WH, full_j
    raise BatteryError('charge', 'neither a charge (Ah) nor a percentage')


class BatteryBudget(object):
    """The latest usable reading and the budgets it gives (module doc)."""

    def __init__(self, reserve_wh=0.0, reserve_fraction=0.0, tasks_per_charge=1.0, timeout_s=30.0):
        # type: (float, float, float, float) -> None
        if not (math.isfinite(reserve_wh) and reserve_wh >= 0.0):
            raise ValueError('reserve %r Wh: a number >= 0' % (reserve_wh,))
        if not 0.0 <= reserve_fraction < 1.0:
            raise ValueError('reserve fraction %r: within [0, 1)' % (reserve_fraction,))
        if not (math.isfinite(tasks_per_charge) and tasks_per_charge >= 1.0):
            raise ValueError('tasks per charge %r: a number >= 1' % (tasks_per_charge,))
        if not _finite_positive(timeout_s):
            raise ValueError('timeout %r s: a positive number' % (timeout_s,))
        self.reserve_wh = float(reserve_wh)
        self.reserve_fraction = float(reserve_fraction)
        self.tasks_per_charge = float(tasks_per_charge)
        self.timeout_s = float(timeout_s)
        self.energy_j = None  # type: Optional[float]  # left, at the last usable reading
        self.full_j = None  # type: Optional[float]
        self.stamp_s = None  # type: Optional[float]
        self.accepted = 0
        self.dropped = collections.Counter()  # type: Dict[str, int]  # reason -> count
        self.last_error = ''

    def on_reading(self, now_s, voltage_v, charge_ah, capacity_ah, design_capacity_ah, percentage):
        # type: (float, float, float, float, float, float) -> bool
        """A battery message's numbers; False when dropped (counted, last_error says why)."""
        try:
            energy_j, full_j = energy_from_reading(voltage_v, charge_ah, capacity_ah, design_capacity_ah,
                                                   percentage)
        except BatteryError as error:
            self.dropped[error.reason] += 1
            self.last_error = str(error)
            return False
        self.energy_j, self.full_j, self.stamp_s = energy_j, full_j, float(now_s)
        self.accepted += 1
        return True

    @property
    def dropped_total(self):
        # type: () -> int
        return sum(self.dropped.values())

    def problem(self, now_s):
        # type: (float) -> str
        """Why there is no usable reading now, or ''."""
        if self.stamp_s is None:
            dropped = ' (last dropped: %s)' % self.last_error if self.last_error else ''
            return 'no usable battery reading yet' + dropped
        if now_s - self.stamp_s > self.timeout_s:
            return 'the battery has been silent for %.1f s (more than %.1f s)' % (now_s - self.stamp_s, self.timeout_s)
        return ''

    def reserve_j(self):
        # type: () -> float
        whole_j = self.full_j if self.full_j is not None else (self.energy_j or 0.0)
        return max(self.reserve_wh * J_PER_WH, self.reserve_fraction * whole_j)

    def available_j(self, now_s):
        # type: (float) -> Optional[float]
        """Energy left above the reserve [J] (0 at or below it); None without a usable reading."""
        energy_j = self.energy_j
        if self.problem(now_s) or energy_j is None:
            return None
        return max(0.0, energy_j - self.reserve_j())

    def budget_j(self, now_s):
        # type: (float) -> Optional[float]
        """The next task's budget [J]; None without a usable reading or with nothing above the reserve."""
        available_j = self.available_j(now_s)
        if not available_j:
            return None
        return available_j / self.tasks_per_charge
