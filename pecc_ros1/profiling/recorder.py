"""One run's measurements on a robot, from time-stamped samples, and the SweepLog record they make (ROS-free).

The ros backend (pecc_ros1.ros.tools.sweep_backend) feeds a RunRecorder from its topics.
"""
import logging
import math
from typing import Any, Dict, List, Optional, Sequence, Tuple

from pecc_ros1.energy import EnergyMeter
from pecc_ros1.run_stats import percentile, reaction_distance_m, weighted_percentile
from pecc_ros1.sweep_log import rail_column

LOGGER = logging.getLogger(__name__)

# As the simulator's stopped_speed_mps: slower counts as standing (not part of the RD speed).
MOVING_SPEED_MPS = 0.05


class RunRecorder(object):
    """One run's measurements from time-stamped samples, and its SweepLog record.

    The ros backend feeds it from topics; times are ROS times [s]; stop(end_s) ends the run. Rails are
    integrated by the core EnergyMeter over exactly [start_s, end_s]: each rail's last value before the
    start is taken as its value at the start, and its last value as its value at the end; samples and
    latencies after end_s are ignored, odometry only counts for the step that reaches the end pose.
    Percentiles and RD come from pecc_ros1.run_stats, as the simulator's, so robot and sim rows mean the same.
    """

    def __init__(self, rail_names, start_s, last_rail_power_w=None, stale_after_s=1.0):
        # type: (Sequence[str], float, Optional[Dict[str, float]], float) -> None
        self.start_s = float(start_s)
        self.meter = EnergyMeter(list(rail_names), stale_after_s=stale_after_s)
        for rail, power_w in (last_rail_power_w or {}).items():
            if rail in self.meter.rails:
                self.meter.add_sample(rail, self.start_s, power_w)
        self.latencies_s = []  # type: List[float]
        self.distance_m = 0.0
        self._speeds_mps = []  # type: List[float]
        self._weights_s = []  # type: List[float]
        self._last_odom = None  # type: Optional[Tuple[float, float, float, float]]
        self.last_odometry_s = -math.inf  # stamp of the newest odometry sample
        self.end_s = None  # type: Optional[float]
        self.bad_odometry = 0

    def _within(self, stamp_s):
        # type: (float) -> bool
        return stamp_s >= self.start_s and (self.end_s is None or stamp_s <= self.end_s)

    def add_rail_sample(self, rail, stamp_s, power_w):
        # type: (str, float, float) -> None
        if self._within(stamp_s):
            self.meter.add_sample(rail, stamp_s, power_w)

    def add_latency(self, stamp_s, latency_s):
        # type: (float, float) -> None
        """A latency closed at stamp_s (the command's time)."""
        if self._within(stamp_s) and math.isfinite(latency_s) and latency_s >= 0.0:
            self.latencies_s.append(float(latency_s))

    def stop(self, end_s):
        # type: (float) -> None
        self.end_s = max(float(end_s), self.start_s)

    def add_odometry(self, stamp_s, x_m, y_m, speed_mps):
        # type: (float, float, float, float) -> None
        """One odometry sample: the path length grows by the pose step, the speed is weighted by the time
        to the previous sample (time-weighted percentile)."""
        if not all(math.isfinite(v) for v in (stamp_s, x_m, y_m, speed_mps)):
            self.bad_odometry += 1
            return
        if stamp_s < self.start_s or (self.end_s is not None and self.last_odometry_s >= self.end_s):
            return
        self.last_odometry_s = max(self.last_odometry_s, stamp_s)
        previous = self._last_odom
        self._last_odom = (stamp_s, x_m, y_m, abs(speed_mps))
        if previous is None:
            return
        dt_s = stamp_s - previous[0]
        if dt_s <= 0.0:
            self.bad_odometry += 1  # out of order or a clock reset: no step to account
            return
        self.distance_m += math.hypot(x_m - previous[1], y_m - previous[2])
        speed = 0.5 * (previous[3] + abs(speed_mps))
        if speed > MOVING_SPEED_MPS:
            self._speeds_mps.append(speed)
            self._weights_s.append(dt_s)

    def record(self, succeeded, route_name):
        # type: (bool, str) -> Dict[str, Any]
        """The run's SweepLog record (without f_hz, s_max_mps, run: the sweep adds them); after stop()."""
        if self.end_s is None:
            raise ValueError('RunRecorder.record() before stop()')
        end_s = self.end_s
        duration_s = end_s - self.start_s
        for rail, state in self.meter.rails.items():
            if state.last_stamp_s is not None and end_s > state.last_stamp_s:
                self.meter.add_sample(rail, end_s, state.last_power_w)
        stale = self.meter.update(end_s)
        if stale:
            LOGGER.warning('rails %s went silent during the run: their energy is partly estimated', ', '.join(stale))
        missing = self.meter.never_seen_rails()
        nan = float('nan')
        per_second = (lambda value: value / duration_s) if duration_s > 0 else (lambda value: nan)
        latencies = self.latencies_s
        latency_mean_s = sum(latencies) / len(latencies) if latencies else nan
        speed_p95_mps = weighted_percentile(self._speeds_mps, self._weights_s, 95.0) if self._speeds_mps else 0.0
        record = {
            'route': route_name, 'duration_s': duration_s, 'distance_m': self.distance_m,
            'energy_j': nan if missing else self.meter.energy_j,
            'power_w': nan if missing else per_second(self.meter.energy_j),
            'latency_mean_s': latency_mean_s,
            'latency_p95_s': percentile(latencies, 95.0) if latencies else nan,
            'latency_max_s': max(latencies) if latencies else nan,
            'avg_speed_mps': per_second(self.distance_m),
            'rd_m': reaction_distance_m(speed_p95_mps, latency_mean_s) if latencies else nan,
            'succeeded': bool(succeeded),
        }
        for rail, state in self.meter.rails.items():
            record[rail_column(rail)] = nan if state.last_stamp_s is None else per_second(state.energy_j)
        return record
