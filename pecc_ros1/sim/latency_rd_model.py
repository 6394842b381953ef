"""The simulated AGR's reaction distance from its own latency model, as a model plugin (pecc_ros1.models.base).

Under the real move_base (sim_agr ~move_base real) the simulated robot's e2e latency L(f, s_max)
(pecc_ros1.sim.compute) is applied between /cmd_vel and the motors (pecc_ros1.sim.cmd_vel_robot), where a
profiling sweep cannot see it: the sweep pairs each scan with the next /cmd_vel, which follows it after
move_base's own few milliseconds, so its rd_m column holds move_base's latency only. This model gives the
RD the robot really has at its cap, s_max x L(f, s_max), and its fit() takes nothing from the sweep:

    train_models --runs SWEEP.csv --rd-model-class pecc_ros1.sim.latency_rd_model:SimLatencyRdModel ...

(The stand-in's sweeps see L itself: its planning cycle publishes /cmd_vel one latency after its scan.)
"""
import json

import numpy as np

from pecc_ros1.models.base import ModelError, PairModel
from pecc_ros1.sim import compute
from pecc_ros1.sim.params import DEFAULT_PARAMS

KIND = 'sim_latency_rd'


class SimLatencyRdModel(PairModel):
    target = 'rd_m'

    def predict(self, f_hz, s_max_mps):
        f_hz, s_max_mps = np.broadcast_arrays(np.asarray(f_hz, dtype=float), np.asarray(s_max_mps, dtype=float))
        return s_max_mps * compute.nominal_latency_s(f_hz, s_max_mps, DEFAULT_PARAMS)

    def save(self, path):
        # type: (str) -> None
        with open(path, 'w') as handle:
            json.dump({'kind': KIND, 'target': self.target,
                       'note': 'rd_m = s_max x the simulated AGR\'s e2e latency (pecc_ros1.sim.compute)'}, handle)

    @classmethod
    def load(cls, path):
        # type: (str) -> SimLatencyRdModel
        try:
            with open(path) as handle:
                document = json.load(handle)
        except (IOError, OSError, ValueError) as error:
            raise ModelError('%s: cannot read the model (%s)' % (path, error))
        if not isinstance(document, dict) or document.get('kind') != KIND:
            raise ModelError('%s: field kind: expected %r' % (path, KIND))
        if document.get('target') != cls.target:
            raise ModelError('%s: field target: expected %r, got %r' % (path, cls.target, document.get('target')))
        return cls()

    @classmethod
    def fit(cls, f_hz, s_max_mps, values, target, seed=0, progress=False, **options):
        """The model needs no training: the sweep's values (move_base's latency only) are not used."""
        if target != cls.target:
            raise ModelError('%s predicts %s, not %s' % (cls.__name__, cls.target, target))
        return cls()
