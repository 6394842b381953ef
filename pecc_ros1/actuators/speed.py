"""The speed actuator of pecc_node: the DWA speed cap through dynamic_reconfigure.

DWA caps a differential-drive robot at min(max_vel_x, max_vel_trans), so both are set to the cap, and
min_vel_x / min_vel_trans are kept at min(their value found at start, cap) (DWA rejects samples slower
than min_vel_trans: a min above the cap would leave no valid trajectory).

All talking to the server happens in a worker thread, every wait bounded: dynamic_reconfigure's Client
waits for the server without a timeout unless given one, and waits for the parameter descriptions
without any; and a server that accepts a call and never answers (a frozen move_base) would hold a
set_parameters call for ever. So each connection and each write runs in a thread of its own and is
waited on for connect_timeout_s (pecc_node's ~speed_timeout_s) at most; a late call is abandoned (its
result ignored, the link dropped and made anew). The control loop only posts the newest target
(request_cap / request_restore) and never blocks. The worker
- connects with a timeout and retries with exponential back-off while the server is absent;
- writes only the parameters whose value differs from the server's (so only on a change);
- probes the server between writes and reconnects when it is gone, re-applying the target to the
  new server (a restarted move_base starts from whatever its parameters hold);
- warns when the cap is changed behind its back (move_slow_and_clear, a person with rqt): it does not
  fight back; the other values stay until its next write (pecc_node requests one with each decision
  its policy returns, i.e. a change of pair, a new task, budget or mode, not a re-decision of the same
  pair; when the RD guard's limit changes; at a restore; and when the server reconnects);
- remembers the values found at the first connection and writes them back on request_restore /
  shutdown, if it ever wrote anything;
- applies an outside speed limit (set_limit: the RD guard's cap) at once on top of the target: the
  server holds min(target cap, limit), or, with no cap of its own in force, min(the cap found at start,
  limit); when the limit goes, the target alone again.

ROS-free: the server link is given (client_factory), so the logic is unit-tested without ROS; pecc_node
gives it pecc_ros1.ros.robot.dwa_client.DynamicReconfigureSpeedClient.
"""
import logging
import math
import threading
import time
from typing import Any, Callable, Dict, Optional, Tuple

LOG = logging.getLogger(__name__)

CAP_KEYS = ('max_vel_x', 'max_vel_trans')
MIN_KEYS = ('min_vel_x', 'min_vel_trans')
SPEED_KEYS = CAP_KEYS + MIN_KEYS
TOLERANCE_MPS = 1e-6

_CAP = 'cap'
_RESTORE = 'restore'


class SpeedServerUnavailable(Exception):
    """The dynamic_reconfigure server cannot be reached, or a call to it failed."""


def speed_values(config):
    # type: (Optional[Dict]) -> Dict[str, float]
    """The speed parameters of a server config (those it has, as floats)."""
    values = {}  # type: Dict[str, float]
    for key in SPEED_KEYS:
        value = (config or {}).get(key)
        if isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value):
            values[key] = float(value)
    return values


def cap_values(cap_mps, originals):
    # type: (float, Dict[str, float]) -> Dict[str, float]
    """What the server should hold for a cap: both maxima = cap, minima = min(found at start, cap)."""
    wanted = {key: cap_mps for key in CAP_KEYS if key in originals}
    wanted.update({key: min(originals[key], cap_mps) for key in MIN_KEYS if key in originals})
    return wanted


class SpeedActuator(object):
    def __init__(self, server_name, client_factory, connect_timeout_s=2.0, retry_min_s=0.5,
                 retry_max_s=10.0, health_period_s=2.0, found=None, before_first_write=None):
        # type: (str, Callable, float, float, float, float, Optional[Dict[str, float]], Optional[Callable]) -> None
        """client_factory(server_name, timeout_s, config_callback) -> a link with configuration(),
        update(changes), alive(timeout_s) and close(); it raises SpeedServerUnavailable.
        found: the values a node killed before its restore found at its first start (actuators.state): they
        are the ones to restore, and they are written back as soon as the server is reached.
        before_first_write(values found): called once, before the first write (to persist them)."""
        self.server_name = server_name
        self._factory = client_factory
        self.connect_timeout_s = float(connect_timeout_s)
        self.retry_min_s = float(retry_min_s)
        self.retry_max_s = float(retry_max_s)
        self.health_period_s = float(health_period_s)
        self._cv = threading.Condition()
        # Everything below is shared with the worker and the config callback: read/write under _cv.
        self._target = None  # type: Optional[Tuple[str, Optional[float]]]
        self._synced = True
        self._generation = 0  # bumped by every request: a write is 'synced' only if none came meanwhile
        self._kick = False
        self._stopping = False
        self._writing = False
        # A DynamicReconfigureSpeedClient (pecc_ros1.ros.robot.dwa_client) or a test's fake: update, alive, close.
        self._client = None  # type: Any
        self._server = {}  # type: Dict[str, float]  # the server's speed values, as last seen
        self._expected = None  # type: Optional[Dict[str, float]]  # the maxima this actuator set
        self._override_seen = None  # type: Optional[Tuple]
        self._ever_wrote = False
        self._raise_warned = False
        self.originals = None  # type: Optional[Dict[str, float]]
        self.connected = False
        self.error = None  # type: Optional[str]
        self.requested_cap_mps = None  # type: Optional[float]
        self.limit_mps = None  # type: Optional[float]  # the outside limit (RD guard); None: none
        self.applied_cap_mps = None  # type: Optional[float]
        self.writes = 0
        self.abandoned_calls = 0
        self._failing_since_s = None  # type: Optional[float]  # monotonic: since when DWA does not answer
        self.overrides = 0
        self.last_override = None  # type: Optional[Dict[str, float]]
        self._before_first_write = before_first_write
        self._persisted = found is not None
        if found is not None:
            self.originals = dict(found)
            self._ever_wrote = True  # the server holds what the killed node left: restore at once
            self._target = (_RESTORE, None)
            self._synced = False
        self._thread = threading.Thread(target=self._run, name='pecc-speed')
        self._thread.daemon = True

    # ------------------------------------------------------------------ control-loop face (non-blocking)
    def start(self):
        # type: () -> None
        self._thread.start()

    def request_cap(self, cap_mps):
        # type: (float) -> None
        with self._cv:
            self._target = (_CAP, float(cap_mps))
            self.requested_cap_mps = float(cap_mps)
            self._request_locked()

    def request_restore(self):
        # type: () -> None
        """Put back the values found at start (still under the limit, if one is set); nothing to do if
        this actuator never wrote and no limit is set."""
        with self._cv:
            self.requested_cap_mps = None
            self._target = (_RESTORE, None) if self._ever_wrote else None
            if self._target is None and self.limit_mps is None:
                self._synced = True
                return
            self._request_locked()

    def set_limit(self, limit_mps):
        # type: (Optional[float]) -> None
        """An outside speed limit [m/s] applied at once on top of the target (None: no limit)."""
        new_limit = None if limit_mps is None else float(limit_mps)
        with self._cv:
            if new_limit == self.limit_mps:
                return
            self.limit_mps = new_limit
            if self._target is None and self._ever_wrote:
                self._target = (_RESTORE, None)  # the limit was written: the server must get its values back
            if self._target is None and new_limit is None:
                self._synced = True
                return
            self._request_locked()

    def _request_locked(self):
        self._generation += 1
        self._synced = False
        self._kick = True
        self._cv.notify_all()

    def _pending_locked(self):
        # type: () -> bool
        """Something must be (re)written to a newly connected server."""
        return self._target is not None or self.limit_mps is not None

    @property
    def failing(self):
        # type: () -> bool
        """A cap is asked for and cannot be applied (server unreachable or the write failed)."""
        with self._cv:
            return self.error is not None and not self._synced and self._pending_locked()

    def wait_synced(self, timeout_s):
        # type: (float) -> bool
        with self._cv:
            return self._cv.wait_for(lambda: self._synced, timeout_s)

    def shutdown(self, timeout_s=5.0):
        # type: (float) -> bool
        """Restore the values found at start (if it wrote any) within timeout_s, then stop the worker."""
        with self._cv:
            self.limit_mps = None  # leaving: the robot gets what it had, whatever limit was in force
        self.request_restore()
        done = self.wait_synced(timeout_s) if self._thread.is_alive() else self._synced
        with self._cv:
            self._stopping = True
            self._cv.notify_all()
        if self._thread.is_alive():
            self._thread.join(min(1.0, timeout_s))
        with self._cv:
            client, self._client = self._client, None
        if client is not None:
            client.close()
        if not done:
            LOG.error('DWA server %s: could not restore %s before shutdown (%s)', self.server_name,
                      self._format(self.originals), self.error or 'timeout')
        return done

    def restore_outcome(self, done):
        # type: (bool) -> str
        """What shutdown() (which returned done) did, for the log: restored, nothing changed (never
        wrote), never reached (and why), or NOT restored (and why)."""
        with self._cv:
            ever_wrote, found, error = self._ever_wrote, self.originals is not None, self.error
        if not ever_wrote:
            if found:
                return 'nothing changed'
            return 'never reached (%s)' % error if error else 'never reached'
        if done:
            return 'restored'
        return 'NOT restored (%s)' % (error or 'no answer in time')

    def state(self):
        # type: () -> Dict
        with self._cv:
            return {'server': self.server_name, 'connected': self.connected, 'error': self.error,
                    'synced': self._synced, 'requested_cap_mps': self.requested_cap_mps,
                    'limit_mps': self.limit_mps,
                    'applied_cap_mps': self.applied_cap_mps, 'server_values': dict(self._server),
                    'originals': dict(self.originals) if self.originals else None, 'writes': self.writes,
                    'overrides': self.overrides, 'last_override': self.last_override,
                    'overridden': self._override_seen is not None, 'abandoned_calls': self.abandoned_calls,
                    'confirmed_cap_mps': self._confirmed_cap_locked(),
                    'unanswered_s': None if self._failing_since_s is None
                    else time.monotonic() - self._failing_since_s}

    @property
    def confirmed_cap_mps(self):
        # type: () -> Optional[float]
        """The cap DWA last said it holds, min(max_vel_x, max_vel_trans) [m/s]; None before it was reached."""
        with self._cv:
            return self._confirmed_cap_locked()

    def _confirmed_cap_locked(self):
        # type: () -> Optional[float]
        caps = [self._server[key] for key in CAP_KEYS if key in self._server]
        return min(caps) if caps else None

    def _bounded(self, what, deadline_s, call, *args):
        """call(*args) in a thread of its own, waited on for deadline_s at most; a late call is abandoned
        (the thread ends whenever the server answers, if ever; its result is ignored) and raises
        SpeedServerUnavailable."""
        box = {}  # type: Dict[str, Any]
        lock = threading.Lock()

        def run():
            try:
                result = call(*args)
            except Exception as error:  # handed to the worker below
                result, box['error'] = None, error
            with lock:
                box['result'] = result
                late = box.get('abandoned', False)
            if late and hasattr(result, 'close'):
                result.close()  # a link made after its caller gave up on it
        thread = threading.Thread(target=run, name='pecc-speed-call')
        thread.daemon = True
        thread.start()
        thread.join(deadline_s)
        with lock:
            box['abandoned'] = 'result' not in box
        if box['abandoned']:
            with self._cv:
                self.abandoned_calls += 1
            raise SpeedServerUnavailable('%s: %s not answered within %.1f s (abandoned)'
                                         % (self.server_name, what, deadline_s))
        if 'error' in box:
            raise box['error']
        return box['result']

    # ------------------------------------------------------------------ worker
    def _run(self):
        delay_s = self.retry_min_s
        while not self._stop_requested():
            if self._client is None:
                if self._connect():
                    delay_s = self.retry_min_s
                else:
                    self._sleep(delay_s)
                    delay_s = min(2.0 * delay_s, self.retry_max_s)
                continue
            with self._cv:
                pending = not self._synced
            if not pending:
                if not self._sleep(self.health_period_s) and not self._client.alive(self.connect_timeout_s):
                    self._lose('%s no longer answers' % self.server_name)
                continue
            if self._apply():
                delay_s = self.retry_min_s
            else:
                self._sleep(delay_s)
                delay_s = min(2.0 * delay_s, self.retry_max_s)

    def _stop_requested(self):
        # type: () -> bool
        with self._cv:
            return self._stopping

    def _sleep(self, seconds):
        # type: (float) -> bool
        """Wait up to seconds; True when woken early by a new request or by stop."""
        with self._cv:
            woken = self._cv.wait_for(lambda: self._kick or self._stopping, seconds)
            self._kick = False
            return bool(woken)

    def _connect(self):
        # type: () -> bool
        try:
            # The factory waits for the service, the descriptions and the configuration: three waits.
            client = self._bounded('connecting', 3.0 * self.connect_timeout_s + 1.0, self._factory,
                                   self.server_name, self.connect_timeout_s, self._on_config)
        except Exception as error:  # SpeedServerUnavailable, or whatever a half-up master raises
            self._unreachable(str(error) or type(error).__name__)
            return False
        found = speed_values(client.configuration())
        if not any(key in found for key in CAP_KEYS):
            client.close()
            self._unreachable('%s has neither max_vel_x nor max_vel_trans: not a DWA-like planner' % self.server_name)
            return False
        with self._cv:
            self._client = client
            self.connected = True
            self._server = found
            first = self.originals is None
            if first:
                self.originals = dict(found)
            # After every (re)connection the target is applied again: a restarted server forgot it.
            self._synced = not self._pending_locked()
            # With a write pending, DWA has answered once it took the write (_apply): until then the
            # error stands, so state() and failing do not report a cap that is not applied as fine.
            recovered = self._synced and self.error is not None
            if self._synced:
                self.error, self._failing_since_s = None, None
        if first:
            LOG.info('DWA server %s found: %s (restored at shutdown)', self.server_name, self._format(found))
        elif recovered:
            LOG.info('DWA server %s reachable again: %s', self.server_name, self._format(found))
        return True

    def _unreachable(self, reason):
        # type: (str) -> None
        with self._cv:
            first = self.error is None
            self.error = reason
            self.connected = False
            if self._failing_since_s is None:
                self._failing_since_s = time.monotonic()
        if first:
            LOG.warning('DWA server %s unreachable (%s); retrying with back-off up to %.0f s',
                        self.server_name, reason, self.retry_max_s)
        else:
            LOG.debug('DWA server %s still unreachable: %s', self.server_name, reason)

    def _lose(self, reason):
        # type: (str) -> None
        with self._cv:
            client, self._client = self._client, None
            self._synced = not self._pending_locked()
        if client is not None:
            client.close()
        self._unreachable(reason)

    def _plan_locked(self):
        # type: () -> Optional[Tuple[str, Dict[str, float], Optional[float]]]
        """(kind, the values the server should hold, the cap in them) for the target under the limit;
        None when there is nothing to write."""
        kind, cap_mps = self._target if self._target is not None else (None, None)
        originals = self.originals
        assert originals is not None, 'a plan before the server was found'
        limit_mps = self.limit_mps
        if limit_mps is not None:
            if kind == _CAP and cap_mps is not None:
                cap_mps = min(cap_mps, limit_mps)
            elif limit_mps < self._found_cap(originals) - TOLERANCE_MPS:
                kind, cap_mps = _CAP, limit_mps  # no cap of PECC's own: the limit under what DWA had
        if kind == _CAP and cap_mps is not None:
            return kind, cap_values(cap_mps, originals), cap_mps
        if kind == _RESTORE:
            return kind, dict(originals), None
        return None

    @staticmethod
    def _found_cap(originals):
        # type: (Dict[str, float]) -> float
        return min(originals[key] for key in CAP_KEYS if key in originals)

    def _apply(self):
        # type: () -> bool
        with self._cv:
            generation = self._generation
            plan = self._plan_locked()
            if plan is None:
                self._synced = True
                self._cv.notify_all()
                return True
            kind, wanted, cap_mps = plan
            limited = cap_mps is not None and self.limit_mps is not None and cap_mps >= self.limit_mps - TOLERANCE_MPS
            current = dict(self._server)
            changes = {key: value for key, value in wanted.items()
                       if key not in current or abs(current[key] - value) > TOLERANCE_MPS}
            self._writing = bool(changes)
            client = self._client
        result = current
        if changes:
            self._persist_before_first_write()
            with self._cv:
                self._ever_wrote = True  # even a call abandoned may land: restore at shutdown
            try:
                result = speed_values(self._bounded('set_parameters %s' % self._format(changes),
                                                    self.connect_timeout_s, client.update, changes))
            except SpeedServerUnavailable as error:
                with self._cv:
                    self._writing = False
                self._lose(str(error))
                return False
        with self._cv:
            self._writing = False
            recovered, self.error, self._failing_since_s = self.error, None, None
            self._server.update(result)
            if changes:
                self.writes += 1
                self._ever_wrote = True
            self._expected = None if kind == _RESTORE else {k: result[k] for k in CAP_KEYS if k in result}
            self._override_seen = None
            caps = [result[key] for key in CAP_KEYS if key in result]
            self.applied_cap_mps = min(caps) if caps and kind == _CAP else None
            if self._generation == generation:
                self._synced = True
            self._cv.notify_all()
        if recovered:
            LOG.info('DWA server %s answering again (%s before)', self.server_name, recovered)
        if changes:
            self._report_write(kind, cap_mps, changes, result, limited)
        return True

    def _persist_before_first_write(self):
        # type: () -> None
        if self._persisted or self._before_first_write is None:
            return
        self._persisted = True
        try:
            self._before_first_write(dict(self.originals or {}))
        except Exception as error:  # the cap is still written: PECC works, a kill would lose the values found
            LOG.error('DWA server %s: the values found (%s) could not be kept on disk (%s); a kill before the '
                      'restore would lose them', self.server_name, self._format(self.originals), error)

    def _report_write(self, kind, cap_mps, changes, result, limited):
        found = [self.originals[key] for key in CAP_KEYS if key in (self.originals or {})]
        if kind == _CAP and found and cap_mps > min(found) + TOLERANCE_MPS and not self._raise_warned:
            self._raise_warned = True
            LOG.warning('DWA speed cap %.3f m/s is above the %.3f m/s DWA was configured with: the profile '
                        'allows it; check that the robot is safe at that speed, or set pecc_node\'s '
                        '~s_max_ceiling_mps to its safe top speed', cap_mps, min(found))
        clamped = {key: result[key] for key in changes
                   if key in result and abs(result[key] - changes[key]) > TOLERANCE_MPS}
        if kind == _RESTORE:
            LOG.info('DWA server %s: values found at start restored: %s', self.server_name, self._format(changes))
        else:
            LOG.info('DWA speed cap %.3f m/s%s set on %s: %s', cap_mps, ' (the outside limit)' if limited else '',
                     self.server_name, self._format(changes))
        if clamped:
            LOG.warning('DWA server %s clamped %s (asked %s)', self.server_name, self._format(clamped),
                        self._format({key: changes[key] for key in clamped}))

    def _on_config(self, config):
        # type: (Optional[Dict]) -> None
        """parameter_updates: track the server's values and notice changes made by someone else."""
        values = speed_values(config)
        if not values:
            return
        with self._cv:
            self._server.update(values)
            if self._writing or not self._expected:
                return
            seen = tuple((key, values.get(key)) for key in sorted(self._expected))
            if all(value is None or abs(value - self._expected[key]) <= TOLERANCE_MPS for key, value in seen):
                self._override_seen = None
                return
            if seen == self._override_seen:
                return
            self._override_seen = seen
            self.overrides += 1
            self.last_override = {key: value for key, value in seen if value is not None}
            now, expected = dict(self.last_override), dict(self._expected)
        LOG.warning('DWA speed cap changed behind PECC\'s back on %s: now %s, PECC set %s '
                    '(move_slow_and_clear? a person?); not fought: these values stay until PECC writes the cap '
                    'again (its next change of pair, a new task, budget or mode, a change of the RD guard\'s '
                    'limit, a restore, or a DWA reconnection)',
                    self.server_name, self._format(now), self._format(expected))

    @staticmethod
    def _format(values):
        # type: (Optional[Dict[str, float]]) -> str
        if not values:
            return '{}'
        return ', '.join('%s=%.3f' % (key, values[key]) for key in SPEED_KEYS if key in values)
