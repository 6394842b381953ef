"""The power ratio kept in pecc_node's state file: what a restarted node starts from, and what it drops."""
import json
import logging

import numpy as np
import pytest

from pecc_ros1.actuators.state import StateFile
from pecc_ros1.power_ratio_store import (SECTION, PowerRatioStore, profile_sha256, ratio_section,
                                         restored_ratio)
from pecc_ros1.profile import Profile

NOW_S = 1.9e9
DAY_S = 86400.0


def small_profile(power_scale=1.0, extra=None):
    return Profile([1e9, 2e9], [0.5, 1.0], power_scale * np.array([[10.0, 14.0], [12.0, 17.0]]),
                   np.array([[0.1, 0.2], [0.05, 0.1]]), extra=extra, source='small')


def test_the_profile_hash_follows_its_numbers_not_its_name():
    base = profile_sha256(small_profile())
    assert base == profile_sha256(Profile([1e9, 2e9], [0.5, 1.0], small_profile().power_w, small_profile().rd_m,
                                          source='another name'))
    assert profile_sha256(small_profile(power_scale=1.01)) != base
    assert profile_sha256(small_profile(extra={'avg_speed_mps': np.full((2, 2), 0.4)})) != base
    assert len(base) == 64


def test_a_fresh_ratio_of_this_profile_is_restored():
    section = ratio_section(1.0734, NOW_S - 3600.0, 'abc')
    assert restored_ratio(section, 'abc', NOW_S, DAY_S) == (1.0734, '')
    assert restored_ratio(None, 'abc', NOW_S, DAY_S) == (None, '')
    # a little clock skew is tolerated
    assert restored_ratio(ratio_section(0.9, NOW_S + 5.0, 'abc'), 'abc', NOW_S, DAY_S) == (0.9, '')


@pytest.mark.parametrize('section, reason', [
    (ratio_section(1.07, NOW_S - 100.0, 'other'), 'measured against another profile'),
    (ratio_section(1.07, NOW_S - DAY_S - 1.0, 'abc'), 'older than ~power_ratio_max_age_s (86400 s)'),
    (ratio_section(1.07, NOW_S + 3600.0, 'abc'), 'in the future'),
    (ratio_section(7.0, NOW_S, 'abc'), 'field ratio: 7.0 is outside [0.5, 2]'),
    ({'ratio': float('nan'), 'measured_at_s': NOW_S, 'profile_sha256': 'abc'}, 'field ratio: expected a finite'),
    ({'ratio': '1.1', 'measured_at_s': NOW_S, 'profile_sha256': 'abc'}, 'field ratio: expected a finite'),
    ({'ratio': True, 'measured_at_s': NOW_S, 'profile_sha256': 'abc'}, 'field ratio: expected a finite'),
    ({'ratio': 1.1, 'profile_sha256': 'abc'}, 'field measured_at_s: expected a finite number, read None'),
    ([1.1], 'expected an object'),
])
def test_a_ratio_that_does_not_hold_is_dropped_with_the_reason(section, reason):
    ratio, why = restored_ratio(section, 'abc', NOW_S, DAY_S)
    assert ratio is None and reason in why


def test_a_max_age_of_0_never_restores():
    ratio, why = restored_ratio(ratio_section(1.07, NOW_S, 'abc'), 'abc', NOW_S, 0.0)
    assert ratio is None and '~power_ratio_max_age_s is 0' in why


class DictState(object):
    def __init__(self, fail=False):
        self.sections = {}
        self.fail = fail

    def save(self, section, value):
        if self.fail:
            raise OSError(28, 'No space left on device')
        self.sections[section] = dict(value)


def test_the_store_saves_each_newly_measured_ratio_with_its_time_and_hash():
    profile, clock = small_profile(), [NOW_S]
    state = DictState()
    store = PowerRatioStore(state, profile, clock=lambda: clock[0])
    assert store.restore({}) is None
    store.save_if_new(1.0, 0)
    assert state.sections == {}  # the controller measured nothing yet
    store.save_if_new(1.05, 1)
    assert state.sections[SECTION] == {'ratio': 1.05, 'measured_at_s': NOW_S, 'profile_sha256': profile_sha256(profile)}
    clock[0] += 500.0
    store.save_if_new(1.05, 1)  # nothing new: its time stays the measurement's
    assert state.sections[SECTION]['measured_at_s'] == NOW_S
    store.save_if_new(1.06, 2)
    assert state.sections[SECTION] == ratio_section(1.06, NOW_S + 500.0, profile_sha256(profile))
    PowerRatioStore(None, profile).save_if_new(1.2, 5)  # no state file: nothing, no error


def test_a_disk_that_refuses_is_said_not_raised(caplog):
    store = PowerRatioStore(DictState(fail=True), small_profile(), source='/x/state.json')
    with caplog.at_level(logging.ERROR, logger='pecc_ros1'):
        store.save_if_new(1.05, 1)
    assert 'power ratio 1.0500 not kept' in caplog.text and '/x/state.json' in caplog.text


def test_a_restarted_node_starts_from_the_ratio_in_its_state_file(tmp_path, caplog):
    path = str(tmp_path / 'state.json')
    profile, clock = small_profile(), [NOW_S]
    first = StateFile(path)
    first.save('dwa', {'server': '/dwa', 'values': {'max_vel_x': 0.5}})
    PowerRatioStore(first, profile, clock=lambda: clock[0]).save_if_new(1.0812, 1)
    with open(path) as stream:
        assert set(json.load(stream)) == {'dwa', SECTION}  # the actuators' sections are kept
    clock[0] += 120.0
    left = StateFile(path).load()
    restarted = PowerRatioStore(StateFile(path), profile, source=path, clock=lambda: clock[0])
    with caplog.at_level(logging.INFO, logger='pecc_ros1'):
        assert restarted.restore(left) == 1.0812
    assert 'power ratio 1.0812 restored (measured 120 s ago)' in caplog.text
    caplog.clear()
    with caplog.at_level(logging.WARNING, logger='pecc_ros1'):
        assert PowerRatioStore(None, small_profile(1.1), source=path).restore(left) is None
        assert PowerRatioStore(None, profile, max_age_s=60.0, source=path, clock=lambda: clock[0]).restore(left) is None
    assert caplog.text.count('power ratio dropped') == 2 and 'another profile' in caplog.text
    assert 'older than ~power_ratio_max_age_s (60 s)' in caplog.text
