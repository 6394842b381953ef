"""ina_publisher's reads, each with a deadline: one sensor file that blocks never stops the other rails.

A sysfs read can block (a FIFO in place of a rail file, a hung driver), and an I2C read can hang with
its bus. So every rail of a plain sysfs reader, and every other device reader as a whole, is read in a
thread of its own; each cycle the publisher triggers them all and waits READ_TIMEOUT_S at most. A unit
still busy past that is stuck: its rails are errors of the cycle (so ~total pauses, as for any bad
read), it is not waited on again until it answers, and the log says which rail and since when. Readings
outside what the sensors can measure (below 0 W, above ~max_rail_w) are dropped and counted.
"""
import math
import threading
import time
from typing import Callable, Dict, List, Optional, Tuple

import rospy

from pecc_ros1.hardware.ina import InaReadError, SysfsRailReader

READ_TIMEOUT_S = 0.1
LOG_THROTTLE_S = 5.0


class _Unit(object):
    """One rail (or one device's rails) read by a thread of its own, on request."""

    def __init__(self, names, read):
        # type: (List[str], Callable[[], Tuple[Dict[str, float], List[Exception]]]) -> None
        self.names = names
        self._read = read
        self._cv = threading.Condition()
        self._wanted = 0
        self._done = 0
        self._result = ({}, [])  # type: Tuple[Dict[str, float], List[Exception]]
        self.busy_since_s = None  # type: Optional[float]
        self.stuck = False
        self._stopping = False
        thread = threading.Thread(target=self._run, name='ina-%s' % '-'.join(names)[:40])
        thread.daemon = True
        thread.start()

    def trigger(self, generation):
        # type: (int) -> bool
        """Ask for a read; False when the last one has not returned yet (nothing asked)."""
        with self._cv:
            if self.busy_since_s is not None:
                return False
            self._wanted = generation
            self.busy_since_s = time.monotonic()
            self._cv.notify_all()
            return True

    def result(self, generation, deadline_s):
        # type: (int, float) -> Optional[Tuple[Dict[str, float], List[Exception]]]
        """This generation's (values, errors), waited on until deadline_s (monotonic); None: no answer."""
        with self._cv:
            self._cv.wait_for(lambda: self._done >= generation, max(0.0, deadline_s - time.monotonic()))
            return self._result if self._done >= generation else None

    def stop(self):
        with self._cv:
            self._stopping = True
            self._cv.notify_all()

    def _run(self):
        while True:
            with self._cv:
                self._cv.wait_for(lambda: self._wanted > self._done or self._stopping)
                if self._stopping:
                    return
                generation = self._wanted
            try:
                result = self._read()
            except Exception as error:  # whatever the reader raises is this cycle's error
                result = ({}, [error])
            with self._cv:
                self._result, self._done, self.busy_since_s = result, generation, None
                self._cv.notify_all()


def _rail_read(rail):
    def read():
        try:
            return {rail.name: rail.read_w()}, []
        except InaReadError as error:
            return {}, [error]
    return read


def _units(reader):
    # type: (object) -> List[_Unit]
    """A plain sysfs reader's rails one by one; any other reader (I2C, regeneration rails) as a whole."""
    readers = getattr(reader, 'readers', [reader])
    units = []  # type: List[_Unit]
    for device in readers:
        if type(device).read_each is SysfsRailReader.read_each:
            units.extend(_Unit([rail.name], _rail_read(rail)) for rail in device.rails)
        else:
            units.append(_Unit(device.rail_names(), device.read_each))
    return units


class DeadlineSampler(object):
    """The reader's rail_names() and read_each(), every read bounded by timeout_s; readings outside
    [0, max_rail_w] W dropped and counted (out_of_range)."""

    def __init__(self, reader, timeout_s=READ_TIMEOUT_S, max_rail_w=1000.0):
        self.reader = reader
        self.timeout_s = float(timeout_s)
        self.max_rail_w = float(max_rail_w)
        self._units = _units(reader)
        self._generation = 0
        self.out_of_range = 0
        self.stuck_reads = 0

    def rail_names(self):
        # type: () -> List[str]
        return self.reader.rail_names()

    def read_each(self):
        # type: () -> Tuple[Dict[str, float], List[Exception]]
        self._generation += 1
        generation = self._generation
        asked = [unit for unit in self._units if unit.trigger(generation)]
        deadline_s = time.monotonic() + self.timeout_s
        values = {}  # type: Dict[str, float]
        errors = []  # type: List[Exception]
        for unit in self._units:
            result = unit.result(generation, deadline_s) if unit in asked else None
            if result is None:
                errors.append(self._stuck(unit))
                continue
            if unit.stuck:
                unit.stuck = False
                rospy.loginfo('%s: rail(s) %s answer again' % (rospy.get_name(), ', '.join(unit.names)))
            unit_values, unit_errors = result
            errors.extend(unit_errors)
            for name, power_w in unit_values.items():
                if math.isfinite(power_w) and 0.0 <= power_w <= self.max_rail_w:
                    values[name] = power_w
                else:
                    self.out_of_range += 1
                    errors.append(InaReadError('%s: %r W is outside what the sensor can measure (0 to %g W), '
                                               'dropped (%d so far)' % (name, power_w, self.max_rail_w,
                                                                        self.out_of_range)))
        return values, errors

    def _stuck(self, unit):
        # type: (_Unit) -> Exception
        self.stuck_reads += 1
        busy_s = time.monotonic() - (unit.busy_since_s or time.monotonic())
        if not unit.stuck:
            unit.stuck = True
            rospy.logwarn('%s: rail(s) %s stuck: a read has not returned for %.2f s (a sensor file that blocks?); '
                          'the other rails go on' % (rospy.get_name(), ', '.join(unit.names), busy_s))
        return InaReadError('%s: a read has not returned for %.1f s' % (', '.join(unit.names), busy_s))

    def close(self, timeout_s=1.0):
        # type: (float) -> None
        """Stop the reading threads (a stuck one is left behind) and close the reader within timeout_s."""
        for unit in self._units:
            unit.stop()
        closer = threading.Thread(target=self.reader.close, name='ina-close')
        closer.daemon = True
        closer.start()
        closer.join(timeout_s)
