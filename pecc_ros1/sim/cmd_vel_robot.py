"""CmdVelRobot: the simulated AGR driven by velocity commands, as the real move_base drives a robot.

The robot is the stand-in's (pecc_ros1.sim.physics) with its planning loop taken out: the same motor
drive with its watchdog and the same rails (pecc_ros1.sim.drive), the same e2e latency and computing
power of (f, s_max) (pecc_ros1.sim.compute). What differs is who decides the motion: a command
(forward speed, yaw rate) received at t takes effect at t + L(f, s_max), the e2e latency the model gives
for the CPU frequency and the local planner's speed cap at that moment, so a slow CPU still reacts late.
The forward speed follows the drive's ramps; the yaw rate follows the command at once. The pose is a
unicycle integrated in steps of at most MAX_STEP_S. A round footprint that would enter a wall or an
obstacle of the world stops the robot where it is (a bumper: bumps counts them); turning in place is
never blocked. Backward commands are not driven (the drive runs forward only).
"""
import collections
import math
from typing import Deque, Dict, Optional, Tuple

from pecc_ros1.sim import compute
from pecc_ros1.sim.drive import EVENT_TOLERANCE_S, MotorDrive, RailEnergy
from pecc_ros1.sim.params import DEFAULT_PARAMS, SimParams
from pecc_ros1.sim.physics import DEFAULT_F_HZ, DEFAULT_S_MAX_MPS, _check_positive
from pecc_ros1.sim.world import World

MAX_STEP_S = 0.01            # longest piece of unicycle integration
FOOTPRINT_RADIUS_M = 0.3     # config/move_base/costmap_common.yaml's footprint

Command = collections.namedtuple('Command', 'apply_s speed_mps yaw_rate_radps')


class CmdVelRobot(object):
    """Pose, speed and rail energy of the robot on one clock; command() it and advance() it."""

    def __init__(self, pose, world=None, params=None, f_hz=DEFAULT_F_HZ, s_max_mps=DEFAULT_S_MAX_MPS,
                 footprint_radius_m=FOOTPRINT_RADIUS_M):
        # type: (Tuple[float, float, float], Optional[World], Optional[SimParams], float, float, float) -> None
        """pose: (x [m], y [m], yaw [rad]); world: a pecc_ros1.sim.world.World to bump into, or None."""
        self.params = DEFAULT_PARAMS if params is None else params
        self.world = world
        self.footprint_radius_m = float(footprint_radius_m)
        self.drive = MotorDrive(self.params)
        self._f_hz = float(f_hz)
        self._s_max_mps = float(s_max_mps)
        self.rails = RailEnergy(self.drive, self._f_hz, self._s_max_mps, self.params)
        self.time_s = 0.0
        self.x_m, self.y_m, self.yaw_rad = (float(value) for value in pose)
        self.yaw_rate_radps = 0.0
        self._pending = collections.deque()  # type: Deque[Command]
        self.odometer_m = 0.0
        self.bumps = 0
        self.commands = 0

    # ------------------------------------------------------------------ controls
    @property
    def f_hz(self):
        # type: () -> float
        return self._f_hz

    @property
    def s_max_mps(self):
        # type: () -> float
        return self._s_max_mps

    def set_cpu_frequency(self, f_hz):
        # type: (float) -> None
        self._f_hz = _check_positive('f_hz', f_hz)
        self.rails.set_pair(self._f_hz, self._s_max_mps, self.time_s)

    def set_speed_cap(self, s_max_mps):
        # type: (float) -> None
        """The local planner's speed cap [m/s]: the computing load and the latency follow it."""
        self._s_max_mps = _check_positive('s_max_mps', s_max_mps)
        self.rails.set_pair(self._f_hz, self._s_max_mps, self.time_s)

    @property
    def latency_s(self):
        # type: () -> float
        """The e2e latency a command received now waits before it takes effect [s]."""
        return compute.nominal_latency_s(self._f_hz, self._s_max_mps, self.params)

    def command(self, speed_mps, yaw_rate_radps):
        # type: (float, float) -> float
        """A cmd_vel received now; returns when it takes effect [s]. Non-finite values are refused."""
        if not (math.isfinite(speed_mps) and math.isfinite(yaw_rate_radps)):
            raise ValueError('cmd_vel (%r, %r) is not finite' % (speed_mps, yaw_rate_radps))
        apply_s = self.time_s + self.latency_s
        if self._pending and apply_s < self._pending[-1].apply_s:
            apply_s = self._pending[-1].apply_s   # a faster CPU never lets a command overtake an older one
        self._pending.append(Command(apply_s, max(float(speed_mps), 0.0), float(yaw_rate_radps)))
        self.commands += 1
        return apply_s

    def teleport(self, pose):
        # type: (Tuple[float, float, float]) -> None
        """Put the robot at pose, standing, with no command pending (a reset between runs)."""
        self.x_m, self.y_m, self.yaw_rad = (float(value) for value in pose)
        self._pending.clear()
        self.yaw_rate_radps = 0.0
        self.drive.halt()

    # ------------------------------------------------------------------ state
    @property
    def pose(self):
        # type: () -> Tuple[float, float, float]
        return self.x_m, self.y_m, self.yaw_rad

    @property
    def speed_mps(self):
        # type: () -> float
        return self.drive.speed_mps

    def true_rail_energy_j(self):
        # type: () -> Dict[str, float]
        return self.rails.rail_energy_j(self.time_s)

    def true_rail_power_w(self):
        # type: () -> Dict[str, float]
        return self.rails.rail_power_w(self.time_s)

    @property
    def true_energy_j(self):
        # type: () -> float
        return self.rails.total_j

    # ------------------------------------------------------------------ time
    def advance(self, dt_s):
        # type: (float) -> None
        """Advance the clock by dt_s [s]: commands take effect on time, the drive ramps, the pose moves."""
        dt_s = float(dt_s)
        if not (math.isfinite(dt_s) and dt_s >= 0.0):
            raise ValueError('advance: dt_s must be finite and >= 0, got %r' % dt_s)
        end_s = self.time_s + dt_s
        while self.time_s < end_s - EVENT_TOLERANCE_S:
            self._apply_due_commands()
            self._move_until(self._next_event_s(end_s))
        self._apply_due_commands()

    def _apply_due_commands(self):
        while self._pending and self._pending[0].apply_s <= self.time_s + EVENT_TOLERANCE_S:
            command = self._pending.popleft()
            self.drive.command(command.speed_mps, self.time_s)
            self.yaw_rate_radps = command.yaw_rate_radps

    def _next_event_s(self, end_s):
        # type: (float) -> float
        _accel, ramp_left_s = self.drive.acceleration()
        event_s = min(end_s, self.time_s + MAX_STEP_S, self.time_s + ramp_left_s, self.drive.next_event_s(self.time_s))
        if self._pending:
            event_s = min(event_s, self._pending[0].apply_s)
        return max(event_s, self.time_s)

    def _move_until(self, until_s):
        # type: (float) -> None
        now_s = self.time_s
        tau_s = until_s - now_s
        speed_mps = self.drive.speed_mps
        accel_mps2, ramp_left_s = self.drive.acceleration()
        distance_m = max(speed_mps * tau_s + 0.5 * accel_mps2 * tau_s * tau_s, 0.0)
        heading_rad = self.yaw_rad + 0.5 * self.yaw_rate_radps * tau_s   # midpoint heading of the piece
        x_m = self.x_m + distance_m * math.cos(heading_rad)
        y_m = self.y_m + distance_m * math.sin(heading_rad)
        self.rails.add_static(tau_s)
        if distance_m > 0.0 and self.world is not None and self.world.collides(x_m, y_m, self.footprint_radius_m):
            self.drive.move(now_s, tau_s, accel_mps2, ramp_left_s, 0.0)
            self.drive.halt()
            self.bumps += 1
        else:
            self.drive.move(now_s, tau_s, accel_mps2, ramp_left_s, distance_m)
            self.x_m, self.y_m = x_m, y_m
            self.odometer_m += distance_m
        if self.yaw_rate_radps:
            self.yaw_rad = _wrap(self.yaw_rad + self.yaw_rate_radps * tau_s)
        self.time_s = until_s
        self.drive.handle_events(self.time_s)


def _wrap(angle_rad):
    # type: (float) -> float
    return (angle_rad + math.pi) % (2.0 * math.pi) - math.pi

