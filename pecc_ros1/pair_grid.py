"""The (f, s_max) pair grid: the Jetson AGX Xavier's CPU frequencies, the paper's profiled window of them
and its speed caps, and how closely a frequency must match one of them.

One home for these numbers, so the sweep, the table builder, the fakes and the tests cannot drift
apart. Frequencies are in Hz (sysfs lists kHz: multiply by 1000), speed caps in m/s.
"""
# The AGX Xavier's Carmel cpufreq table [kHz] (REFERENCE.md section 4): 29 steps of 76.8 MHz from 115.2 MHz.
XAVIER_CARMEL_STEP_KHZ = 76800
XAVIER_CARMEL_FREQUENCIES_KHZ = tuple(115200 + XAVIER_CARMEL_STEP_KHZ * step for step in range(29))
XAVIER_CARMEL_FREQUENCIES_HZ = tuple(khz * 1000.0 for khz in XAVIER_CARMEL_FREQUENCIES_KHZ)

# The paper's frequency window: below 1.11 GHz the robot cannot drive at high caps.
F_WINDOW_HZ = (1.11e9, 2.27e9)
# The paper's grid: the 16 Xavier frequencies in the window (1113.6 ... 2265.6 MHz) x 0.4 ... 2.4 m/s.
PAPER_F_HZ = tuple(f_hz for f_hz in XAVIER_CARMEL_FREQUENCIES_HZ if F_WINDOW_HZ[0] <= f_hz <= F_WINDOW_HZ[1])
PAPER_S_RANGE_MPS = (0.4, 2.4)
PAPER_S_STEP_MPS = 0.4
PAPER_S_MPS = (0.4, 0.8, 1.2, 1.6, 2.0, 2.4)

# A frequency read back or given matches an available one within this (sysfs is in kHz).
F_MATCH_TOLERANCE_HZ = 500.0
# Below this a value given as a frequency in Hz is surely kHz (sysfs), MHz or GHz; above the other, no CPU.
MIN_PLAUSIBLE_F_HZ = 1e7
MAX_PLAUSIBLE_F_HZ = 1e10
# The most speed caps a table or a sweep takes (a finer grid is refused before it is built): 1 cm/s steps
# over 10 m/s, finer than a DWA tells apart, and 1000 caps x a Jetson's ~30 frequencies is still a table a
# decision sweeps in about a millisecond.
MAX_SPEED_CAPS = 1000
