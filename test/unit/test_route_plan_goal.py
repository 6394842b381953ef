"""plan_ends_at: what tells a plan to the task's goal from a make_plan query's or the last task's."""
from pecc_ros1.route import plan_ends_at


def test_a_plan_ending_within_the_tolerance_is_the_goals():
    assert plan_ends_at((10.0, 0.0), (10.0, 0.0), 1.0)
    assert plan_ends_at((9.3, 0.6), (10.0, 0.0), 1.0)  # 0.92 m off: a goal in an obstacle, within tolerance


def test_a_plan_ending_elsewhere_is_not():
    assert not plan_ends_at((20.0, 0.0), (10.0, 0.0), 1.0)
    assert not plan_ends_at((10.0, 1.01), (10.0, 0.0), 1.0)
