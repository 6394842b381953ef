"""The DWA speed actuator's logic, against a fake dynamic_reconfigure link (no ROS master).

The rostests (test/ros/test_pecc_node.py, test_pecc_faults.py) run the same class against a real
dynamic_reconfigure server; here the timing and the faults are controlled exactly.
"""
import logging
import threading
import time

import pytest

from pecc_ros1.actuators.speed import SpeedActuator, SpeedServerUnavailable, cap_values

DWA_DEFAULTS = {'max_vel_x': 0.55, 'max_vel_trans': 0.55, 'min_vel_x': 0.0, 'min_vel_trans': 0.1,
                'max_vel_theta': 1.0}


class FakeDwa(object):
    """A DWA reconfigure server: merges updates, publishes each config to the clients' callbacks."""

    def __init__(self, config=None, up=True, max_trans=None):
        self.config = dict(DWA_DEFAULTS if config is None else config)
        self.up = up
        self.max_trans = max_trans  # clamp max_vel_trans like a .cfg upper limit
        self.updates = []  # the change dicts received, in order
        self.connects = []  # times of connection attempts
        self.block_connect_s = 0.0
        self.callbacks = []
        self.lock = threading.Lock()

    def factory(self, server_name, timeout_s, callback):
        self.connects.append(time.monotonic())
        if self.block_connect_s:
            time.sleep(self.block_connect_s)
        if not self.up:
            raise SpeedServerUnavailable('%s/set_parameters: timeout exceeded' % server_name)
        return FakeClient(self, callback)

    def publish(self):
        for callback in list(self.callbacks):
            callback(dict(self.config))

    def set_externally(self, **values):
        """Someone else (move_slow_and_clear, rqt) reconfigures DWA."""
        with self.lock:
            self.config.update(values)
        self.publish()

    def restart(self, config=None):
        self.config = dict(DWA_DEFAULTS if config is None else config)
        self.up = True


class FakeClient(object):
    def __init__(self, server, callback):
        self.server = server
        self.callback = callback
        server.callbacks.append(callback)
        callback(dict(server.config))  # the latched parameter_updates

    def configuration(self):
        return dict(self.server.config)

    def update(self, changes):
        if not self.server.up:
            raise SpeedServerUnavailable('service call failed')
        with self.server.lock:
            applied = dict(changes)
            if self.server.max_trans is not None and 'max_vel_trans' in applied:
                applied['max_vel_trans'] = min(applied['max_vel_trans'], self.server.max_trans)
            self.server.config.update(applied)
            self.server.updates.append(dict(changes))
        self.server.publish()
        return dict(self.server.config)

    def alive(self, timeout_s):
        return self.server.up

    def close(self):
        if self.callback in self.server.callbacks:
            self.server.callbacks.remove(self.callback)


def speeds(config):
    return tuple(config[key] for key in ('max_vel_x', 'max_vel_trans', 'min_vel_x', 'min_vel_trans'))


def wait_until(predicate, timeout_s=2.0):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.005)
    raise AssertionError('condition not met within %.1f s' % timeout_s)


@pytest.fixture
def make():
    made = []

    def build(server, **options):
        options.setdefault('retry_min_s', 0.01)
        options.setdefault('retry_max_s', 0.04)
        options.setdefault('health_period_s', 0.02)
        actuator = SpeedActuator('/move_base/DWAPlannerROS', client_factory=server.factory, **options)
        actuator.start()
        made.append(actuator)
        return actuator
    yield build
    for actuator in made:
        actuator.shutdown(0.5)


def test_cap_values_set_both_maxima_and_keep_the_minima_at_or_below():
    originals = {'max_vel_x': 0.55, 'max_vel_trans': 0.55, 'min_vel_x': 0.2, 'min_vel_trans': 0.3}
    assert cap_values(1.2, originals) == {'max_vel_x': 1.2, 'max_vel_trans': 1.2, 'min_vel_x': 0.2,
                                          'min_vel_trans': 0.3}
    assert cap_values(0.25, originals) == {'max_vel_x': 0.25, 'max_vel_trans': 0.25, 'min_vel_x': 0.2,
                                           'min_vel_trans': 0.25}
    # A planner with max_vel_x only (TEB-like) gets only what it has.
    assert cap_values(0.4, {'max_vel_x': 0.55}) == {'max_vel_x': 0.4}


def test_sets_the_cap_and_restores_the_minima_when_it_rises(make):
    server = FakeDwa(dict(DWA_DEFAULTS, min_vel_x=0.3, min_vel_trans=0.4))
    actuator = make(server)
    actuator.request_cap(0.25)
    assert actuator.wait_synced(2.0)
    assert speeds(server.config) == (0.25, 0.25, 0.25, 0.25)
    actuator.request_cap(1.5)
    assert actuator.wait_synced(2.0)
    assert speeds(server.config) == (1.5, 1.5, 0.3, 0.4)
    assert actuator.state()['applied_cap_mps'] == 1.5
    assert server.config['max_vel_theta'] == 1.0, 'nothing else is touched'


def test_writes_only_what_changes(make):
    server = FakeDwa()
    actuator = make(server)
    actuator.request_cap(0.8)
    assert actuator.wait_synced(2.0)
    actuator.request_cap(0.8)
    assert actuator.wait_synced(2.0)
    time.sleep(0.05)
    assert server.updates == [{'max_vel_x': 0.8, 'max_vel_trans': 0.8}]
    assert actuator.state()['writes'] == 1


def test_absent_at_start_retries_with_back_off_then_applies(make):
    server = FakeDwa(up=False)
    actuator = make(server, retry_min_s=0.01, retry_max_s=0.04)
    actuator.request_cap(0.7)
    wait_until(lambda: len(server.connects) >= 6)
    assert actuator.failing and 'timeout' in actuator.state()['error']
    gaps = [b - a for a, b in zip(server.connects, server.connects[1:])]
    assert max(gaps[2:]) >= 0.035, gaps  # 10 ms doubling to a 40 ms ceiling (a sleep never ends early
    assert max(gaps) < 1.0, gaps         # but for the first, which request_cap wakes)
    server.up = True
    assert actuator.wait_synced(2.0)
    assert speeds(server.config)[:2] == (0.7, 0.7)
    state = actuator.state()
    assert state['connected'] and state['error'] is None and not actuator.failing
    assert state['originals'] == {k: DWA_DEFAULTS[k] for k in ('max_vel_x', 'max_vel_trans', 'min_vel_x',
                                                               'min_vel_trans')}


def test_gone_mid_run_is_noticed_and_the_cap_reapplied_to_the_restarted_server(make):
    server = FakeDwa()
    actuator = make(server)
    actuator.request_cap(0.9)
    assert actuator.wait_synced(2.0)
    server.up = False
    wait_until(lambda: actuator.state()['error'] is not None)
    assert not actuator.state()['connected']
    server.restart()  # move_base restarted from its YAML: the cap is gone
    wait_until(lambda: speeds(server.config)[:2] == (0.9, 0.9))
    assert actuator.state()['connected']


def test_a_failed_write_is_retried(make):
    server = FakeDwa()
    actuator = make(server)
    actuator.request_cap(0.9)
    assert actuator.wait_synced(2.0)
    server.up = False
    actuator.request_cap(0.6)
    wait_until(lambda: actuator.failing)
    server.up = True
    assert actuator.wait_synced(2.0)
    assert speeds(server.config)[:2] == (0.6, 0.6)


def test_a_change_behind_its_back_is_warned_once_and_not_fought(make, caplog):
    server = FakeDwa()
    actuator = make(server)
    actuator.request_cap(1.2)
    assert actuator.wait_synced(2.0)
    with caplog.at_level(logging.WARNING, logger='pecc_ros1.actuators.speed'):
        server.set_externally(max_vel_x=0.3, max_vel_trans=0.3)  # move_slow_and_clear
        server.set_externally(max_vel_x=0.3, max_vel_trans=0.3)  # the same again: no second warning
    warnings = [r for r in caplog.records if 'behind PECC' in r.getMessage()]
    assert len(warnings) == 1 and 'max_vel_x=0.300' in warnings[0].getMessage()
    # It says what happens: nothing is re-applied until PECC writes the cap again.
    assert 'not fought' in warnings[0].getMessage() and 'next decision' not in warnings[0].getMessage()
    time.sleep(0.05)
    state = actuator.state()
    assert state['overrides'] == 1 and state['overridden']
    assert speeds(server.config)[:2] == (0.3, 0.3), 'it does not fight back'
    server.set_externally(max_vel_x=1.2, max_vel_trans=1.2)  # move_slow_and_clear restores
    assert not actuator.state()['overridden']
    server.set_externally(max_vel_x=0.3, max_vel_trans=0.3)
    actuator.request_cap(1.2)  # PECC's next write (a new pair) re-asserts the cap
    assert actuator.wait_synced(2.0)
    assert speeds(server.config)[:2] == (1.2, 1.2)
    assert actuator.state()['overrides'] == 2


def test_its_own_writes_are_not_overrides(make, caplog):
    server = FakeDwa()
    actuator = make(server)
    with caplog.at_level(logging.WARNING, logger='pecc_ros1.actuators.speed'):
        for cap in (0.5, 1.0, 0.7, 1.3):
            actuator.request_cap(cap)
            assert actuator.wait_synced(2.0)
    assert actuator.state()['overrides'] == 0
    assert not [r for r in caplog.records if 'behind PECC' in r.getMessage()]


def test_shutdown_restores_what_it_found(make):
    server = FakeDwa(dict(DWA_DEFAULTS, min_vel_trans=0.4))
    actuator = make(server)
    actuator.request_cap(0.2)
    assert actuator.wait_synced(2.0)
    assert actuator.shutdown(2.0)
    assert speeds(server.config) == (0.55, 0.55, 0.0, 0.4)


def test_shutdown_without_a_write_touches_nothing(make):
    server = FakeDwa()
    actuator = make(server)
    wait_until(lambda: actuator.state()['connected'])
    server.set_externally(max_vel_x=0.3)  # someone else's change is theirs to keep
    assert actuator.shutdown(2.0)
    assert server.updates == [] and server.config['max_vel_x'] == 0.3


def test_never_blocks_the_caller(make):
    server = FakeDwa()
    server.block_connect_s = 0.5  # a server that takes its time
    actuator = make(server)
    begin = time.monotonic()
    for cap in (0.5, 0.6, 0.7):
        actuator.request_cap(cap)
    actuator.state()
    assert time.monotonic() - begin < 0.4  # each connect takes 0.5 s: the caller waited for none
    assert actuator.wait_synced(3.0)
    assert speeds(server.config)[:2] == (0.7, 0.7)
    assert len(server.updates) == 1, 'only the newest target is written'


def test_shutdown_gives_up_after_its_timeout_when_the_server_is_gone(make):
    server = FakeDwa()
    actuator = make(server)
    actuator.request_cap(0.4)
    assert actuator.wait_synced(2.0)
    server.up = False
    begin = time.monotonic()
    assert not actuator.shutdown(0.3)
    assert time.monotonic() - begin < 1.5


def test_a_server_without_speed_caps_is_refused(make):
    server = FakeDwa({'sim_time': 1.7})
    actuator = make(server)
    wait_until(lambda: actuator.state()['error'] is not None)
    assert 'neither max_vel_x nor max_vel_trans' in actuator.state()['error']


def test_a_clamped_cap_is_reported(make, caplog):
    server = FakeDwa(max_trans=1.0)
    actuator = make(server)
    with caplog.at_level(logging.WARNING, logger='pecc_ros1.actuators.speed'):
        actuator.request_cap(1.5)
        assert actuator.wait_synced(2.0)
        wait_until(lambda: [r for r in caplog.records if 'clamped' in r.getMessage()])  # logged after the sync
    assert actuator.state()['applied_cap_mps'] == 1.0
    assert actuator.state()['overrides'] == 0, 'what the server accepted is what it compares against'


def test_raising_the_cap_above_what_dwa_was_configured_with_is_warned_once(make, caplog):
    server = FakeDwa()
    actuator = make(server)
    with caplog.at_level(logging.WARNING, logger='pecc_ros1.actuators.speed'):
        for cap in (0.5, 1.2, 0.4, 1.5):
            actuator.request_cap(cap)
            assert actuator.wait_synced(2.0)
        wait_until(lambda: [r for r in caplog.records if 'above the 0.550' in r.getMessage()])
        time.sleep(0.05)
    assert len([r for r in caplog.records if 'above the' in r.getMessage()]) == 1


def test_a_limit_lowers_the_cap_at_once_and_its_release_restores_the_target(make):
    server = FakeDwa()
    actuator = make(server)
    actuator.request_cap(1.0)
    assert actuator.wait_synced(2.0)
    actuator.set_limit(0.45)
    assert actuator.wait_synced(2.0)
    assert speeds(server.config) == (0.45, 0.45, 0.0, 0.1)
    assert actuator.state()['applied_cap_mps'] == 0.45 and actuator.state()['requested_cap_mps'] == 1.0
    actuator.request_cap(0.8)  # a new decision while limited: still under the limit
    assert actuator.wait_synced(2.0)
    assert speeds(server.config)[:2] == (0.45, 0.45)
    actuator.set_limit(None)
    assert actuator.wait_synced(2.0)
    assert speeds(server.config)[:2] == (0.8, 0.8)
    actuator.set_limit(2.0)  # above the cap: nothing to write
    assert actuator.wait_synced(2.0)
    assert speeds(server.config)[:2] == (0.8, 0.8) and len(server.updates) == 3, server.updates


def test_a_limit_without_a_cap_of_its_own_applies_under_what_dwa_had_and_goes_back(make):
    server = FakeDwa()
    actuator = make(server)
    wait_until(lambda: actuator.state()['connected'])
    actuator.set_limit(0.8)  # above the 0.55 DWA has: never raises it
    assert actuator.wait_synced(2.0)
    time.sleep(0.05)
    assert server.updates == []
    actuator.set_limit(0.3)
    assert actuator.wait_synced(2.0)
    assert speeds(server.config)[:2] == (0.3, 0.3)
    actuator.set_limit(None)
    assert actuator.wait_synced(2.0)
    assert speeds(server.config) == speeds(DWA_DEFAULTS)


def test_a_limit_set_before_the_server_is_up_is_applied_when_it_comes(make):
    server = FakeDwa(up=False)
    actuator = make(server)
    actuator.set_limit(0.2)
    assert not actuator.wait_synced(0.1)
    server.up = True
    assert actuator.wait_synced(2.0)
    assert speeds(server.config)[:2] == (0.2, 0.2)


def test_shutdown_under_a_limit_restores_what_it_found(make):
    server = FakeDwa()
    actuator = make(server)
    actuator.request_cap(1.0)
    actuator.set_limit(0.3)
    assert actuator.wait_synced(2.0)
    assert speeds(server.config)[:2] == (0.3, 0.3)
    assert actuator.shutdown(2.0)
    assert speeds(server.config) == speeds(DWA_DEFAULTS)


def test_the_shutdown_says_what_was_restored_and_what_not(make):
    absent = make(FakeDwa(up=False))
    wait_until(lambda: absent.state()['error'])
    assert absent.restore_outcome(absent.shutdown(0.2)).startswith('never reached (')
    untouched = make(FakeDwa())
    wait_until(lambda: untouched.state()['connected'])
    assert untouched.restore_outcome(untouched.shutdown(1.0)) == 'nothing changed'
    server = FakeDwa()
    written = make(server)
    written.request_cap(0.3)
    assert written.wait_synced(2.0)
    assert written.restore_outcome(written.shutdown(1.0)) == 'restored'
    server = FakeDwa()
    lost = make(server)
    lost.request_cap(0.3)
    assert lost.wait_synced(2.0)
    server.up = False
    assert lost.restore_outcome(lost.shutdown(0.3)).startswith('NOT restored (')


class FrozenClient(FakeClient):
    """A server that accepts set_parameters and does not answer while frozen (SIGSTOP)."""

    def update(self, changes):
        self.server.thawed.wait()
        return FakeClient.update(self, changes)


def test_a_frozen_server_is_abandoned_after_the_timeout_and_retried(make):
    server = FakeDwa()
    server.thawed = threading.Event()
    server.factory_class = FrozenClient
    frozen_factory = lambda name, timeout_s, callback: FrozenClient(server, callback)  # noqa: E731
    server.factory = frozen_factory
    actuator = make(server, connect_timeout_s=0.2)
    wait_until(lambda: actuator.state()['connected'])
    started = time.monotonic()
    actuator.request_cap(0.3)
    wait_until(lambda: actuator.failing, timeout_s=2.0)
    assert time.monotonic() - started < 1.0, 'the call is abandoned after connect_timeout_s, not waited on'
    state = actuator.state()
    assert state['abandoned_calls'] >= 1 and 'not answered within 0.2 s' in state['error']
    assert state['confirmed_cap_mps'] == 0.55, 'DWA still holds what it had: that is what is confirmed'
    assert actuator.requested_cap_mps == 0.3
    # Two more cycles of reconnect-and-abandon: at no moment of them does it look fine (a reconnection
    # is not the cap taken).
    target_calls = state['abandoned_calls'] + 2
    deadline = time.monotonic() + 5.0
    while actuator.state()['abandoned_calls'] < target_calls and time.monotonic() < deadline:
        now = actuator.state()
        assert actuator.failing and now['error'] and 'not answered' in now['error'], now
        time.sleep(0.002)
    assert actuator.state()['abandoned_calls'] >= target_calls
    wait_until(lambda: actuator.state()['unanswered_s'] > 0.3)
    server.thawed.set()  # the server answers again: the cap is applied on a new link
    assert actuator.wait_synced(3.0)
    assert not actuator.failing and actuator.state()['unanswered_s'] is None
    assert actuator.confirmed_cap_mps == 0.3 and speeds(server.config)[:2] == (0.3, 0.3)


def test_shutdown_on_a_frozen_server_ends_in_time_and_says_not_restored(make):
    server = FakeDwa()
    server.thawed = threading.Event()
    server.thawed.set()
    server.factory = lambda name, timeout_s, callback: FrozenClient(server, callback)
    actuator = make(server, connect_timeout_s=0.2)
    actuator.request_cap(0.3)
    assert actuator.wait_synced(2.0)
    server.thawed.clear()  # frozen from now on
    started = time.monotonic()
    done = actuator.shutdown(0.5)
    assert time.monotonic() - started < 2.0
    assert not done and actuator.restore_outcome(done).startswith('NOT restored (')
    server.thawed.set()


def test_the_speed_actuator_keeps_what_it_found_before_its_first_write(make):
    kept = []
    server = FakeDwa()
    actuator = make(server, before_first_write=kept.append)
    wait_until(lambda: actuator.state()['connected'])
    assert kept == [], 'nothing written, nothing kept'
    actuator.request_cap(0.3)
    assert actuator.wait_synced(2.0)
    actuator.request_cap(0.4)
    assert actuator.wait_synced(2.0)
    assert kept == [{'max_vel_x': 0.55, 'max_vel_trans': 0.55, 'min_vel_x': 0.0, 'min_vel_trans': 0.1}]


def test_values_found_by_a_killed_node_are_restored_at_once_and_at_shutdown(make):
    server = FakeDwa(dict(max_vel_x=0.3, max_vel_trans=0.3, min_vel_x=0.0, min_vel_trans=0.1))  # its leftover
    found = {'max_vel_x': 0.55, 'max_vel_trans': 0.55, 'min_vel_x': 0.0, 'min_vel_trans': 0.1}
    actuator = make(server, found=found)
    assert actuator.wait_synced(2.0)
    assert speeds(server.config) == (0.55, 0.55, 0.0, 0.1), 'restored as soon as the server was reached'
    actuator.request_cap(0.2)
    assert actuator.wait_synced(2.0)
    done = actuator.shutdown(1.0)
    assert actuator.restore_outcome(done) == 'restored' and speeds(server.config)[:2] == (0.55, 0.55)
