"""A small fake simulator with the AgrSim interface, for fast evaluation tests (and tests of the fake).

Route 'A' (40 m) or 'B' (60 m) along x. The robot drives at its cap, except in a slow zone (0.5 m/s);
seed % 3 decides a detour of 0, 4 or 8 m, announced by a replan 5 m before it. Power: CPU 2 + 3 f^2
(f in GHz), MOTORS 5 + 8 v^2 (so J/m is least near 1.1 m/s: a real time/energy trade-off). Readings carry 1 % noise
from a stream seeded by (route, seed).
"""
import math
import random

import numpy as np
import pytest

from pecc_ros1.evaluation.backend import PairRun
from pecc_ros1.profile import Profile

ROUTE_LENGTH_M = {'A': 40.0, 'B': 60.0}
SLOW_ZONE_M = (10.0, 14.0)
SLOW_MPS = 0.5
DETOUR_AT_M = 20.0
SUBSTEP_S = 0.01


def fake_profile(with_avg_speed=False):
    f_hz = [1.0e9, 2.0e9]
    s_mps = [0.5, 1.0, 1.5, 2.0]
    f_grid, s_grid = np.meshgrid(np.asarray(f_hz) / 1e9, s_mps, indexing='ij')
    power = 2.0 + 3.0 * f_grid ** 2 + 5.0 + 8.0 * s_grid ** 2
    rd = s_grid * 0.2 / f_grid
    extra = {'avg_speed_mps': s_grid * 0.95} if with_avg_speed else None
    return Profile(f_hz, s_mps, power, rd, extra=extra, source='fake')


class FakeSim(object):
    def __init__(self, route, seed, f_hz, s_max_mps):
        self.route = route
        self.seed = int(seed)
        self.detour_m = 4.0 * (self.seed % 3)
        self.length_m = ROUTE_LENGTH_M[route] + self.detour_m
        self.f_hz = float(f_hz)
        self.cap_mps = float(s_max_mps)
        self.time_s = 0.0
        self.travelled_m = 0.0
        self.true_energy_j = 0.0
        self._rail_j = {'CPU': 0.0, 'MOTORS': 0.0}
        self._last_avg = None
        self._noise = random.Random('fake:%s:%d' % (route, self.seed))
        self.plan_version = 1

    # controls
    def set_speed_cap(self, s_max_mps):
        self.cap_mps = float(s_max_mps)

    def set_cpu_frequency(self, f_hz):
        self.f_hz = float(f_hz)

    # state
    @property
    def done(self):
        return self.travelled_m >= self.length_m - 1e-9

    @property
    def succeeded(self):
        return self.done

    @property
    def x_m(self):
        return self.travelled_m

    @property
    def y_m(self):
        return 0.0

    @property
    def speed_mps(self):
        low, high = SLOW_ZONE_M
        return min(self.cap_mps, SLOW_MPS) if low - 1e-9 <= self.travelled_m < high - 1e-9 else self.cap_mps

    @property
    def plan_xy_m(self):
        detected = self.detour_m > 0.0 and self.travelled_m >= DETOUR_AT_M - 5.0
        end_m = self.length_m if detected else ROUTE_LENGTH_M[self.route]
        return np.array([[self.travelled_m, 0.0], [end_m, 0.0]])

    def _rails_w(self):
        f_ghz = self.f_hz / 1e9
        return {'CPU': 2.0 + 3.0 * f_ghz ** 2, 'MOTORS': 5.0 + 8.0 * self.speed_mps ** 2}

    def step(self, dt_s):
        before = dict(self._rail_j)
        start_s = self.time_s
        remaining_s = float(dt_s)
        while remaining_s > 1e-12 and not self.done:
            tau = min(SUBSTEP_S, remaining_s)
            speed = self.speed_mps
            # Stop the substep at the goal or at a zone edge, so the speed is constant within it.
            edges = [edge for edge in SLOW_ZONE_M + (self.length_m,) if edge > self.travelled_m + 1e-9]
            tau = min(tau, (min(edges) - self.travelled_m) / speed)
            for rail, power in self._rails_w().items():
                self._rail_j[rail] += power * tau
                self.true_energy_j += power * tau
            self.travelled_m += speed * tau
            self.time_s += tau
            remaining_s -= tau
            if self.detour_m > 0.0 and self.plan_version == 1 and self.travelled_m >= DETOUR_AT_M - 5.0:
                self.plan_version = 2
        elapsed = self.time_s - start_s
        self._last_avg = ({rail: (self._rail_j[rail] - before[rail]) / elapsed for rail in before}
                          if elapsed > 0 else None)

    def run(self):
        while not self.done:
            self.step(1.0)

    def measured_rail_power_w(self):
        rails = self._last_avg if self._last_avg is not None else self._rails_w()
        return {rail: power * (1.0 + self._noise.gauss(0.0, 0.01)) for rail, power in rails.items()}


class FakeBackend(object):
    """The evaluation backend over FakeSim; counts the constant-pair runs it was asked for."""

    def __init__(self):
        self.pair_runs = 0

    def route_names(self):
        return tuple(sorted(ROUTE_LENGTH_M))

    def make_sim(self, route, seed, f_hz, s_max_mps):
        return FakeSim(route, seed, f_hz, s_max_mps)

    def run_pair(self, route, seed, f_hz, s_max_mps):
        self.pair_runs += 1
        sim = FakeSim(route, seed, f_hz, s_max_mps)
        sim.run()
        return PairRun(float(f_hz), float(s_max_mps), sim.time_s, sim.true_energy_j, sim.succeeded)


# ---------------------------------------------------------------------------------------------- the fake
def test_fake_sim_is_deterministic_and_its_energy_is_the_rails_integral():
    runs = [FakeBackend().run_pair('A', 4, 2e9, 1.0) for _ in range(2)]
    assert runs[0] == runs[1]
    run = runs[0]
    # 40 m + 4 m detour; 4 m of slow zone at 0.5 m/s, the rest at 1 m/s.
    assert run.duration_s == pytest.approx(40.0 + 4.0 + 4.0, abs=1e-6)
    cpu_j = (2.0 + 3.0 * 4.0) * run.duration_s
    motors_j = (5.0 + 8.0 * 1.0) * 40.0 + (5.0 + 8.0 * 0.25) * 8.0
    assert run.energy_j == pytest.approx(cpu_j + motors_j, rel=1e-6)


def test_fake_sim_replans_before_its_detour():
    sim = FakeSim('B', 2, 1e9, 1.0)
    assert sim.plan_version == 1 and math.isclose(sim.plan_xy_m[-1][0], 60.0)
    while sim.plan_version == 1:
        sim.step(0.5)
    assert sim.travelled_m == pytest.approx(15.0, abs=0.5) and sim.plan_xy_m[-1][0] == pytest.approx(68.0)
