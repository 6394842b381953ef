"""The simulated AGR's RD model for profiles swept under the real move_base (pecc_ros1.sim.latency_rd_model)."""

import numpy as np
import pytest

from pecc_ros1.models.base import ModelError, resolve_model_class
from pecc_ros1.profile import Profile
from pecc_ros1.sim import compute
from pecc_ros1.sim.latency_rd_model import SimLatencyRdModel

SPEC = 'pecc_ros1.sim.latency_rd_model:SimLatencyRdModel'


def test_rd_is_the_cap_times_the_models_latency():
    f_hz = np.array([1113.6e6, 2265.6e6, 1420.8e6])
    s_mps = np.array([0.4, 1.12, 2.4])
    rd_m = SimLatencyRdModel().predict(f_hz, s_mps)
    assert rd_m == pytest.approx(s_mps * compute.nominal_latency_s(f_hz, s_mps))
    assert SimLatencyRdModel().predict(2265.6e6, np.array([0.4, 0.8])).shape == (2,)


def test_it_agrees_with_the_reference_profile_whose_sweep_saw_the_latency():
    reference = Profile.from_csv('config/profiles/xavier_reference.csv')
    rd_m = SimLatencyRdModel().predict(reference.pair_f_hz, reference.pair_s_max_mps)
    slow = reference.pair_s_max_mps <= 1.2      # where the stand-in's robot drives at its cap
    assert np.max(np.abs(rd_m[slow] / reference.pair_rd_m[slow] - 1.0)) < 0.05


def test_fit_takes_nothing_from_the_sweep_and_the_plugin_loads(tmp_path):
    model_class = resolve_model_class(SPEC, require_fit=True)
    model = model_class.fit(np.array([1.2e9]), np.array([0.8]), np.array([0.03]), 'rd_m')
    assert model.predict(1.2e9, 0.8) == pytest.approx(0.8 * compute.nominal_latency_s(1.2e9, 0.8))
    path = str(tmp_path / 'rd_model.json')
    model.save(path)
    assert SimLatencyRdModel.load(path).predict(1.2e9, 0.8) == pytest.approx(model.predict(1.2e9, 0.8))
    with pytest.raises(ModelError):
        model_class.fit(np.array([1.2e9]), np.array([0.8]), np.array([30.0]), 'power_w')


@pytest.mark.parametrize('content, field', [('{"kind": "mlp", "target": "rd_m"}', 'kind'),
                                            ('{"kind": "sim_latency_rd", "target": "power_w"}', 'target'),
                                            ('not json', 'cannot read')])
def test_a_bad_file_is_named_with_its_field(tmp_path, content, field):
    path = tmp_path / 'rd_model.json'
    path.write_text(content)
    with pytest.raises(ModelError) as caught:
        SimLatencyRdModel.load(str(path))
    assert str(path) in str(caught.value) and field in str(caught.value)
