"""pecc_estimate: ask pecc_node's ~estimate what a task to (X, Y) would cost, and print it.

    rosrun pecc_ros1 pecc_estimate X Y [--budget J] [--rd-des M] [--start X Y] [--frame map] [--node /pecc] [--json]

Exit status 0 with the estimate, 1 when the node answers it cannot (the message says why: move_base
busy with a goal, no path, ...), 2 for bad arguments or no ~estimate service within --timeout.
"""
import argparse
import json
import math
import sys

import rospy
from geometry_msgs.msg import PoseStamped

from pecc_ros1.srv import EstimateTask, EstimateTaskRequest


def build_parser():
    parser = argparse.ArgumentParser(prog='pecc_estimate', description='What a task to (X, Y) would cost.')
    parser.add_argument('x', type=float, help='goal x [m] in --frame')
    parser.add_argument('y', type=float, help='goal y [m] in --frame')
    parser.add_argument('--budget', type=float, default=0.0,
                        help='budget to price PECC-cal at [J] (default: the one the node would give the task)')
    parser.add_argument('--rd-des', type=float, default=0.0, help='RD_des [m] (default: the node\'s)')
    parser.add_argument('--start', type=float, nargs=2, metavar=('X', 'Y'),
                        help='start [m] (default: the robot\'s pose)')
    parser.add_argument('--frame', default='map', help='frame of the goal and start (default map)')
    parser.add_argument('--node', default='/pecc', help='pecc_node\'s name (default /pecc)')
    parser.add_argument('--timeout', type=float, default=10.0, help='seconds to wait for the service')
    parser.add_argument('--json', action='store_true', help='print the answer as one JSON object')
    return parser


def pose(x_m, y_m, frame):
    msg = PoseStamped()
    msg.header.frame_id = frame
    msg.pose.position.x, msg.pose.position.y = x_m, y_m
    msg.pose.orientation.w = 1.0
    return msg


def request_of(args):
    request = EstimateTaskRequest()
    request.goal = pose(args.x, args.y, args.frame)
    if args.start:
        request.start = pose(args.start[0], args.start[1], args.frame)
    request.rd_des_m = args.rd_des
    request.budget_j = args.budget
    return request


def as_dict(response):
    """The response's fields, NaN as null (JSON has no NaN)."""
    def plain(value):
        if isinstance(value, (list, tuple)):
            return [plain(item) for item in value]
        return None if isinstance(value, float) and not math.isfinite(value) else value
    return dict((name, plain(getattr(response, name))) for name in response.__slots__)


def text(response):
    lines = ['%s' % response.message,
             'path %.1f m (+%.1f m expected detours), model: %s' % (
                 response.plan_length_m, response.expected_extra_m, response.model),
             'EE      %.4g GHz %.2f m/s: %.1f s, %.0f J' % (response.ee_f_hz / 1e9, response.ee_s_max_mps,
                                                           response.ee_time_s, response.ee_energy_j),
             'fastest %.4g GHz %.2f m/s: %.1f s, %.0f J' % (
                 response.fastest_f_hz / 1e9, response.fastest_s_max_mps, response.fastest_time_s,
                 response.fastest_energy_j),
             'Pareto (s, J): ' + ', '.join('(%.1f, %.0f)' % point for point in zip(
                 response.pareto_time_s, response.pareto_energy_j))]
    if math.isfinite(response.budget_j):
        lines.append('budget %.0f J: PECC-cal %.1f s, EBU %.3f%s' % (
            response.budget_j, response.cal_time_s, response.cal_ebu,
            '; INSUFFICIENT, at least %.0f J' % response.least_budget_j if response.budget_insufficient else ''))
    if math.isfinite(response.battery_available_j):
        lines.append('battery: %.0f J above the reserve%s' % (
            response.battery_available_j, ' (NOT ENOUGH for this task)' if response.battery_insufficient else ''))
    if response.rd_infeasible:
        lines.append('no pair meets RD_des: the smallest-RD pair is priced')
    return '\n'.join(lines)


def main(argv=None):
    args = build_parser().parse_args(argv)
    if not all(math.isfinite(value) for value in (args.x, args.y, args.budget, args.rd_des, args.timeout)):
        sys.stderr.write('pecc_estimate: error: X, Y, --budget, --rd-des and --timeout must be finite numbers\n')
        return 2
    rospy.init_node('pecc_estimate', anonymous=True, disable_signals=True)
    name = args.node.rstrip('/') + '/estimate'
    try:
        rospy.wait_for_service(name, timeout=args.timeout)
        response = rospy.ServiceProxy(name, EstimateTask)(request_of(args))
    except (rospy.ROSException, rospy.ServiceException) as error:
        sys.stderr.write('pecc_estimate: error: %s: %s\n' % (name, error))
        return 2
    if args.json:
        sys.stdout.write(json.dumps(as_dict(response), sort_keys=True) + '\n')
    else:
        sys.stdout.write(text(response) + '\n')
    return 0 if response.success else 1
