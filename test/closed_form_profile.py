"""The tests' own profile, shared by pytest (test/unit) and the rostests (test/ros).

Closed forms, so the decisions the tests expect do not move when the reference profile is regenerated:
the Xavier's 16 Carmel frequencies x 0.40..2.40 m/s. Its J/m spans 23.95 (the EE pair, near 1.2 m/s) to
30.1 J/m (the fastest pair meeting RD <= 0.5 m), between which budgets of a few hundred joules over a
10 m plan choose. ROS-free: numpy and the core only.
"""
import numpy as np

from pecc_ros1.pair_grid import PAPER_F_HZ
from pecc_ros1.profile import Profile

XAVIER_F_HZ = np.array(PAPER_F_HZ)
SPEED_CAPS_MPS = np.round(np.arange(0.40, 2.4001, 0.04), 2)


def power_w(f_hz, s_mps):
    """Base load + computing (grows with f) + locomotion (grows with s^2): J/m is least near 1.2 m/s."""
    return 10.0 + 8.0 * (f_hz / XAVIER_F_HZ[-1]) ** 2 + 12.0 * s_mps ** 2


def rd_m(f_hz, s_mps):
    """Speed x latency, latency growing with s_max and falling with f."""
    return s_mps * (0.1 + 0.15 * s_mps) * (XAVIER_F_HZ[-1] / f_hz)


def closed_form_profile(source):
    return Profile.from_functions(XAVIER_F_HZ, SPEED_CAPS_MPS, power_w, rd_m, source=source)
