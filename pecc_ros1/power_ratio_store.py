"""The power ratio PECC-cal carries to the robot's next task, kept across restarts of pecc_node.

ROS-free. TaskController.power_ratio_prior is the robot's power / its profile's as the last PECC-cal
task measured it (calibration.CARRY_MIN_TIME_S or more). A restarted node (a crash, a SIGKILL, a power
cut or a clean stop) would start again from 1, so the node keeps it in its state file (~state_path,
actuators.state.StateFile), section 'power_ratio':

    {"ratio": 1.0123, "measured_at_s": <wall clock, s since the epoch>, "profile_sha256": "<hex>"}

A restarted node starts from it unless the profile is not the one it was measured against (another
hash: the ratio is relative to the profile's power), or it is older than ~power_ratio_max_age_s (the
payload, the floor and the temperature it reflects change), or it cannot be read; what is dropped, and
why, is said. The wall clock, not ROS time: sim time starts again with every graph.

The section lives as long as the state file: a clean stop that restores every actuator removes the
file, and the next start begins from 1 as a first start does. So graphs that share a state file path
(rostests on one master port, sim_demo runs) never start from one another's robot.
"""
import hashlib
import logging
import time
from typing import Any, Callable, Dict, Optional, Tuple

import numpy as np

from pecc_ros1.calibration import POWER_RATIO_LIMITS
from pecc_ros1.hardware.cpufreq import is_finite_number
from pecc_ros1.profile import Profile

LOG = logging.getLogger(__name__)

SECTION = 'power_ratio'
DEFAULT_MAX_AGE_S = 86400.0  # a day: a ratio from the day before reflects another payload or floor
CLOCK_SKEW_S = 60.0          # a stamp this far in the future is the wall clock's fault: not trusted


def profile_sha256(profile):
    # type: (Profile) -> str
    """A hash of the profile's numbers (pairs, power, RD and every extra column), not of its file."""
    digest = hashlib.sha256()
    arrays = [('f_hz', profile.f_hz), ('s_max_mps', profile.s_max_mps), ('power_w', profile.power_w),
              ('rd_m', profile.rd_m)] + sorted(profile.extra.items())
    for name, values in arrays:
        digest.update(name.encode('ascii', 'replace'))
        digest.update(np.ascontiguousarray(values, dtype='<f8').tobytes())
    return digest.hexdigest()


def ratio_section(ratio, measured_at_s, profile_hash):
    # type: (float, float, str) -> Dict[str, Any]
    return {'ratio': float(ratio), 'measured_at_s': float(measured_at_s), 'profile_sha256': str(profile_hash)}


def restored_ratio(section, profile_hash, now_s, max_age_s):
    # type: (Any, str, float, float) -> Tuple[Optional[float], str]
    """(the ratio to start from, '') or (None, why it is dropped); (None, '') when there is none."""
    if section is None:
        return None, ''
    if not isinstance(section, dict):
        return None, 'expected an object, read %r' % (section,)
    for field in ('ratio', 'measured_at_s'):
        if not is_finite_number(section.get(field)):
            return None, 'field %s: expected a finite number, read %r' % (field, section.get(field))
    ratio, measured_at_s = float(section['ratio']), float(section['measured_at_s'])
    low, high = POWER_RATIO_LIMITS
    if not low <= ratio <= high:
        return None, 'field ratio: %r is outside [%g, %g]' % (ratio, low, high)
    if section.get('profile_sha256') != profile_hash:
        return None, 'measured against another profile (sha256 %s, this one %s)' % (
            section.get('profile_sha256'), profile_hash)
    if not max_age_s > 0.0:
        return None, '~power_ratio_max_age_s is 0: a kept ratio is never started from'
    age_s = float(now_s) - measured_at_s
    if age_s < -CLOCK_SKEW_S:
        return None, 'stamped %.0f s in the future (the wall clock was set back?)' % -age_s
    if age_s > max_age_s:
        return None, 'measured %.0f s ago, older than ~power_ratio_max_age_s (%g s)' % (age_s, max_age_s)
    return ratio, ''


class PowerRatioStore(object):
    """The state file's 'power_ratio' section, for one node and its profile.

    state: an object with save(section, value) (StateFile), or None (no ~state_path: nothing is kept).
    """

    def __init__(self, state, profile, max_age_s=DEFAULT_MAX_AGE_S, source='state file', clock=time.time):
        # type: (Any, Profile, float, str, Callable[[], float]) -> None
        self.state = state
        self.profile_hash = profile_sha256(profile)
        self.max_age_s = float(max_age_s)
        self.source = source
        self.clock = clock
        self.saved_count = None  # type: Optional[int]  # the controller's count of ratios at the last save

    def restore(self, left, measured_count=0):
        # type: (Dict[str, Any], int) -> Optional[float]
        """The ratio a node before this one kept in left (the state file's sections), if still good; said
        either way. measured_count: the controller's count now (that ratio is not saved again)."""
        ratio, reason = restored_ratio(left.get(SECTION), self.profile_hash, self.clock(), self.max_age_s)
        self.saved_count = measured_count
        if reason:
            LOG.warning('%s: power ratio dropped (%s): the next task starts from the profile\'s power',
                        self.source, reason)
        elif ratio is not None:
            LOG.info('%s: power ratio %.4f restored (measured %.0f s ago): the next task starts from it',
                     self.source, ratio, self.clock() - float(left[SECTION]['measured_at_s']))
        return ratio

    def save_if_new(self, ratio, measured_count):
        # type: (float, int) -> None
        """Keep ratio when the controller measured one since the last save (measured_count moved)."""
        if self.state is None or measured_count == self.saved_count:
            return
        self.saved_count = measured_count
        try:
            self.state.save(SECTION, ratio_section(ratio, self.clock(), self.profile_hash))
        except (IOError, OSError) as error:
            LOG.error('%s: power ratio %.4f not kept (%s): a restarted node starts from the profile\'s power',
                      self.source, ratio, error)
