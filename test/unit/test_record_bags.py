"""record_bags' acceptance of a recording (check_bag, keep_bag) on small synthetic bags (no ROS master).

The bags are written with rosbag's Python API: what sim_agr and the driver publish, reduced to what
check_bag() reads, at sim times like a recording's (rails from 2 s, the first goal at 5 s).
"""
import json
import os

import pytest
import rosbag
import rospy
from actionlib_msgs.msg import GoalID, GoalStatus, GoalStatusArray
from geometry_msgs.msg import Twist
from move_base_msgs.msg import MoveBaseActionGoal, MoveBaseActionResult
from nav_msgs.msg import Odometry, Path
from sensor_msgs.msg import LaserScan
from std_msgs.msg import Float64, String
from tf2_msgs.msg import TFMessage

from pecc_ros1.ros.tools import record_bags
from pecc_ros1.ros.tools.record_bags import RAIL_TOPICS, SCENARIOS, check_bag, keep_bag

TWO_TASKS = SCENARIOS['sim_two_tasks']  # a goal driven to its end, then one cancelled
TASKS = (('g1', 5.0, 10.0, GoalStatus.SUCCEEDED), ('g2', 11.0, 14.0, GoalStatus.PREEMPTED))


def _status(goal_id, code):
    return GoalStatusArray(status_list=[GoalStatus(goal_id=GoalID(id=goal_id), status=code)])


def _messages(skip_goal=None, cancels=('g2',), rails_from_s=2.0):
    """(topic, message, t) of a good two-task recording, but for what the arguments change."""
    out = []
    t_s = rails_from_s
    while t_s < 15.0:
        out.extend((topic, Float64(30.0), t_s) for topic in RAIL_TOPICS)
        t_s += 0.5
    out += [('/odom', Odometry(), 2.0), ('/tf', TFMessage(), 2.0), ('/scan', LaserScan(), 5.5),
            ('/cmd_vel', Twist(), 5.6)]
    for goal_id, start_s, end_s, code in TASKS:
        if goal_id != skip_goal:
            out.append(('/move_base/goal', MoveBaseActionGoal(goal_id=GoalID(id=goal_id)), start_s - 0.02))
        out += [('/move_base/status', _status(goal_id, GoalStatus.ACTIVE), start_s),
                ('/move_base/NavfnROS/plan', Path(), start_s + 0.1)]
        if goal_id in cancels:
            out.append(('/move_base/cancel', GoalID(id=goal_id), end_s - 0.02))
        result = MoveBaseActionResult()
        result.status = GoalStatus(goal_id=GoalID(id=goal_id), status=code)
        summary = {'task_id': goal_id, 'true_energy_j': 30.0 * (end_s - start_s)}
        out += [('/move_base/result', result, end_s), ('/sim_agr/last_task', String(json.dumps(summary)), end_s)]
    return out


def _write(path, messages):
    with rosbag.Bag(path, 'w') as bag:
        for topic, message, t_s in sorted(messages, key=lambda item: item[2]):
            bag.write(topic, message, rospy.Time.from_sec(t_s))
    return path


def test_a_complete_recording_is_accepted(tmp_path):
    check_bag(_write(str(tmp_path / 'good.bag'), _messages()), TWO_TASKS)


@pytest.mark.parametrize('messages, complaint', [
    (_messages(skip_goal='g1'), '/move_base/goal'),  # the first goal sent before the recorder heard it
    (_messages(cancels=()), 'cancels'),
    (_messages(cancels=('g1', 'g2')), 'cancels'),
    (_messages(rails_from_s=4.5), 'recorded only from'),  # rails from 0.5 s before the first goal
    ([m for m in _messages() if m[0] != '/sim_agr/last_task'], 'true energy'),
    ([m for m in _messages() if m[0] != '/tf'], "'/tf'"),
])
def test_a_recording_missing_what_the_rostests_need_is_refused(tmp_path, messages, complaint):
    with pytest.raises(RuntimeError, match=complaint):
        check_bag(_write(str(tmp_path / 'bad.bag'), messages), TWO_TASKS)


def test_a_task_with_another_outcome_than_the_scenario_s_is_refused(tmp_path):
    messages = _messages(cancels=())
    messages = [m for m in messages if not (m[0] == '/move_base/result' and m[1].status.goal_id.id == 'g2')]
    result = MoveBaseActionResult()
    result.status = GoalStatus(goal_id=GoalID(id='g2'), status=GoalStatus.SUCCEEDED)
    messages += [('/move_base/result', result, 14.0), ('/move_base/cancel', GoalID(id='g2'), 13.9)]
    with pytest.raises(RuntimeError, match='g2 ended with status 3'):
        check_bag(_write(str(tmp_path / 'bad.bag'), messages), TWO_TASKS)


def test_keep_bag_moves_a_good_recording_over_the_old_bag(tmp_path):
    partial = _write(str(tmp_path / 'partial.bag'), _messages())
    size = os.path.getsize(partial)
    bag_path = str(tmp_path / 'bags' / 'sim_two_tasks.bag')
    assert keep_bag(partial, bag_path, TWO_TASKS) == size
    assert os.path.getsize(bag_path) == size and not os.path.exists(partial)


@pytest.mark.parametrize('oversize', [False, True])
def test_keep_bag_leaves_the_old_bag_for_a_bad_or_oversized_recording(tmp_path, monkeypatch, oversize):
    partial = _write(str(tmp_path / 'partial.bag'), _messages() if oversize else _messages(skip_goal='g1'))
    if oversize:
        monkeypatch.setattr(record_bags, 'MAX_BAG_BYTES', os.path.getsize(partial) - 1)
    bag_path = str(tmp_path / 'sim_two_tasks.bag')
    with open(bag_path, 'wb') as stream:
        stream.write(b'the old bag')
    with pytest.raises(RuntimeError, match='above the' if oversize else '/move_base/goal'):
        keep_bag(partial, bag_path, TWO_TASKS)
    with open(bag_path, 'rb') as stream:
        assert stream.read() == b'the old bag'
    assert os.path.exists(partial)  # kept to look at
