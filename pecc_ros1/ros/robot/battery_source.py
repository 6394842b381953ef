"""pecc_node's battery: sensor_msgs/BatteryState on ~battery_topic into budgets and a warning per task.

With ~budget_source battery, a task that starts with no budget of its own (none on ~budget or
~set_budget, which still win) gets the battery's (pecc_ros1.battery.BatteryBudget); without a usable
reading (none yet, dropped, a silent topic) it gets the tunable budget and the log and /diagnostics say
so. Whatever the source, once a task's plan is known its least energy (pecc_ros1.estimate, over the
plan) is set against what the battery has left: more, and ~status (battery_insufficient), /diagnostics
and ~estimate flag it.
"""
import math
from typing import Dict, Optional

import rospy
from diagnostic_msgs.msg import DiagnosticStatus
from sensor_msgs.msg import BatteryState

from pecc_ros1.battery import BUDGET_SOURCE_BATTERY as SOURCE_BATTERY
from pecc_ros1.battery import BUDGET_SOURCE_TUNABLE as SOURCE_TUNABLE
from pecc_ros1.battery import BatteryBudget
from pecc_ros1.estimate import estimate_task

LOG_THROTTLE_S = 30.0


class BatterySource(object):
    """The battery of a PeccNode (its lock and controller); config: the node's PeccConfig."""

    def __init__(self, node, config):
        self.node = node
        self.topic = config.battery_topic
        self.budget_source = config.budget_source
        self.budget = BatteryBudget(config.battery_reserve_wh, config.battery_reserve_fraction,
                                    config.tasks_per_charge, config.battery_timeout_s)
        self.fallbacks = 0
        self.last_task_budget = ''  # where the last task's budget came from
        self._checked_task = None  # type: Optional[str]  # the task whose least energy was checked
        self.insufficient = False
        self.least_energy_j = math.nan
        if self.topic:
            rospy.Subscriber(self.topic, BatteryState, self._on_battery, queue_size=5)

    def _on_battery(self, msg):
        now_s = rospy.get_time()
        with self.node.lock:
            accepted = self.budget.on_reading(now_s, msg.voltage, msg.charge, msg.capacity, msg.design_capacity,
                                              msg.percentage)
        if not accepted:
            rospy.logwarn_throttle(LOG_THROTTLE_S, '%s: battery message dropped (%s); %d dropped so far'
                                   % (self.topic, self.budget.last_error, self.budget.dropped_total))

    def available_j(self):
        # type: () -> Optional[float]
        with self.node.lock:
            return self.budget.available_j(rospy.get_time()) if self.topic else None

    def budget_j(self):
        # type: () -> Optional[float]
        """What the next task would get from the battery (None: the tunable budget)."""
        if self.budget_source != SOURCE_BATTERY:
            return None
        with self.node.lock:
            return self.budget.budget_j(rospy.get_time())

    def task_budget_j(self, now_s):
        # type: (float) -> Optional[float]
        """The budget of a task starting now (call with the lock held); None: the controller's own
        (a budget sent on ~budget / ~set_budget, else the tunable one)."""
        controller = self.node.controller
        if self.budget_source != SOURCE_BATTERY:
            self.last_task_budget = SOURCE_TUNABLE
            return None
        if controller.pending_budget_j is not None:
            self.last_task_budget = 'sent on ~budget / ~set_budget'
            return None
        budget_j = self.budget.budget_j(now_s)
        if budget_j is None:
            self.fallbacks += 1
            problem = self.budget.problem(now_s) or 'nothing left above the reserve'
            self.last_task_budget = 'tunable (fallback: %s)' % problem
            rospy.logwarn('budget_source battery: %s; the task gets the tunable budget %.1f J'
                          % (problem, controller.default_budget_j))
            return None
        self.last_task_budget = SOURCE_BATTERY
        rospy.loginfo('task budget %.1f J from the battery (%.1f J above the reserve, %g task(s) per charge)'
                      % (budget_j, budget_j * self.budget.tasks_per_charge, self.budget.tasks_per_charge))
        return budget_j

    def status_fields(self, now_s):
        # type: (float) -> Dict[str, object]
        """~status's battery fields (call with the lock held); checks the task in progress once its plan
        is known."""
        controller = self.node.controller
        available_j = self.budget.available_j(now_s) if self.topic else None
        task = controller.task
        if task is None:
            self._checked_task, self.insufficient, self.least_energy_j = None, False, math.nan
        elif self._checked_task != task.task_id and task.initial_plan_length_m is not None and available_j is not None:
            self._checked_task = task.task_id
            self.least_energy_j = estimate_task(controller.profile, controller.settings,
                                                task.initial_plan_length_m,
                                                power_ratio_prior=controller.power_ratio_prior).least_energy_j
            self.insufficient = self.least_energy_j > available_j
            if self.insufficient:
                rospy.logwarn('task %s needs at least %.0f J, the battery has %.0f J left above its reserve'
                              % (task.task_id, self.least_energy_j, available_j))
        return {'battery_available_j': math.nan if available_j is None else available_j,
                'battery_insufficient': self.insufficient}

    def diagnose(self, stat):
        with self.node.lock:
            now_s = rospy.get_time()
            problem = self.budget.problem(now_s) if self.topic else 'no ~battery_topic'
            available_j = self.budget.available_j(now_s) if self.topic else None
            dropped = dict(self.budget.dropped)
        if self.insufficient:
            stat.summary(DiagnosticStatus.WARN, 'the task needs at least %.0f J, more than the battery has left'
                         % self.least_energy_j)
        elif problem and self.budget_source == SOURCE_BATTERY:
            stat.summary(DiagnosticStatus.WARN, '%s: tasks get the tunable budget' % problem)
        else:
            stat.summary(DiagnosticStatus.OK, problem or '%.0f J above the reserve' % available_j)
        stat.add('budget source', self.budget_source)
        stat.add('last task budget from', self.last_task_budget or '-')
        stat.add('available above reserve [J]', '-' if available_j is None else '%.1f' % available_j)
        stat.add('readings accepted', self.budget.accepted)
        stat.add('readings dropped', self.budget.dropped_total)
        for reason, count in sorted(dropped.items()):
            stat.add('dropped (%s)' % reason, count)
        stat.add('fallbacks to the tunable budget', self.fallbacks)
        return stat
