"""Tasks from move_base's action topics (ROS-free GoalTracker)."""
from pecc_ros1.goal_tracker import (ABORTED, ACTIVE, END, LOST, PENDING, PREEMPTED, PREEMPTING, RECALLED,
                                        REJECTED, START, SUCCEEDED, GoalTracker, TaskEvent)


def start(goal_id):
    return TaskEvent(START, goal_id)


def end(goal_id, outcome):
    return TaskEvent(END, goal_id, outcome)


def test_a_task_starts_when_active_and_ends_at_its_result():
    tracker = GoalTracker()
    assert tracker.on_status([('g1', 1.0, PENDING)]) == []
    assert tracker.on_status([('g1', 1.0, ACTIVE)]) == [start('g1')]
    assert tracker.on_status([('g1', 1.0, ACTIVE)]) == []  # the status array repeats at 5 Hz
    assert tracker.on_status([('g1', 1.0, PREEMPTING)]) == []  # cancel asked: still driving
    assert tracker.on_result('g1', SUCCEEDED) == [end('g1', 'succeeded')]
    assert tracker.active_goal_id is None


def test_every_outcome():
    for code, outcome in ((SUCCEEDED, 'succeeded'), (ABORTED, 'aborted'), (PREEMPTED, 'preempted'),
                          (RECALLED, 'cancelled'), (REJECTED, 'rejected'), (LOST, 'lost')):
        tracker = GoalTracker()
        tracker.on_status([('g', 1.0, ACTIVE)])
        assert tracker.on_result('g', code) == [end('g', outcome)]


def test_a_missed_result_is_caught_by_the_status_array():
    tracker = GoalTracker()
    tracker.on_status([('g1', 1.0, ACTIVE)])
    assert tracker.on_status([('g1', 1.0, ABORTED)]) == [end('g1', 'aborted')]
    assert tracker.on_result('g1', ABORTED) == []


def test_a_finished_goal_never_starts_again_even_from_a_late_status():
    tracker = GoalTracker()
    tracker.on_status([('g1', 1.0, ACTIVE)])
    tracker.on_result('g1', SUCCEEDED)
    assert tracker.on_status([('g1', 1.0, ACTIVE)]) == []  # sent before the result, delivered after it
    assert tracker.active_goal_id is None


def test_a_newer_goal_preempts_the_task_in_progress_in_either_order():
    tracker = GoalTracker()
    tracker.on_status([('g1', 1.0, ACTIVE)])
    assert tracker.on_status([('g1', 1.0, ACTIVE), ('g2', 2.0, ACTIVE)]) == [end('g1', 'preempted'), start('g2')]
    assert tracker.on_result('g1', PREEMPTED) == []
    assert tracker.on_status([('g1', 1.0, ACTIVE)]) == [], 'g1 has ended'
    assert tracker.active_goal_id == 'g2'
    # An older goal still listed as running, not yet known as finished: a stale message, ignored.
    assert tracker.on_status([('g0', 0.5, ACTIVE), ('g2', 2.0, ACTIVE)]) == []
    assert tracker.active_goal_id == 'g2'


def test_rejected_or_recalled_goals_that_never_ran_make_no_task():
    tracker = GoalTracker()
    assert tracker.on_result('g1', REJECTED) == []
    assert tracker.on_status([('g2', 1.0, RECALLED)]) == []
    assert tracker.on_status([('g1', 1.0, ACTIVE), ('g2', 1.0, ACTIVE)]) == []


def test_finished_goals_are_forgotten_beyond_the_limit():
    tracker = GoalTracker(remember_finished=2)
    for goal_id in ('a', 'b', 'c'):
        tracker.on_result(goal_id, SUCCEEDED)
    assert not tracker.is_finished('a') and tracker.is_finished('b') and tracker.is_finished('c')


def test_empty_goal_ids_are_ignored():
    tracker = GoalTracker()
    assert tracker.on_status([('', 1.0, ACTIVE)]) == []
    assert tracker.on_result('', SUCCEEDED) == []


def test_the_server_gone_ends_the_task_as_lost_for_good():
    tracker = GoalTracker()
    assert tracker.on_server_gone() == [], 'no task, nothing to end'
    tracker.on_status([('g1', 1.0, ACTIVE)])
    assert tracker.on_server_gone() == [end('g1', 'lost')]
    assert tracker.active_goal_id is None
    assert tracker.on_status([('g1', 1.0, ACTIVE)]) == [], 'a late status of the lost goal does not restart it'
