"""Navigation tasks from move_base's action topics: which goal is being driven, and how it ended.

ROS-free: the node passes (goal id, goal stamp, status code) tuples from /move_base/status
(actionlib_msgs/GoalStatusArray) and /move_base/result; this class turns them into task events.

Rules:
- A task starts when its goal is ACTIVE (move_base accepted it) or PREEMPTING (accepted, cancel asked).
- It ends at its result: SUCCEEDED -> succeeded, ABORTED -> aborted, PREEMPTED -> preempted,
  RECALLED -> cancelled, REJECTED -> rejected, LOST -> lost. A terminal status in the status array ends it
  too, in case the result message was missed.
- A newer goal that becomes ACTIVE while another task runs (move_base preempts the old goal for it) ends
  the old task as preempted before the new one starts, whatever order the topics deliver in.
- A goal that has ended never starts again: status arrays keep listing finished goals for a while, and a
  status message sent before the result may be delivered after it.
- The action server gone (on_server_gone: its status silent, its publisher gone) ends the task as lost.
"""
import collections
from typing import Deque, Iterable, List, Optional, Set, Tuple

# actionlib_msgs/GoalStatus codes (kept here so this module needs no message import).
PENDING, ACTIVE, PREEMPTED, SUCCEEDED, ABORTED, REJECTED, PREEMPTING, RECALLING, RECALLED, LOST = range(10)

RUNNING = (ACTIVE, PREEMPTING)
OUTCOME_BY_STATUS = {
    SUCCEEDED: 'succeeded',
    ABORTED: 'aborted',
    PREEMPTED: 'preempted',
    RECALLED: 'cancelled',
    REJECTED: 'rejected',
    LOST: 'lost',
}
STATUS_NAMES = ('PENDING', 'ACTIVE', 'PREEMPTED', 'SUCCEEDED', 'ABORTED', 'REJECTED', 'PREEMPTING',
                'RECALLING', 'RECALLED', 'LOST')

START = 'start'
END = 'end'


class TaskEvent(object):
    """kind START (outcome None; stamp_s: the goal's stamp) or END (outcome one of OUTCOME_BY_STATUS's)."""

    __slots__ = ('kind', 'goal_id', 'outcome', 'stamp_s')

    def __init__(self, kind, goal_id, outcome=None, stamp_s=None):
        # type: (str, str, Optional[str], Optional[float]) -> None
        self.kind = kind
        self.goal_id = goal_id
        self.outcome = outcome
        self.stamp_s = stamp_s

    def __eq__(self, other):
        return isinstance(other, TaskEvent) and (self.kind, self.goal_id, self.outcome) == (
            other.kind, other.goal_id, other.outcome)

    def __repr__(self):
        return 'TaskEvent(%r, %r, %r)' % (self.kind, self.goal_id, self.outcome)


class GoalTracker(object):
    def __init__(self, remember_finished=256):
        # type: (int) -> None
        self.active_goal_id = None  # type: Optional[str]
        self._active_stamp_s = None  # type: Optional[float]
        self._finished = set()  # type: Set[str]
        self._finished_order = collections.deque()  # type: Deque[str]
        self._remember = int(remember_finished)

    def is_finished(self, goal_id):
        # type: (str) -> bool
        return goal_id in self._finished

    def _mark_finished(self, goal_id):
        # type: (str) -> None
        if goal_id in self._finished:
            return
        self._finished.add(goal_id)
        self._finished_order.append(goal_id)
        while len(self._finished_order) > self._remember:
            self._finished.discard(self._finished_order.popleft())

    def _end_active(self, outcome):
        # type: (str) -> TaskEvent
        goal_id = self.active_goal_id
        assert goal_id is not None, 'no active goal to end'
        event = TaskEvent(END, goal_id, outcome)
        self._mark_finished(goal_id)
        self.active_goal_id = None
        self._active_stamp_s = None
        return event

    def on_status(self, statuses):
        # type: (Iterable[Tuple[str, float, int]]) -> List[TaskEvent]
        """One GoalStatusArray as (goal id, goal stamp [s], status code) tuples; returns the events."""
        events = []  # type: List[TaskEvent]
        running = []  # type: List[Tuple[float, str]]
        for goal_id, stamp_s, code in statuses:
            if not goal_id:
                continue
            if code in OUTCOME_BY_STATUS:
                if goal_id == self.active_goal_id:
                    events.append(self._end_active(OUTCOME_BY_STATUS[code]))
                else:
                    self._mark_finished(goal_id)
            elif code in RUNNING and goal_id not in self._finished:
                running.append((stamp_s, goal_id))
        if running:
            newest_stamp_s, newest_id = max(running)
            # An older goal still listed as running is a stale message (its result is on its way).
            if newest_id != self.active_goal_id and (
                    self._active_stamp_s is None or newest_stamp_s >= self._active_stamp_s):
                if self.active_goal_id is not None:
                    events.append(self._end_active('preempted'))
                self.active_goal_id = newest_id
                self._active_stamp_s = newest_stamp_s
                events.append(TaskEvent(START, newest_id, stamp_s=newest_stamp_s))
        return events

    def on_server_gone(self):
        # type: () -> List[TaskEvent]
        """The action server is gone (the caller tells: status silent past a timeout, no publisher left):
        the task in progress ends as lost."""
        if self.active_goal_id is None:
            return []
        return [self._end_active('lost')]

    def on_result(self, goal_id, code):
        # type: (str, int) -> List[TaskEvent]
        """A MoveBaseActionResult's goal id and status code."""
        if goal_id == self.active_goal_id and self.active_goal_id is not None:
            return [self._end_active(OUTCOME_BY_STATUS.get(code, 'lost'))]
        if goal_id:
            self._mark_finished(goal_id)
        return []
