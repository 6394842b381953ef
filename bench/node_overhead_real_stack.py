#!/usr/bin/env python3
"""pecc_node's CPU beside the real move_base: its CPU seconds as a share of move_base's own, in one run on
the same route.

    source <the navigation workspace>/devel/setup.bash && source .ws/devel/setup.bash --extend
    .venv/bin/python bench/node_overhead_real_stack.py [--route RS] [--seed 9] [--goal X,Y] [--mode pecc_cal]
        [--delta 10] [--speedup 2] [--wall-clock] [--pose-source tf|feedback|auto] [--port N] [--breakdown]

It starts launch/sim_demo.launch with move_base:=real and no demo client (sim_agr's robot, the real move_base
with NavfnROS + DWAPlannerROS, pecc_node, latency_monitor) on a master of its own, drives one goal (default:
the route's goal) through move_base's action, and reads the CPU time (user + system, psutil) that pecc_node
and move_base used from the goal to its result. Both run at once on the same task, so the ratio does not
depend on how loaded the machine is. Goal (issue 20): pecc_node at most 10 % of move_base's CPU. Printed,
not asserted. The navigation workspace must be sourced (./dev.sh nav prints its setup.bash).

Beside them, in the same run, a bare rospy node: subscribed to every topic pecc_node subscribes (as the
master lists them, with their message types; the plan and the rails as rospy.AnyMsg, as pecc_node takes
them), with
callbacks that do nothing, and two rospy timers at pecc_node's control and status rates. Its CPU is what
any rospy node with those inputs pays here, /clock's sim time included (a robot has no /clock);
pecc_node's over it is its own work. --wall-clock runs every node on wall time at speed-up 1 with no /clock
(sim_agr's ~wall_clock), as on a robot. --breakdown adds bare nodes that each leave out one group of those
inputs (BREAKDOWN), down to /clock and the timers alone.
"""
import argparse
import os
import sys
import tempfile
import time

import psutil

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from node_overhead import Children, cpu_seconds, wait_for  # noqa: E402

SHARE_TARGET = 0.10
SERIALIZED_TYPES = ('nav_msgs/Path', 'pecc_ros1/RailPowers')  # pecc_node reads these from their bytes
# --breakdown: bare nodes that each leave out one group of pecc_node's inputs (topic names containing any
# of these; '' leaves out all but /clock, which every rospy node under sim time takes).
BREAKDOWN = (('without the rails', ('/ina_publisher/',)), ('without /tf', ('/tf',)),
             ('without move_base\'s topics', ('/move_base/',)), ('/clock and timers only', ('',)))


def node_pid(master, name):
    from xmlrpc.client import ServerProxy
    _code, _message, pid = ServerProxy(master.lookupNode(name)).getPid('/bench')
    return pid


def bare_topics(topics, leave_out):
    """The topics a bare node subscribes: topics but /clock (rospy takes it under sim time) and those naming
    any of leave_out ('' names all)."""
    return [topic for topic in topics if topic != '/clock' and not any(part in topic for part in leave_out)]


def run_bare(pecc_name, name='bare_subscriber', leave_out=()):
    """The bare node (module doc): pecc_node's subscriptions and timer rates, doing nothing."""
    import rosgraph
    import roslib.message
    import rospy
    rospy.init_node(name)
    master = rosgraph.Master('/' + name)
    types = dict(master.getTopicTypes())
    topics = bare_topics(_subscriptions(master, pecc_name), leave_out)
    # pecc_node takes the plan and the rails serialized (ros.robot.plan_topic, rail_topics): so does the
    # bare node, as rospy.AnyMsg.
    message_class = {topic: rospy.AnyMsg if types[topic] in SERIALIZED_TYPES
                     else roslib.message.get_message_class(types[topic]) for topic in topics if topic in types}
    subscribers = [rospy.Subscriber(topic, message_class[topic], lambda _msg: None, queue_size=100)
                   for topic in sorted(message_class)]
    rates_hz = [rospy.get_param(pecc_name + '/control_rate_hz', 5.0),
                rospy.get_param(pecc_name + '/status_rate_hz', 2.0)]
    timers = [rospy.Timer(rospy.Duration(1.0 / rate_hz), lambda _event: None) for rate_hz in rates_hz]
    rospy.loginfo('%s: %d topics (%s), timers at %s Hz', name, len(subscribers), ', '.join(topics), rates_hz)
    rospy.spin()
    del timers
    return 0


def measure(args):
    from pecc_ros1.ros.tools.processes import free_port, master_is_up
    port = args.port or free_port()
    uri = 'http://127.0.0.1:%d' % port
    work_dir = tempfile.mkdtemp(prefix='pecc_bench_real_')
    env = dict(os.environ, ROS_MASTER_URI=uri, ROS_LOG_DIR=os.path.join(work_dir, 'log'))
    os.environ['ROS_MASTER_URI'] = uri
    children = Children(env, work_dir)
    try:
        children.start('launch', ['roslaunch', '-p', str(port), 'pecc_ros1', 'sim_demo.launch', 'move_base:=real',
                                  'demo_client:=false', 'route:=%s' % args.route, 'seed:=%d' % args.seed,
                                  'speedup:=%g' % (1.0 if args.wall_clock else args.speedup),
                                  'wall_clock:=%s' % str(args.wall_clock).lower(), 'work_dir:=%s' % work_dir,
                                  'pose_source:=%s' % args.pose_source, 'output:=log'])
        wait_for(lambda: master_is_up(uri, '/bench'), 60.0, 'the master')
        import actionlib
        import rosgraph
        import rospy
        from dynamic_reconfigure.client import Client
        from move_base_msgs.msg import MoveBaseAction, MoveBaseGoal
        from pecc_ros1.ros.sim.demo_client import wait_until_metering
        from pecc_ros1.sim.routes import get_route
        rospy.init_node('bench', disable_signals=True)
        client = actionlib.SimpleActionClient('move_base', MoveBaseAction)
        if not client.wait_for_server(rospy.Duration(120.0)):
            raise RuntimeError('move_base did not come up (is the navigation workspace sourced?)')
        rospy.wait_for_service('/pecc/set_budget', timeout=60.0)
        wait_until_metering('/pecc', 60.0)
        Client('/pecc', timeout=30.0).update_configuration({'mode': args.mode, 'delta': args.delta})
        master = rosgraph.Master('/bench', master_uri=uri)
        pecc, move_base = psutil.Process(node_pid(master, '/pecc')), psutil.Process(node_pid(master, '/move_base'))
        variants = [('bare_subscriber', ())] + ([('bare_%d' % number, leave_out) for number, (_label, leave_out)
                                                  in enumerate(BREAKDOWN)] if args.breakdown else [])
        bares = [_start_bare(children, master, name, leave_out) for name, leave_out in variants]
        goal = MoveBaseGoal()
        goal.target_pose.header.frame_id = 'map'
        goal.target_pose.header.stamp = rospy.Time.now()
        x_m, y_m = args.goal if args.goal else get_route(args.route).waypoints_xy_m[-1]
        goal.target_pose.pose.position.x, goal.target_pose.pose.position.y = float(x_m), float(y_m)
        goal.target_pose.pose.orientation.w = 1.0
        processes = [pecc, move_base] + bares
        before = [cpu_seconds(process) for process in processes], time.monotonic(), rospy.get_time()
        client.send_goal(goal)
        client.wait_for_result(rospy.Duration(1800.0))
        after = [cpu_seconds(process) for process in processes], time.monotonic(), rospy.get_time()
        used = [end - start for start, end in zip(before[0], after[0])]
        return {'state': client.get_state(), 'pecc_cpu_s': used[0], 'move_base_cpu_s': used[1],
                'bare_cpu_s': used[2], 'breakdown_cpu_s': used[3:], 'wall_s': after[1] - before[1],
                'sim_s': after[2] - before[2]}
    finally:
        children.stop_all()


def _start_bare(children, master, name, leave_out):
    """A bare node (run_bare) as a child; returned once the master lists it on the topics it should take."""
    argv = [sys.executable, os.path.abspath(__file__), '--bare', name] + ['--leave-out=' + part for part in leave_out]
    process = psutil.Process(children.start(name, argv).pid)
    topics = _subscriptions(master, '/pecc')
    expected = sorted(bare_topics(topics, leave_out) + [topic for topic in topics if topic == '/clock'])
    wait_for(lambda: _subscriptions(master, '/' + name) == expected, 30.0, '%s subscribed to %s' % (name, expected))
    return process


def _subscriptions(master, name):
    """The topics the master lists node name as subscribing to, sorted."""
    return sorted(topic for topic, nodes in master.getSystemState()[1] if name in nodes)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--route', default='RS')
    parser.add_argument('--seed', type=int, default=9)
    parser.add_argument('--goal', type=lambda text: tuple(float(v) for v in text.split(',')),
                        help='X,Y in the map (default: the route\'s goal)')
    parser.add_argument('--mode', default='pecc_cal')
    parser.add_argument('--delta', type=float, default=10.0)
    parser.add_argument('--speedup', type=float, default=2.0)
    parser.add_argument('--port', type=int, default=0)
    parser.add_argument('--pose-source', default='', choices=('', 'tf', 'feedback', 'auto'),
                        help="pecc_node's ~pose_source ('': its default)")
    parser.add_argument('--wall-clock', action='store_true',
                        help='no /clock: every node on wall time at speed-up 1, as on a robot')
    parser.add_argument('--breakdown', action='store_true',
                        help='also run bare nodes that each leave out one group of inputs (BREAKDOWN)')
    parser.add_argument('--bare', metavar='NAME', help=argparse.SUPPRESS)
    parser.add_argument('--leave-out', action='append', default=[], help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.bare:
        return run_bare('/pecc', args.bare, tuple(args.leave_out))
    result = measure(args)
    share = result['pecc_cpu_s'] / result['move_base_cpu_s'] if result['move_base_cpu_s'] > 0 else float('nan')
    clock = 'wall clock' if args.wall_clock else 'sim time, speed-up %g' % args.speedup
    print('route %s seed %d, %s, %s: goal state %d after %.1f s of ROS time (%.1f s wall)'
          % (args.route, args.seed, args.mode, clock, result['state'], result['sim_s'], result['wall_s']))
    print('CPU seconds over the task: pecc_node %.2f, move_base %.2f, a bare rospy node with pecc_node\'s '
          'subscriptions and timers %.2f' % (result['pecc_cpu_s'], result['move_base_cpu_s'], result['bare_cpu_s']))
    print('bare node / move_base CPU: %.3f; pecc_node over the bare node: %.2f CPU s (%.3f of move_base\'s)'
          % (result['bare_cpu_s'] / result['move_base_cpu_s'], result['pecc_cpu_s'] - result['bare_cpu_s'],
             (result['pecc_cpu_s'] - result['bare_cpu_s']) / result['move_base_cpu_s']))
    for (label, _leave_out), cpu_s in zip(BREAKDOWN, result['breakdown_cpu_s']):
        print('  a bare node %s: %.2f CPU s, %.3f of move_base\'s' % (label, cpu_s, cpu_s / result['move_base_cpu_s']))
    print('pecc_node / move_base CPU: %.3f (goal <= %.2f: %s)' % (share, SHARE_TARGET,
                                                                  'met' if share <= SHARE_TARGET else 'NOT met'))
    return 0 if result['state'] == 3 else 1


if __name__ == '__main__':
    sys.exit(main())
