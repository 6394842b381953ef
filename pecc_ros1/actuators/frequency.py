"""The CPU frequency actuator of pecc_node: cpufreq, nvpmodel or none, behind one small face.

ROS-free. Writes run in a worker thread (nvpmodel is a subprocess that may take seconds), so the control
loop only posts the newest target. The settings found at start are snapshotted and written back at
shutdown (and at task end where configured), but only if this actuator wrote something.

A failed write (no permission, a read-only tree, a file that rejects the value, nvpmodel failing) is
logged once, with what to do about it, and PECC goes on with the speed cap alone; the caller retries the
failed write once per control period (retry()), so when the fault clears (the tree writable again, a
udev rule come late) frequency control is back within a period, and that is logged once too. Restoring
is still attempted at shutdown, since a write may have half-succeeded. A backend that cannot be built,
or settings that cannot be read at start, keep frequency control off for the node's life.
"""
import logging
import threading
import time
from typing import Any, Callable, Dict, Optional

from pecc_ros1.hardware.cpufreq import CpuFreq, CpuFreqError, CpuFreqPermissionError
from pecc_ros1.hardware.nvpmodel import NvpModel, NvpModelCpuFreq, NvpModelError
from pecc_ros1.actuators.worker import LatestRequestWorker

LOG = logging.getLogger(__name__)

BACKEND_ERRORS = (CpuFreqError, NvpModelError)
_SET = 'set'
_RESTORE = 'restore'


class FrequencyBackendError(Exception):
    """The configured backend cannot be built (no cpufreq tree, unreadable nvpmodel.conf ...)."""


def make_frequency_backend(kind, cpufreq_root='/sys/devices/system/cpu', cpufreq_method='userspace',
                           nvpmodel_conf='/etc/nvpmodel.conf', nvpmodel_command='nvpmodel', nvpmodel_modes=None):
    """The backend object for kind 'cpufreq' | 'nvpmodel' | 'nvpmodel_cpufreq' | 'none' (None);
    FrequencyBackendError if it fails. nvpmodel switches modes (cap, cores and other clocks: the profile
    must be swept over modes); nvpmodel_cpufreq enters MAXN once and pins with cpufreq."""
    try:
        if kind == 'cpufreq':
            return CpuFreq(cpufreq_root, method=cpufreq_method)
        if kind == 'nvpmodel':
            return NvpModel(nvpmodel_conf, command=nvpmodel_command, mode_for_f_hz=nvpmodel_modes,
                            cpufreq_root=cpufreq_root)
        if kind == 'nvpmodel_cpufreq':
            return NvpModelCpuFreq(NvpModel(nvpmodel_conf, command=nvpmodel_command, cpufreq_root=cpufreq_root),
                                   CpuFreq(cpufreq_root, method=cpufreq_method))
    except BACKEND_ERRORS as error:
        raise FrequencyBackendError('frequency backend %s: %s' % (kind, error))
    if kind == 'none':
        return None
    raise FrequencyBackendError('frequency backend %r: one of cpufreq, nvpmodel, nvpmodel_cpufreq, none' % (kind,))


def _advice(error):
    # type: (Exception) -> str
    if isinstance(error, CpuFreqPermissionError):
        return (' (writing cpufreq needs root, or a udev rule / group giving pecc_node write access to '
                'scaling_governor, scaling_setspeed, scaling_min_freq and scaling_max_freq)')
    return ''


class FrequencyActuator(object):
    def __init__(self, backend, kind, unavailable_reason=None, found=None, before_first_write=None):
        # type: (Any, str, Optional[str], Any, Optional[Callable[[Any], None]]) -> None
        """backend: a CpuFreq or NvpModel (None for kind 'none' or when it could not be built:
        unavailable_reason then says why, and the actuator reports a failure). found: the snapshot a node
        killed before its restore took at its first start (actuators.state): restored at start() and kept
        as the one to restore. before_first_write(snapshot): called once, before the first write."""
        self.backend = backend
        self.kind = kind
        self._lock = threading.Lock()
        self._snapshot = None  # type: Any  # the backend's own snapshot type
        self.disabled_reason = unavailable_reason  # type: Optional[str]  # off for good (see start())
        self.write_error = None  # type: Optional[str]  # the last write failed: retried until one works
        self._retry = None  # type: Optional[tuple]  # the request that failed, posted again by retry()
        self._failing_since_s = None  # type: Optional[float]  # monotonic
        self.faults = 0  # write faults so far, each counted once however long it lasted
        self.last_recovery = None  # type: Optional[str]  # how the last fault ended
        self.requested_f_hz = None  # type: Optional[float]
        self.applied_f_hz = None  # type: Optional[float]
        self.writes = 0
        self.restores = 0
        self.backend_status = None  # type: Optional[str]  # nvpmodel: mode, cores online, measured frequency
        self.backend_fields = {}  # type: Dict[str, Any]  # the same as status().as_dict() (~status)
        self._touched = False  # a write was attempted since the last restore
        self._found = found
        self._before_first_write = before_first_write
        self._persisted = found is not None
        self._worker = LatestRequestWorker('pecc-frequency', self._handle) if backend is not None else None
        if unavailable_reason:
            LOG.error('%s; frequency control is off, PECC uses the speed cap only', unavailable_reason)

    # ------------------------------------------------------------------ control-loop face (non-blocking)
    def start(self):
        # type: () -> None
        """Snapshot the settings to restore later; without one, nothing is ever written."""
        if self.backend is None:
            return
        if self._found is not None:
            self._snapshot, self._touched = self._found, True
            LOG.warning('frequency backend %s: restoring the settings a node that did not finish found at its '
                        'first start: %r', self.kind, self._found)
            self.request_restore()
            return
        try:
            self._snapshot = self.backend.snapshot()
        except BACKEND_ERRORS as error:
            self._disable('cannot read the current settings (needed to restore them): %s' % error)
            return
        LOG.info('frequency backend %s: %r; found %r', self.kind, self.backend, self._snapshot)
        self._refresh_status()

    @property
    def enabled(self):
        # type: () -> bool
        return self.backend is not None and self.disabled_reason is None

    @property
    def error(self):
        # type: () -> Optional[str]
        """Why frequency control is not in force now (None: it is, or the backend is none)."""
        return self.disabled_reason or self.write_error

    @property
    def failed(self):
        # type: () -> bool
        return self.error is not None

    def request(self, f_hz):
        # type: (float) -> None
        worker = self._worker
        if worker is None or not self.enabled:
            return
        with self._lock:  # a retry() never posts an older target after this one
            self.requested_f_hz = float(f_hz)
            self._retry = None
            worker.post((_SET, float(f_hz)))

    def request_restore(self):
        # type: () -> None
        if self._worker is not None and self._snapshot is not None:
            with self._lock:
                self._retry = None
                self._worker.post((_RESTORE, None))

    def retry(self):
        # type: () -> None
        """Post the write that failed again, unless the worker is still busy (the control loop calls this
        every period): frequency control comes back within a period of the fault clearing."""
        worker = self._worker
        if worker is None or not worker.wait_idle(0.0):
            return
        with self._lock:
            if self._retry is not None:
                worker.post(self._retry)

    def shutdown(self, timeout_s=5.0):
        # type: (float) -> bool
        """Restore what was found at start (if anything was written) and stop; True when done in time."""
        if self._worker is None:
            return True
        self.request_restore()
        done = self._worker.wait_idle(timeout_s)
        self._worker.stop(0.5)
        if not done:
            LOG.error('frequency backend %s: restore did not finish within %.1f s', self.kind, timeout_s)
        return done

    def restore_outcome(self, done):
        # type: (bool) -> str
        """What shutdown() (which returned done) did, for the log: no backend, nothing changed (never
        wrote), restored, or NOT restored (and why)."""
        if self.backend is None:
            return 'not used (no frequency backend)' if self.kind == 'none' else 'not available (%s)' % (
                self.disabled_reason,)
        with self._lock:
            touched, restores = self._touched, self.restores
        if self._snapshot is None:
            return 'nothing changed (%s)' % self.disabled_reason
        if not touched:
            return 'restored' if restores else 'nothing changed'
        return 'NOT restored (%s)' % ('see the error above' if done else 'no answer in time')

    def wait_idle(self, timeout_s):
        # type: (float) -> bool
        return True if self._worker is None else self._worker.wait_idle(timeout_s)

    def state(self):
        # type: () -> Dict
        with self._lock:
            return {'backend': self.kind, 'enabled': self.enabled, 'error': self.error,
                    'requested_f_hz': self.requested_f_hz, 'applied_f_hz': self.applied_f_hz,
                    'writes': self.writes, 'restores': self.restores, 'faults': self.faults,
                    'last_recovery': self.last_recovery, 'backend_status': self.backend_status,
                    'backend_fields': dict(self.backend_fields)}

    # ------------------------------------------------------------------ worker
    def _handle(self, request):
        kind, f_hz = request
        if kind == _SET:
            self._set(f_hz)
        else:
            self._restore()

    def _set(self, f_hz):
        # type: (float) -> None
        if not self.enabled:
            return
        self._persist_before_first_write()
        self._touched = True
        try:
            applied_f_hz = self.backend.set_frequency(f_hz)
        except BACKEND_ERRORS as error:
            self._fail('cannot set %.4g GHz: %s%s' % (f_hz / 1e9, error, _advice(error)), (_SET, f_hz))
            return
        with self._lock:
            self.applied_f_hz = applied_f_hz
            self.writes += 1
        LOG.info('CPU frequency %.4g GHz applied (%s, asked %.4g GHz)', applied_f_hz / 1e9, self.kind, f_hz / 1e9)
        self._recovered('frequency control resumed, %.4g GHz applied' % (applied_f_hz / 1e9))
        self._refresh_status()

    def refresh_status(self):
        # type: () -> None
        """Re-read what the backend runs (cpufreq: a few sysfs reads), for a caller outside the control loop."""
        self._refresh_status()

    def _refresh_status(self):
        # type: () -> None
        """What the backend runs now (nvpmodel: mode; cores online, measured scaling_cur_freq), read in the
        worker or at start, never in the control loop; a backend without status() has none."""
        status = getattr(self.backend, 'status', None)
        if status is None:
            return
        try:
            found = status()
            text, fields = found.describe(), found.as_dict()
        except BACKEND_ERRORS as error:
            text, fields = 'unknown: %s' % error, {}
        with self._lock:
            self.backend_status, self.backend_fields = text, fields

    def _restore(self):
        # type: () -> None
        if not self._touched or self._snapshot is None:
            return
        try:
            self.backend.restore(self._snapshot)
        except BACKEND_ERRORS as error:
            self._fail('cannot restore the settings found at start: %s' % error, (_RESTORE, None))
            return
        self._touched = False
        with self._lock:
            self.applied_f_hz = None
            self.restores += 1
        LOG.info('CPU frequency settings found at start restored (%s)', self.kind)
        self._recovered('the settings found at start restored')
        self._refresh_status()

    def _persist_before_first_write(self):
        # type: () -> None
        if self._persisted or self._before_first_write is None:
            return
        self._persisted = True
        try:
            self._before_first_write(self._snapshot)
        except Exception as error:  # the frequency is still set: a kill would lose the settings found
            LOG.error('frequency backend %s: the settings found could not be kept on disk (%s); a kill before '
                      'the restore would lose them', self.kind, error)

    def _fail(self, reason, request):
        # type: (str, tuple) -> None
        """A write failed: keep it for retry(); the first failure of a fault is logged, its repeats not."""
        with self._lock:
            first = self.write_error is None
            self.write_error = 'frequency backend %s: %s' % (self.kind, reason)
            # A newer request posted meanwhile runs next, and its outcome replaces this one.
            self._retry = request
            if first:
                self._failing_since_s = time.monotonic()
                self.faults += 1
        if first and request[0] == _SET:
            LOG.error('%s; frequency control is off until a write succeeds (tried again every control period), '
                      'PECC uses the speed cap only', self.write_error)
        elif first:
            LOG.error('%s; tried again every control period while the node runs', self.write_error)

    def _recovered(self, what):
        # type: (str) -> None
        """A write succeeded: a fault in progress is over (logged once, kept for /diagnostics)."""
        with self._lock:
            error, self.write_error, self._retry = self.write_error, None, None
            if error is None:
                return
            lasted_s = time.monotonic() - (self._failing_since_s or time.monotonic())
            self.last_recovery = 'recovered after %.1f s of speed-only control (%s)' % (lasted_s, error)
        LOG.info('frequency backend %s: writes work again, %s; %s', self.kind, what, self.last_recovery)

    def _disable(self, reason):
        # type: (str) -> None
        with self._lock:
            if self.disabled_reason is not None:
                return
            self.disabled_reason = 'frequency backend %s: %s' % (self.kind, reason)
        LOG.error('%s; frequency control is off from now on, PECC uses the speed cap only', self.disabled_reason)
