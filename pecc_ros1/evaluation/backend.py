"""What the evaluation needs from a simulator, and the real one (pecc_ros1.sim).

A backend makes a simulated robot for (route, seed) started at a pair, and drives a whole run at one
constant pair (for the hindsight oracle). The evaluation talks to the simulator only through it, so
tests can put a small fake in its place. A backend must be picklable (the grid runs in worker
processes): hold parameters, not open simulators.

The robot a backend makes has the AgrSim interface the runner uses:
  set_speed_cap(s_max_mps), set_cpu_frequency(f_hz), step(dt_s),
  time_s, x_m, y_m, travelled_m, done, succeeded, plan_xy_m, plan_version,
  measured_rail_power_w() -> {rail: W}, true_energy_j.
"""
import collections
from typing import Optional, Sequence

from pecc_ros1.sim.params import SimParams

PairRun = collections.namedtuple('PairRun', 'f_hz s_max_mps duration_s energy_j succeeded')
PairRun.__doc__ = 'One whole run at a constant pair: travel time [s], true energy [J], goal reached.'


class SimBackend(object):
    """pecc_ros1.sim: AgrSim for the controller runs, run_fixed_pair for the oracle."""

    def __init__(self, params=None):
        # type: (Optional[SimParams]) -> None
        self.params = params  # None for the calibrated defaults

    def route_names(self):
        # type: () -> Sequence[str]
        from pecc_ros1.sim.routes import ROUTES
        return tuple(ROUTES)

    def make_sim(self, route, seed, f_hz, s_max_mps):
        from pecc_ros1.sim.physics import AgrSim
        return AgrSim(route, seed, params=self.params, f_hz=f_hz, s_max_mps=s_max_mps, record_cycles=False)

    def run_pair(self, route, seed, f_hz, s_max_mps):
        # type: (str, int, float, float) -> PairRun
        from pecc_ros1.sim.run import run_fixed_pair
        summary = run_fixed_pair(route, seed, f_hz, s_max_mps, params=self.params)
        return PairRun(float(f_hz), float(s_max_mps), summary.duration_s, summary.energy_j, bool(summary.succeeded))
