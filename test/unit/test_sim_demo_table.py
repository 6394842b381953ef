"""The demo client's ROS-free part: controllers, ledger lookup, the run rows and the side-by-side table."""
import json
import math

import pytest

from pecc_ros1.ros.sim.demo_client import make_run, parse_controllers, read_ledger_record, summary_table


def _ledger_line(task_id, energy_j, duration_s, pairs):
    return json.dumps({'task_id': task_id, 'energy_j': energy_j, 'duration_s': duration_s, 'budget_j': 3000.0,
                       'decisions': [{'f_hz': f, 's_max_mps': s} for f, s in pairs]})


def test_controllers_from_a_string_or_a_list():
    assert parse_controllers('ee pecc_cal') == ['ee', 'pecc_cal']
    assert parse_controllers('ee, pecc0,pecc_cal') == ['ee', 'pecc0', 'pecc_cal']
    assert parse_controllers(['ee', ' pecc0 ']) == ['ee', 'pecc0']
    with pytest.raises(ValueError):
        parse_controllers('  ')


def test_the_ledger_record_of_a_task_skips_broken_lines(tmp_path):
    path = tmp_path / 'ledger.jsonl'
    lines = [_ledger_line('a', 1.0, 1.0, []), '{"task_id": "b", broken', _ledger_line('b', 2.0, 2.0, []),
             _ledger_line('a', 3.0, 3.0, [])]
    path.write_text('\n'.join(lines) + '\n')
    assert read_ledger_record(str(path), 'a')['energy_j'] == 3.0   # the last line of a repeated task
    assert read_ledger_record(str(path), 'b')['energy_j'] == 2.0
    assert read_ledger_record(str(path), 'c') is None
    assert read_ledger_record(str(tmp_path / 'missing.jsonl'), 'a') is None


def test_the_table_puts_ee_and_pecc_side_by_side_with_rtt_and_ebu_on_one_budget():
    ee = make_run('ee', 'g1', 'succeeded', json.loads(_ledger_line('g1', 2200.0, 80.0, [(1.19e9, 0.96)])),
                  {'true_energy_j': 2199.0, 'distance_m': 71.0, 'plan_version': 2}, [0.5, 0.52], [0.4, 0.55])
    pecc = make_run('pecc_cal', 'g2', 'succeeded',
                    json.loads(_ledger_line('g2', 2500.0, 64.0, [(1.19e9, 0.96), (1.96e9, 1.08)])),
                    {'true_energy_j': 2490.0}, [], [])
    assert pecc['pairs'] == [(1.19e9, 0.96), (1.96e9, 1.08)]
    assert math.isnan(pecc['latency_mean_s']) and ee['observed_rd_max_m'] == 0.55
    lines = summary_table([ee, pecc], budget_j=2530.0)
    assert len(lines) == 4 and lines[0].startswith('controller')
    ee_cells, pecc_cells = lines[2].split(), lines[3].split()
    assert ee_cells[:8] == ['ee', 'succeeded', '80.0', '1.000', '2200.0', '2199.0', '2530.0', '0.870']
    assert pecc_cells[:9] == ['pecc_cal', 'succeeded', '64.0', '1.250', '2500.0', '2490.0', '2530.0', '0.988', '2']
    assert '1.19/0.96 1.96/1.08' in lines[3]


def test_a_run_without_records_shows_dashes():
    run = make_run('pecc0', 'g', 'aborted', None, None, [], [])
    line = summary_table([run], budget_j=1000.0)[2]
    assert line.split()[:4] == ['pecc0', 'aborted', '-', '-']


class FakeMaster(object):
    """rosgraph.Master's getTopicTypes and getSystemState, for the topics a node subscribes to."""

    def getTopicTypes(self):
        return [['/move_base/status', 'actionlib_msgs/GoalStatusArray'],
                ['/move_base/result', 'move_base_msgs/MoveBaseActionResult'],
                ['/move_base/feedback', 'move_base_msgs/MoveBaseActionFeedback'],
                ['/ina_publisher/cpu', 'std_msgs/Float64'], ['/other/status', 'actionlib_msgs/GoalStatusArray']]

    def getSystemState(self):
        subscribers = [['/move_base/status', ['/pecc', '/rviz']], ['/move_base/result', ['/pecc']],
                       ['/move_base/feedback', ['/pecc']], ['/ina_publisher/cpu', ['/pecc']],
                       ['/other/status', ['/someone']]]
        return [[], subscribers, []]


def test_the_action_topics_waited_for_are_the_nodes_status_and_result():
    # A goal accepted before move_base's status publisher has connected pecc_node starts its task late.
    from pecc_ros1.ros.sim.demo_client import _action_topics
    assert _action_topics(FakeMaster(), '/pecc') == ['/move_base/status', '/move_base/result']
    assert _action_topics(FakeMaster(), '/nobody') == []
