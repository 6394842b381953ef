"""sim_agr's battery: a sensor_msgs/BatteryState from the session's true energy and a pack capacity.

The pack starts at ~battery_initial_fraction of ~battery_capacity_wh and loses every joule the
simulated rails use (idle time included). Published at ~battery_rate_hz of sim time on ~battery_topic
(empty: none) with a constant ~battery_voltage_v: charge and capacity in Ah, percentage 0-1, current
negative while discharging, as a battery driver reports them.
"""
import math

import rospy
from sensor_msgs.msg import BatteryState

from pecc_ros1.param_checks import check_in_range, check_positive, check_text
from pecc_ros1.ros import params

J_PER_WH = 3600.0


class SimBattery(object):
    """The battery of a SimAgrNode (its session's true_rail_energy_j and true_rail_power_w are read)."""

    def __init__(self, session):
        self.session = session
        self.topic = params.get('battery_topic', '/battery_state', check_text)
        self.capacity_wh = params.get('battery_capacity_wh', 500.0, check_positive)
        self.voltage_v = params.get('battery_voltage_v', 24.0, check_positive)
        self.initial_fraction = params.get('battery_initial_fraction', 1.0, check_in_range, low=0.0, high=1.0,
                                           meaning='a fraction of the capacity')
        self.period_s = 1.0 / params.get('battery_rate_hz', 1.0, check_positive)
        self.next_s = 0.0
        self.publisher = rospy.Publisher(self.topic, BatteryState, queue_size=2) if self.topic else None

    def remaining_j(self):
        # type: () -> float
        used_j = sum(self.session.true_rail_energy_j().values())
        return max(0.0, self.initial_fraction * self.capacity_wh * J_PER_WH - used_j)

    def message(self, stamp):
        remaining_j = self.remaining_j()
        capacity_ah = self.capacity_wh / self.voltage_v
        msg = BatteryState()
        msg.header.stamp = stamp
        msg.voltage = self.voltage_v
        msg.current = -sum(self.session.true_rail_power_w().values()) / self.voltage_v
        msg.charge = remaining_j / J_PER_WH / self.voltage_v
        msg.capacity = capacity_ah
        msg.design_capacity = capacity_ah
        msg.percentage = remaining_j / (self.capacity_wh * J_PER_WH)
        msg.temperature = math.nan
        msg.power_supply_status = BatteryState.POWER_SUPPLY_STATUS_DISCHARGING
        msg.power_supply_health = BatteryState.POWER_SUPPLY_HEALTH_GOOD
        msg.power_supply_technology = BatteryState.POWER_SUPPLY_TECHNOLOGY_LION
        msg.present = True
        return msg

    def maybe_publish(self, now_s, stamp):
        """Publish when a period of sim time has passed (called at each clock step, with the lock held)."""
        if self.publisher is None or now_s < self.next_s:
            return
        self.next_s = max(self.next_s + self.period_s, now_s)
        self.publisher.publish(self.message(stamp))
