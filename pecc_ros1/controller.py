"""One navigation task under PECC: sensors in, decisions and status out, a ledger record at the end.

TaskController is the control loop without ROS: pecc_node feeds it from topics and applies its
decisions to DWA and cpufreq; the simulator runner and the evaluation harness feed it from the
simulated robot. So metering, remaining distance, the policies and the ledger behave the same in all.

Flow per tick: stale rails are estimated, d_r is computed from the last pose on the current plan, the
policy may return a new Decision (the caller actuates it and reports failures with
report_actuator_error), and status() reflects the state for ~status and /diagnostics.

A regeneration rail (<rail>_REGEN, the INA260's power flowing back while braking) among the rail names is
metered on its own: the ledger's regen_energy_j per task, never subtracted from or added to energy_j.
"""
import logging
import math
from typing import Any, Dict, Iterable, List, Optional, Sequence, Tuple

from pecc_ros1.calibration import PerMetreCalibration
from pecc_ros1.decide import Decision
from pecc_ros1.energy import EnergyMeter
from pecc_ros1.hardware.rail_sets import is_regeneration_rail
from pecc_ros1.ledger import TaskLedger
from pecc_ros1.policy import CalibratedPolicy, ControlState, Policy, Settings, make_policy
from pecc_ros1.profile import Profile
from pecc_ros1.route import OdometerFromPoses, PlanTracker

LOG = logging.getLogger(__name__)

OUTCOMES = ('succeeded', 'aborted', 'preempted', 'cancelled', 'rejected', 'shutdown', 'lost')
# The largest budget taken (pecc_node's ~max_budget_j): 1e8 J, 28 kWh, is past any ground robot's pack,
# and the tunable `budget`'s own range ends there too.
DEFAULT_MAX_BUDGET_J = 1e8


class Task(object):
    """What is known of the task in progress."""

    def __init__(self, task_id, start_s, budget_j, start_energy_j, start_travelled_m, start_estimated_j):
        self.task_id = task_id
        self.start_s = float(start_s)
        self.budget_j = float(budget_j)
        self.start_energy_j = float(start_energy_j)
        self.start_travelled_m = float(start_travelled_m)
        self.start_estimated_j = float(start_estimated_j)
        self.start_regen_j = 0.0  # the regeneration meter's energy at the start [J]
        self.initial_plan_length_m = None  # type: Optional[float]
        self.plans = 0
        self.decision_log = []  # type: List[Dict]
        self.power_ratio_prior = 1.0  # the robot's power / its profile's the task started from


class TaskController(object):
    def __init__(self, profile, settings, rail_names, default_budget_j=3000.0, stale_after_s=1.0,
                 ledger_path=None, max_power_w=2000.0, first_sample_grace_s=0.0, ledger=None,
                 max_budget_j=DEFAULT_MAX_BUDGET_J):
        # type: (Profile, Settings, Iterable[str], float, float, Optional[str], float, float, Any, float) -> None
        self.profile = profile
        self.settings = settings
        self.default_budget_j = float(default_budget_j)
        self.max_budget_j = float(max_budget_j)
        # The cheapest metre the profile knows: a budget below the first metre's cost means nothing.
        self.least_j_per_m = float(profile.pair_j_per_m.min())
        names = list(rail_names)
        self.meter = EnergyMeter([name for name in names if not is_regeneration_rail(name)],
                                 stale_after_s=stale_after_s, max_power_w=max_power_w,
                                 first_sample_grace_s=first_sample_grace_s)
        # Energy returned while braking: its own figure. Never estimated when silent (update() is not
        # called on it): a regeneration rail that says nothing returned nothing.
        regen_names = [name for name in names if is_regeneration_rail(name)]
        self.regen_meter = EnergyMeter(regen_names, stale_after_s=stale_after_s, max_power_w=max_power_w) \
            if regen_names else None  # type: Optional[EnergyMeter]
        self.plan = PlanTracker()
        self.odometer = OdometerFromPoses()
        # ledger: any object with append(record) (pecc_node's LedgerWriter); else a TaskLedger on ledger_path.
        self.ledger = ledger if ledger is not None else (TaskLedger(ledger_path) if ledger_path else None)
        self.task = None  # type: Optional[Task]
        self.policy = None  # type: Optional[Policy]
        self.applied = None  # type: Optional[Decision]  # the pair in force on the robot
        self.calibration = PerMetreCalibration()  # for the forecast, whatever the mode
        # The robot's power / its profile's, as the last PECC-cal task measured it: the next task's start.
        self.power_ratio_prior = 1.0
        self.power_ratios_measured = 0  # how many times a task measured it (pecc_node keeps each new one)
        self.pending_budget_j = None  # type: Optional[float]
        self.actuator_error = False
        self.last_pose = None  # type: Optional[Tuple[float, float]]
        self.remaining_distance_m = None  # type: Optional[float]
        self.finished_tasks = 0

    # ------------------------------------------------------------------ sensors
    def on_rail_sample(self, rail, stamp_s, power_w, received_s=None):
        # type: (str, float, float, Optional[float]) -> bool
        """One rail sample; received_s: the clock when it arrived (see EnergyMeter.add_sample). A
        regeneration rail's goes to the regeneration meter."""
        if self.regen_meter is not None and rail in self.regen_meter.rails:
            return self.regen_meter.add_sample(rail, stamp_s, power_w, received_s)
        return self.meter.add_sample(rail, stamp_s, power_w, received_s)

    def on_plan(self, points_xy):
        # type: (Sequence[Tuple[float, float]]) -> bool
        """A new global plan; an empty one is ignored (the current pair is held)."""
        changed = self.plan.set_plan(points_xy)
        if changed and self.task is not None:
            self.task.plans += 1
            if self.task.initial_plan_length_m is None:
                self.task.initial_plan_length_m = self.plan.plan_length_m
        return changed

    def on_pose(self, x_m, y_m):
        # type: (float, float) -> None
        if math.isfinite(x_m) and math.isfinite(y_m):
            self.last_pose = (x_m, y_m)
            self.odometer.add_pose(x_m, y_m)

    def on_pose_lost(self):
        # type: () -> None
        """No usable pose (none yet, or the newest too old): d_r is unknown until a pose comes, so the
        policies hold the current pair instead of deciding on the d_r of a pose that no longer holds."""
        self.last_pose = None
        self.remaining_distance_m = None

    # ------------------------------------------------------------------ task lifecycle
    @property
    def task_active(self):
        # type: () -> bool
        return self.task is not None

    def budget_refusal(self, budget_j):
        # type: (float) -> Optional[str]
        """Why budget_j cannot be a task's budget (None: it can)."""
        if not (math.isfinite(budget_j) and budget_j > 0.0):
            return 'it must be a finite positive number of joules'
        if budget_j > self.max_budget_j:
            return 'above the largest budget taken, max_budget_j %g J' % self.max_budget_j
        return None

    def first_metre_j(self):
        # type: () -> float
        """What the task's first metre (its whole plan, when shorter) costs at the most efficient pair [J]."""
        length_m = 1.0
        if self.task is not None and self.task.initial_plan_length_m is not None:
            length_m = min(length_m, self.task.initial_plan_length_m)
        return self.least_j_per_m * length_m

    def budget_too_small(self, budget_j):
        # type: (float) -> Optional[str]
        """Why budget_j cannot pay for the task at all (None: it may): below its first metre's cost."""
        first_metre_j = self.first_metre_j()
        if budget_j >= first_metre_j:
            return None
        return 'below the %.4g J the first metre costs at the most efficient pair' % first_metre_j

    def budget_shortfall(self, forecast_ebu):
        # type: (float) -> Optional[str]
        """Why the task in progress's budget will not hold (None: it may): too small for its first metre,
        or the forecast EBU (status()'s) above 1, an infinite one included."""
        if self.task is None:
            return None
        too_small = self.budget_too_small(self.task.budget_j)
        if too_small is not None:
            return 'E_b %s J is %s' % (format_joules(self.task.budget_j), too_small)
        if forecast_ebu > 1.0:
            return 'forecast EBU %.3f, the budget will not hold' % forecast_ebu
        return None

    def set_budget(self, budget_j, now_s):
        # type: (float, float) -> bool
        """The budget of the task in progress, or of the next one; False for a budget budget_refusal()
        refuses (logged, ignored)."""
        refusal = self.budget_refusal(budget_j)
        if refusal is not None:
            LOG.error('budget %r J refused: %s', budget_j, refusal)
            return False
        if self.task is None:
            self.pending_budget_j = float(budget_j)
            return True
        self.task.budget_j = float(budget_j)
        # A once-per-task mode decided with the old budget: the task is the same, its budget is not.
        self._restart_policy(now_s)
        return True

    def start_task(self, task_id, now_s, budget_j=None):
        # type: (str, float, Optional[float]) -> None
        if self.task is not None:
            self.end_task(now_s, 'preempted')
        if budget_j is None:
            budget_j = self.pending_budget_j if self.pending_budget_j is not None else self.default_budget_j
        self.pending_budget_j = None
        self.task = Task(task_id, now_s, budget_j, self.meter.energy_j, self.odometer.travelled_m,
                         self.meter.estimated_energy_j)
        if self.regen_meter is not None:
            self.task.start_regen_j = self.regen_meter.energy_j
        if self.plan.has_plan:
            # The plan of this goal may have arrived just before the goal's acceptance was seen.
            self.task.initial_plan_length_m = self.plan.plan_length_m
        self.calibration.start(self.meter.energy_j, self.odometer.travelled_m)
        self.policy = make_policy(self.profile, self.settings, self.power_ratio_prior)
        self.task.power_ratio_prior = self.power_ratio_prior
        LOG.info('task %s started: budget %s J, mode %s', task_id, format_joules(budget_j), self.settings.mode)

    def end_task(self, now_s, outcome):
        # type: (float, str) -> Optional[Dict]
        """Close the task, write its ledger line; returns the record (None when no task was active)."""
        if self.task is None:
            return None
        record = self._task_record(now_s, outcome)
        if self.ledger is not None:
            self.ledger.append(record)
        LOG.info('task %s %s: %.1f J of %.1f J (EBU %.3f) in %.1f s', self.task.task_id, outcome,
                 record['energy_j'], record['budget_j'], record['ebu'], record['duration_s'])
        self._carry_power_ratio()
        self.task = None
        self.policy = None
        self.plan.clear()
        self.remaining_distance_m = None
        self.finished_tasks += 1
        return record

    def update_settings(self, settings, now_s):
        # type: (Settings, float) -> None
        """New tunables; a mode change during a task starts the new mode from the current state."""
        mode_changed = settings.mode != self.settings.mode
        self.settings = settings
        if self.policy is not None:
            if mode_changed:
                self._restart_policy(now_s)
            else:
                self.policy.settings = settings

    def check_default_budget(self, budget_j):
        # type: (float) -> None
        """ValueError unless budget_j can be the default E_b: finite, >= 0 (0: an empty budget), at most
        max_budget_j."""
        if not (math.isfinite(budget_j) and budget_j >= 0.0):
            raise ValueError('default budget %r J: must be a finite non-negative number of joules' % (budget_j,))
        if budget_j > self.max_budget_j:
            raise ValueError('default budget %r J: above the largest budget taken, max_budget_j %g J'
                             % (budget_j, self.max_budget_j))

    def set_default_budget(self, budget_j):
        # type: (float) -> None
        """E_b of the tasks that receive no budget of their own (from the next task start)."""
        self.check_default_budget(budget_j)
        self.default_budget_j = float(budget_j)

    def set_stale_after(self, stale_after_s):
        # type: (float) -> None
        """A rail with no sample for stale_after_s is stale (from the next tick)."""
        if not (math.isfinite(stale_after_s) and stale_after_s > 0.0):
            raise ValueError('stale_after_s %r: must be a finite positive number of seconds' % (stale_after_s,))
        self.meter.stale_after_s = float(stale_after_s)
        if self.regen_meter is not None:
            self.regen_meter.stale_after_s = float(stale_after_s)

    def _restart_policy(self, now_s):
        if self.task is not None:
            self._carry_power_ratio()
            self.policy = make_policy(self.profile, self.settings, self.power_ratio_prior)

    def power_ratio_so_far(self):
        # type: () -> Optional[Tuple[float, float]]
        """(the power ratio the task in progress measured so far, over how many seconds) for a PECC-cal
        task; None otherwise. It is carried to the next task once over calibration.CARRY_MIN_TIME_S."""
        if not isinstance(self.policy, CalibratedPolicy):
            return None
        return self.policy.model.power_ratio(), self.policy.model.learnt_s

    def _carry_power_ratio(self):
        """Keep what PECC-cal measured of this robot's power against its profile for the next policy: the
        ratio is the robot's (payload, floor, temperature), not the route's, and it is known only after
        some seconds of each task."""
        measured = self.policy.model.measured_power_ratio() if isinstance(self.policy, CalibratedPolicy) else None
        if measured is not None:
            self.power_ratio_prior = measured
            self.power_ratios_measured += 1

    # ------------------------------------------------------------------ control
    def energy_consumed_j(self):
        # type: () -> float
        if self.task is None:
            return 0.0
        return self.meter.energy_j - self.task.start_energy_j

    def travelled_m(self):
        # type: () -> float
        return 0.0 if self.task is None else self.odometer.travelled_m - self.task.start_travelled_m

    def control_state(self, now_s):
        # type: (float) -> ControlState
        budget_j = self.task.budget_j if self.task is not None else self.default_budget_j
        return ControlState(now_s, budget_j, self.energy_consumed_j(), self.remaining_distance_m,
                            self.travelled_m())

    def tick(self, now_s):
        # type: (float) -> Optional[Decision]
        """Advance metering and ask the policy; returns a decision to actuate, or None to hold."""
        predicted_power_w = None if self.applied is None else self.applied.power_w
        self.meter.update(now_s, predicted_power_w)
        if self.regen_meter is not None:
            self.regen_meter.observe_clock(now_s)  # a clock reset restarts its integration too
        if self.last_pose is not None:
            distance = self.plan.remaining_distance_m(*self.last_pose)
            if distance is not None:
                self.remaining_distance_m = distance
        if self.task is None or self.policy is None:
            return None
        state = self.control_state(now_s)
        self.calibration.advance(state.energy_consumed_j, state.travelled_m, self._applied_raw_j_per_m())
        started = self.policy.current is not None
        decision = self.policy.update(state)
        if decision is None:
            return None
        self.task.decision_log.append(self._decision_entry(decision, state, started))
        return decision

    def mark_applied(self, decision):
        # type: (Optional[Decision]) -> None
        """The caller actuated decision (wholly or partly: report_actuator_error says which failed), or,
        with None, put back what it found: no pair is in force."""
        self.applied = decision

    def report_actuator_error(self, failed):
        # type: (bool) -> None
        self.actuator_error = bool(failed)

    def _applied_raw_j_per_m(self):
        # type: () -> Optional[float]
        if self.applied is None:
            return None
        return float(self.profile.pair_j_per_m[self.applied.pair_index])

    # ------------------------------------------------------------------ outputs
    def forecast_j_per_m(self):
        # type: () -> Optional[float]
        """Per-metre energy expected for the rest of the task: the applied pair's J/m calibrated by what
        was measured so far, or, with no pair applied, the task's measured average."""
        raw = self._applied_raw_j_per_m()
        if raw is not None:
            return raw * self.calibration.ratio
        travelled_m = self.travelled_m()
        if travelled_m >= self.calibration.min_distance_m:
            return self.energy_consumed_j() / travelled_m
        return None

    def status(self, now_s):
        # type: (float) -> Dict
        """The fields of pecc_ros1/PeccStatus as a dict (NaN where unknown)."""
        nan = float('nan')
        state = self.control_state(now_s)
        decision = self.applied
        remaining = state.remaining_distance_m
        per_metre = self.forecast_j_per_m()
        at_arrival = nan
        if per_metre is not None and remaining is not None and self.task is not None:
            at_arrival = state.energy_consumed_j + per_metre * remaining
        latest = self.policy.current if self.policy is not None and self.policy.current is not None else decision
        budget_per_m = nan
        if remaining is not None and self.task is not None:
            budget_per_m = (state.energy_available_j / remaining) if remaining > 0 else nan
        predicted_power_w = None if decision is None else decision.power_w
        forecast_ebu = at_arrival / state.budget_j if state.budget_j > 0 else nan
        return {
            'task_id': self.task.task_id if self.task is not None else '',
            'mode': self.settings.mode,
            'task_active': self.task is not None,
            'budget_j': state.budget_j,
            'energy_consumed_j': state.energy_consumed_j,
            'energy_available_j': state.energy_available_j,
            'remaining_distance_m': nan if remaining is None else remaining,
            'budget_j_per_m': budget_per_m,
            'f_hz': nan if decision is None else decision.f_hz,
            's_max_mps': nan if decision is None else decision.s_max_mps,
            'predicted_j_per_m': nan if per_metre is None else per_metre,
            'predicted_energy_at_arrival_j': at_arrival,
            'forecast_ebu': forecast_ebu,
            'epsilon_j_per_m': nan if latest is None else latest.epsilon_j_per_m,
            'power_w': self.meter.total_power_w(predicted_power_w),
            'rd_infeasible': latest is not None and not latest.rd_feasible,
            # The forecast's word, not the decision's: pecc_cal plans with a detour reserve, so its decision
            # can need epsilon > 0 while the forecast holds (that is reserve_needed).
            'budget_insufficient': self.budget_shortfall(forecast_ebu) is not None,
            'reserve_needed': latest is not None and not latest.budget_feasible,
            'sensor_stale': bool(self.meter.stale_rails()),
            'actuator_error': self.actuator_error,
        }

    def _decision_entry(self, decision, state, redecision):
        # type: (Decision, ControlState, bool) -> Dict
        task = self.task
        assert task is not None, 'a decision outside a task'
        entry = decision.as_dict()
        entry.update({
            't_s': state.now_s - task.start_s,
            'energy_consumed_j': state.energy_consumed_j,
            'remaining_distance_m': state.remaining_distance_m,
            'travelled_m': state.travelled_m,
            'redecision': redecision,
        })
        return entry

    def _task_record(self, now_s, outcome):
        # type: (float, str) -> Dict
        task = self.task
        assert task is not None, 'a record of no task'
        energy_j = self.energy_consumed_j()
        record = {
            'task_id': task.task_id,
            'mode': self.settings.mode,
            'rd_des_m': self.settings.rd_des_m,
            'omega': self.settings.omega,
            'delta_s': self.settings.delta_s,
            'start_stamp_s': task.start_s,
            'end_stamp_s': now_s,
            'duration_s': now_s - task.start_s,
            'budget_j': task.budget_j,
            'energy_j': energy_j,
            'estimated_energy_j': self.meter.estimated_energy_j - task.start_estimated_j,
            'ebu': energy_j / task.budget_j if task.budget_j > 0 else None,
            'distance_m': self.travelled_m(),
            'initial_plan_length_m': task.initial_plan_length_m,
            'plans': task.plans,
            'outcome': outcome,
            'decisions': task.decision_log,
            'rails': self.meter.counters(),
        }
        if self.regen_meter is not None:
            record['regen_energy_j'] = self.regen_meter.energy_j - task.start_regen_j
            record['regen_rails'] = self.regen_meter.counters()
        return record


def format_joules(energy_j):
    # type: (float) -> str
    """'1500.0', or '1e-09' for what %.1f would print as 0.0 (a budget's log line must not say 0 J)."""
    return '%.1f' % energy_j if abs(energy_j) >= 0.05 or energy_j == 0.0 else '%.4g' % energy_j
