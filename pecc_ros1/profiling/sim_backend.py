"""The sweep's sim backend: the simulated AGR in process, one pecc_ros1.sim run per (pair, run index)."""
from typing import Any, Dict, List, Optional, Sequence

from pecc_ros1.pair_grid import XAVIER_CARMEL_FREQUENCIES_KHZ
from pecc_ros1.profiling.grid import run_seed
from pecc_ros1.profiling.sweep import SweepError
from pecc_ros1.sim import compute, routes
from pecc_ros1.sim.run import run_fixed_pair, sweep_row

DEFAULT_SIM_ROUTE = 'profiling'


class SimSweepBackend(object):
    """The simulated AGR in process: one pecc_ros1.sim run per call, seeded by (pair, run index)."""

    def __init__(self, route_name=DEFAULT_SIM_ROUTE, base_seed=0, available_khz=None):
        # type: (str, int, Optional[Sequence[int]]) -> None
        try:
            routes.get_route(route_name)
        except routes.UnknownRouteError as error:
            raise SweepError('--route: %s' % error)
        self.route_name = route_name
        self.base_seed = int(base_seed)
        self._available_khz = tuple(available_khz or XAVIER_CARMEL_FREQUENCIES_KHZ)

    def available_frequencies_hz(self):
        # type: () -> List[float]
        """The simulated robot is an AGX Xavier: its Carmel cpufreq table."""
        return [khz * 1000.0 for khz in self._available_khz]

    def rail_names(self):
        # type: () -> List[str]
        return list(compute.RAILS)

    def run_pair(self, f_hz, s_max_mps, run_index):
        # type: (float, float, int) -> Dict[str, Any]
        seed = run_seed(self.base_seed, f_hz, s_max_mps, run_index)
        return dict(sweep_row(run_fixed_pair(self.route_name, seed, f_hz, s_max_mps), run=run_index))

    def close(self):
        # type: () -> None
        pass
