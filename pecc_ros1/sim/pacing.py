"""Pacer: runs sim time at speedup x wall time, and degrades gracefully when the machine cannot keep up.

wait_until(sim_s) sleeps until the wall time at which sim_s is due. When the caller falls behind by more
than max_lag_s of wall time (an overloaded machine), the schedule is re-based on now instead of racing to
catch up, so the sim runs slower than asked for a while rather than in a burst; lag_events counts that.
The clock and the sleep are injectable for tests.
"""
import time
from typing import Callable, Optional


class Pacer(object):
    def __init__(self, speedup, max_lag_s=0.25, clock=time.monotonic, sleep=time.sleep):
        # type: (float, float, Callable[[], float], Callable[[float], None]) -> None
        speedup = float(speedup)
        if not speedup > 0.0:
            raise ValueError('speedup must be > 0, got %r' % speedup)
        self.speedup = speedup
        self.max_lag_s = float(max_lag_s)
        self._clock = clock
        self._sleep = sleep
        self._wall0 = None  # type: Optional[float]
        self._sim0 = 0.0
        self.lag_events = 0
        self.slept_s = 0.0

    def start(self, sim_s):
        # type: (float) -> None
        """Sim time sim_s is now."""
        self._wall0 = self._clock()
        self._sim0 = float(sim_s)

    def due_s(self, sim_s):
        # type: (float) -> float
        """The wall time (of the injected clock) at which sim_s is due; now before start."""
        if self._wall0 is None:
            return self._clock()
        return self._wall0 + (float(sim_s) - self._sim0) / self.speedup

    def wait_until(self, sim_s):
        # type: (float) -> None
        if self._wall0 is None:
            self.start(sim_s)
            return
        due = self.due_s(sim_s)
        now = self._clock()
        if due > now:
            self._sleep(due - now)
            self.slept_s += due - now
        elif now - due > self.max_lag_s:
            self.lag_events += 1
            self.start(sim_s)

