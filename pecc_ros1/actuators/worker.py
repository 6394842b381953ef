"""A worker thread that acts on the latest request only, so a slow actuator never blocks a control loop.

The control loop posts requests and returns at once; a request that was not started before a newer one
arrived is dropped (the actuator only needs to reach the newest target). ROS-free.
"""
import logging
import threading
from typing import Callable, Optional

LOG = logging.getLogger(__name__)


class LatestRequestWorker(object):
    def __init__(self, name, handler):
        # type: (str, Callable[[object], None]) -> None
        self.name = name
        self._handler = handler
        self._cv = threading.Condition()
        self._pending = None  # type: Optional[object]
        self._has_pending = False
        self._busy = False
        self._stopping = False
        self._thread = threading.Thread(target=self._run, name=name)
        self._thread.daemon = True
        self._thread.start()

    def post(self, request):
        # type: (object) -> None
        with self._cv:
            if self._stopping:
                return
            self._pending = request
            self._has_pending = True
            self._cv.notify_all()

    def wait_idle(self, timeout_s):
        # type: (float) -> bool
        """True once every posted request was handled (False after timeout_s)."""
        with self._cv:
            return self._cv.wait_for(lambda: not self._has_pending and not self._busy, timeout_s)

    def stop(self, timeout_s):
        # type: (float) -> bool
        """Finish the request in hand and any pending one, then end; True when the thread ended in time."""
        with self._cv:
            self._stopping = True
            self._cv.notify_all()
        self._thread.join(timeout_s)
        return not self._thread.is_alive()

    def _run(self):
        while True:
            with self._cv:
                self._cv.wait_for(lambda: self._has_pending or self._stopping)
                if not self._has_pending:
                    return
                request, self._pending, self._has_pending = self._pending, None, False
                self._busy = True
            try:
                self._handler(request)
            except Exception:  # a worker must survive its handler's bugs; the handler logs its own errors
                LOG.exception('%s: request %r failed', self.name, request)
            finally:
                with self._cv:
                    self._busy = False
                    self._cv.notify_all()
