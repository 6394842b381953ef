"""record_test_bags: (re-)record the small bags of sim_agr runs the bag rostests play (test/bags/).

    rosrun pecc_ros1 record_test_bags                    # every scenario, into the package's test/bags
    rosrun pecc_ros1 record_test_bags --scenario sim_rs --out-dir /tmp/bags --speedup 4

Each scenario runs on a master of its own (a free port): sim_agr with /use_sim_time at a speed-up, its DWA
stand-in set to the scenario's speed cap, `rosbag record --bz2` of the topics below, and a driver sending
the scenario's goals through move_base's action (and cancelling where the scenario says). pecc_node does
not run: the bags carry the robot's side only, so a rostest can play one into pecc_node (and into
latency_monitor) with `rosbag play --clock` and compare with what the bag says happened.

Recorded: the power rails (/ina_publisher/<rail>, std_msgs/Float64 [W]), the NavfnROS plan, /odom and
/tf (the pose), move_base's action topics (goal, cancel, status, feedback, result), /scan and /cmd_vel
(latency), sim_agr's ground truth (~true_energy_j and the latched ~last_task summary). Not /clock: the
bag's record times are the sim clock (rosbag records under /use_sim_time), and `rosbag play --clock`
publishes exactly that clock; a recorded /clock would be a second one. Not DWA's parameter topics: the
rostests run a DWA stand-in of their own.

The driver's action client exists before the recording starts, and the first goal goes out only once every
publisher of every recorded topic (sim_agr's and the client's goal and cancel) is sending to the recorder.
A recording is kept (moved over the old bag) only when check_bag() accepts it and it weighs at most 3 MB;
otherwise the command fails and the old bag stays.
"""
import argparse
import math
import os
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from typing import TYPE_CHECKING, Callable, Dict, List, Optional

from pecc_ros1.ros.tools.processes import free_port, master_is_up, stop_process

if TYPE_CHECKING:  # imported where used, once a master is up
    import actionlib
    import rosgraph

MAX_BAG_BYTES = 3 * 1024 * 1024
LEAD_IN_S = 3.0  # sim seconds recorded before the first goal, once every topic reaches the recorder
RAILS_BEFORE_GOAL_S = 1.0
RAIL_TOPICS = ['/ina_publisher/%s' % name for name in ('gpu', 'cpu', 'soc', 'cv', 'vddrq', 'sys5v', 'motors')]
TOPICS = RAIL_TOPICS + [
    '/move_base/NavfnROS/plan', '/odom', '/tf', '/move_base/goal', '/move_base/cancel', '/move_base/status',
    '/move_base/feedback', '/move_base/result', '/scan', '/cmd_vel', '/sim_agr/true_energy_j',
    '/sim_agr/last_task',
]


class Goal(object):
    """One goal of a scenario: a route's goal (route set) or a straight leg of leg_m along x from where the
    robot stands; cancelled cancel_after_s of sim time after it was sent (None: driven to its end)."""

    def __init__(self, route=None, leg_m=None, cancel_after_s=None, xy=None):
        # type: (Optional[str], Optional[float], Optional[float], Optional[tuple]) -> None
        """xy: a goal at this point of the map instead (x [m], y [m])."""
        self.route = route
        self.leg_m = leg_m
        self.cancel_after_s = cancel_after_s
        self.xy = xy


class Scenario(object):
    def __init__(self, name, description, goals, route='RS', seed=3, speed_cap_mps=1.0, real_move_base=False):
        # type: (str, str, List[Goal], str, int, float, bool) -> None
        """real_move_base: the real move_base (launch/move_base.launch, its workspace sourced) drives sim_agr."""
        self.real_move_base = real_move_base
        self.name = name
        self.description = description
        self.goals = goals
        self.route = route
        self.seed = seed
        self.speed_cap_mps = speed_cap_mps


SCENARIOS = dict((scenario.name, scenario) for scenario in (
    Scenario('sim_rs', 'route RS (seed 3: unknown obstacles, replans) driven to its goal at 1.0 m/s',
             [Goal(route='RS')]),
    # Tasks of ~30 s (~1400 J at the sim's ~45 W): the bag rostest holds each task's energy to 0.5 % of the
    # truth, and each end of a task is known only to a rail period (20 ms) plus how far the node's rail
    # callbacks lag its result callback under load (0.08 s of sim time seen at playback rate 2): ~4 J.
    Scenario('sim_two_tasks', 'a 30 m straight leg driven to its end, then a 40 m one cancelled after 30 s',
             [Goal(leg_m=-30.0), Goal(leg_m=40.0, cancel_after_s=30.0)]),
    # move_base's own topics: its NavfnROS plans (twice a cycle, the second with the goal), its status,
    # feedback and result, DWA's commands; needs the navigation workspace (./dev.sh nav) sourced.
    Scenario('real_rs', 'the real move_base (NavfnROS + DWAPlannerROS) drives RS (seed 9) to its second '
             'corner, 29 m with a blocking obstacle the map lacks, at 0.88 m/s',
             [Goal(xy=(30.0, 12.0))], seed=9, speed_cap_mps=0.88, real_move_base=True),
))


def default_out_dir():
    # type: () -> str
    import rospkg
    return os.path.join(rospkg.RosPack().get_path('pecc_ros1'), 'test', 'bags')


class _Processes(object):
    """What one recording starts; stopped by pid, newest first."""

    def __init__(self, env, log_path):
        self.env = env
        self.log = open(log_path, 'w')
        self.popens = []  # type: List[subprocess.Popen]

    def start(self, argv):
        popen = subprocess.Popen(argv, stdout=self.log, stderr=subprocess.STDOUT, env=self.env)
        self.popens.append(popen)
        return popen

    @staticmethod
    def stop(popen, timeout_s=20.0):
        stop_process(popen, timeout_s)

    def stop_all(self):
        for popen in reversed(self.popens):
            self.stop(popen)
        self.log.close()


def _wait(predicate, timeout_s, what):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return
        time.sleep(0.05)
    raise RuntimeError('timed out after %.0f s waiting for %s' % (timeout_s, what))


def _recorder_missing(master, recorder='/record'):
    # type: (rosgraph.Master, str) -> List[str]
    """The recorded topics some publisher of which does not yet send to the recorder (all of them until
    it is up). Asked of each publisher (its getBusInfo): a publisher lists a subscriber only once their
    handshake is done, and sends to it from then on; the recorder's own view ("connected") turns true
    earlier, while a busy sim_agr has not yet taken the connection, and the first seconds were lost."""
    from xmlrpc.client import ServerProxy
    publishers = dict((topic, nodes) for topic, nodes in master.getSystemState()[0])
    sending = {}  # type: Dict[str, set]  # publisher node -> topics it sends to the recorder
    missing = []
    for topic in TOPICS:
        for node in publishers.get(topic) or [None]:
            if node is None:  # nobody publishes it (yet): nothing would be recorded
                missing.append(topic)
                break
            if node not in sending:
                sending[node] = _topics_sent_to(ServerProxy(master.lookupNode(node)), recorder)
            if topic not in sending[node]:
                missing.append(topic)
                break
    return missing


def _topics_sent_to(node_api, subscriber):
    """The topics a node publishes to subscriber over an established connection."""
    try:
        code, _message, bus_info = node_api.getBusInfo('/record_test_bags')
    except Exception:  # the node is busy or going away: ask again
        return set()
    # getBusInfo rows: [connection id, destination caller id, direction, transport, topic, connected, ...]
    return set(row[4] for row in bus_info if code == 1 and len(row) > 5 and row[1] == subscriber
               and row[2] == 'o' and row[5])


def _wait_for_recorder(master, timeout_s=60.0):
    deadline = time.monotonic() + timeout_s
    missing = TOPICS
    while time.monotonic() < deadline:
        missing = _recorder_missing(master)
        if not missing:
            return
        time.sleep(0.2)
    raise RuntimeError('timed out after %.0f s waiting for rosbag record to receive %s' % (timeout_s, missing))


def _sleep_sim(seconds):
    import rospy
    end_s = rospy.get_time() + seconds
    while rospy.get_time() < end_s and not rospy.is_shutdown():
        time.sleep(0.01)


def _make_action_client():
    """move_base's action client. Made before the recorder is waited for: its goal and cancel publishers
    must be sending to the recorder before the first goal goes out, or that goal is not in the bag."""
    import actionlib
    from move_base_msgs.msg import MoveBaseAction
    return actionlib.ActionClient('move_base', MoveBaseAction)


def _drive(client, scenario, say):
    # type: (actionlib.ActionClient, Scenario, Callable[[str], None]) -> List[Dict]
    """The scenario's goals through move_base's action client; returns what happened to each."""
    import rospy
    from actionlib import CommState
    from dynamic_reconfigure.client import Client
    from move_base_msgs.msg import MoveBaseGoal
    from nav_msgs.msg import Odometry
    from pecc_ros1.sim.routes import get_route

    if not client.wait_for_server(rospy.Duration(60.0)):
        raise RuntimeError('move_base action server not found')
    Client('/move_base/DWAPlannerROS', timeout=30.0).update_configuration(
        {'max_vel_x': scenario.speed_cap_mps, 'max_vel_trans': scenario.speed_cap_mps})
    results = []
    for goal_spec in scenario.goals:
        odom = rospy.wait_for_message('/odom', Odometry, timeout=30.0)
        goal = MoveBaseGoal()
        goal.target_pose.header.frame_id = 'map'
        goal.target_pose.header.stamp = rospy.Time.now()
        if goal_spec.xy is not None:
            x_m, y_m = goal_spec.xy
        elif goal_spec.route:
            x_m, y_m = get_route(goal_spec.route).waypoints_xy_m[-1]
        else:
            x_m, y_m = odom.pose.pose.position.x + goal_spec.leg_m, odom.pose.pose.position.y
        goal.target_pose.pose.position.x, goal.target_pose.pose.position.y = float(x_m), float(y_m)
        goal.target_pose.pose.orientation.w = 1.0
        done = threading.Event()

        def on_transition(handle, done=done):
            if handle.get_comm_state() == CommState.DONE:
                done.set()
        handle = client.send_goal(goal, on_transition)
        sent_s = rospy.get_time()
        cancelled = False
        while not done.wait(0.02):
            if goal_spec.cancel_after_s is not None and not cancelled and \
                    rospy.get_time() - sent_s >= goal_spec.cancel_after_s:
                handle.cancel()
                cancelled = True
            if rospy.get_time() - sent_s > 900.0 or rospy.is_shutdown():
                raise RuntimeError('goal to (%.1f, %.1f) did not end within 900 s of sim time' % (x_m, y_m))
        result = {'goal_id': handle.comm_state_machine.action_goal.goal_id.id, 'status': handle.get_goal_status(),
                  'sent_s': sent_s, 'end_s': rospy.get_time()}
        say('  goal %s to (%.1f, %.1f): status %d after %.1f s of sim time' % (
            result['goal_id'], x_m, y_m, result['status'], result['end_s'] - sent_s))
        results.append(result)
        _sleep_sim(1.0)  # a second between tasks, as a fleet manager would leave
    return results


PREEMPTED, SUCCEEDED = 2, 3  # actionlib_msgs/GoalStatus


class _BagContent(object):
    """What check_bag() looks at, read from the bag: record times [s] are the sim clock."""

    def __init__(self, path):
        import json
        import rosbag
        self.first_s = {}  # type: Dict[str, float]
        self.active_s = {}  # type: Dict[str, float]  # goal id -> first status array showing it ACTIVE
        self.goals = []  # [(goal id, t)] of /move_base/goal, in order
        self.cancels = []  # [goal id] of /move_base/cancel
        self.results = []  # [(goal id, status code)]
        self.sim_tasks = []  # [(task id, true energy [J])] of sim_agr's ~last_task
        with rosbag.Bag(path) as bag:
            for topic, msg, stamp in bag.read_messages():
                t_s = stamp.to_sec()
                self.first_s.setdefault(topic, t_s)
                if topic == '/move_base/status':
                    for status in msg.status_list:
                        if status.status == 1:
                            self.active_s.setdefault(status.goal_id.id, t_s)
                elif topic == '/move_base/goal':
                    self.goals.append((msg.goal_id.id, t_s))
                elif topic == '/move_base/cancel':
                    self.cancels.append(msg.id)
                elif topic == '/move_base/result':
                    self.results.append((msg.status.goal_id.id, msg.status.status))
                elif topic == '/sim_agr/last_task':
                    summary = json.loads(msg.data)
                    self.sim_tasks.append((summary.get('task_id'), summary.get('true_energy_j')))


def check_bag(path, scenario):
    # type: (str, Scenario) -> None
    """A bag the rostests can trust: every rail recorded from before the first goal to the end; each of
    the scenario's goals sent (/move_base/goal), ACTIVE, cancelled where the scenario cancels and only
    there, ended with the scenario's outcome, and sim_agr's ground truth for it; plans, scans, commands.
    RuntimeError naming what is wrong."""
    bag = _BagContent(path)
    problems = []
    missing = [topic for topic in RAIL_TOPICS + ['/move_base/NavfnROS/plan', '/scan', '/cmd_vel', '/odom', '/tf']
               if topic not in bag.first_s]
    if missing:
        problems.append('topics missing %s' % missing)
    goal_ids = [goal_id for goal_id, _t in bag.goals]
    if len(goal_ids) != len(scenario.goals) or len(set(goal_ids)) != len(goal_ids):
        problems.append('%d /move_base/goal message(s) %s for %d goal(s)' % (len(goal_ids), goal_ids,
                                                                              len(scenario.goals)))
    else:
        problems.extend(_goal_problems(bag, scenario, goal_ids))
    if problems:
        raise RuntimeError('%s: %s' % (path, '; '.join(problems)))
    first_active_s = bag.active_s[goal_ids[0]]
    late = dict((topic, bag.first_s[topic]) for topic in RAIL_TOPICS
                if bag.first_s[topic] > first_active_s - RAILS_BEFORE_GOAL_S)
    if late:
        raise RuntimeError('%s: rail(s) recorded only from %s, the first goal is ACTIVE at %.2f s: the recorder '
                           'connected late; record again' % (path, late, first_active_s))


def _goal_problems(bag, scenario, goal_ids):
    # type: (_BagContent, Scenario, List[str]) -> List[str]
    """What is wrong with each goal's messages (goal_ids: the bag's goal messages, one per goal)."""
    problems = []
    sent_s = dict((goal_id, t_s) for goal_id, t_s in bag.goals)
    results = dict(bag.results)
    true_energy_j = dict(bag.sim_tasks)
    want_cancels = [goal_id for goal_id, spec in zip(goal_ids, scenario.goals) if spec.cancel_after_s is not None]
    if sorted(bag.cancels) != sorted(want_cancels):
        problems.append('cancels %s, the scenario cancels %s' % (bag.cancels, want_cancels))
    if [goal_id for goal_id, _code in bag.results] != goal_ids:
        problems.append('results %s for goals %s' % (bag.results, goal_ids))
    for goal_id, spec in zip(goal_ids, scenario.goals):
        outcome = PREEMPTED if spec.cancel_after_s is not None else SUCCEEDED
        if not sent_s[goal_id] <= bag.active_s.get(goal_id, -1.0):
            problems.append('goal %s sent at %.2f s, ACTIVE at %s' % (goal_id, sent_s[goal_id],
                                                                     bag.active_s.get(goal_id)))
        if results.get(goal_id, outcome) != outcome:
            problems.append('goal %s ended with status %d, the scenario wants %d' % (goal_id, results[goal_id],
                                                                                   outcome))
        energy_j = true_energy_j.get(goal_id)
        if not (isinstance(energy_j, (int, float)) and math.isfinite(energy_j) and energy_j > 0.0):
            problems.append('goal %s: sim_agr\'s ~last_task has no true energy for it (%r)' % (goal_id, energy_j))
    return problems


def keep_bag(partial, bag_path, scenario):
    # type: (str, str, Scenario) -> int
    """Move a finished recording to bag_path once check_bag() accepts it and it weighs at most
    MAX_BAG_BYTES; returns its size. Otherwise RuntimeError, and bag_path stays as it was (the
    recording stays at partial, to look at)."""
    check_bag(partial, scenario)
    size = os.path.getsize(partial)
    if size > MAX_BAG_BYTES:
        raise RuntimeError('%s: %.2f MB, above the %.1f MB a committed test bag may weigh; %s kept as it was'
                           % (partial, size / 1048576.0, MAX_BAG_BYTES / 1048576.0, bag_path))
    out_dir = os.path.dirname(os.path.abspath(bag_path))
    if not os.path.isdir(out_dir):
        os.makedirs(out_dir)
    shutil.move(partial, bag_path)
    return size


def record(scenario, out_dir, speedup=4.0, say=print):
    # type: (Scenario, str, float, Callable[[str], None]) -> str
    """Record scenario into out_dir/<name>.bag; returns its path."""
    work_dir = tempfile.mkdtemp(prefix='pecc_record_%s_' % scenario.name)
    port = free_port()
    uri = 'http://127.0.0.1:%d' % port
    env = dict(os.environ, ROS_MASTER_URI=uri, ROS_LOG_DIR=os.path.join(work_dir, 'log'))
    os.environ.update(ROS_MASTER_URI=uri)
    processes = _Processes(env, os.path.join(work_dir, 'processes.log'))
    bag_path = os.path.join(out_dir, scenario.name + '.bag')
    partial = os.path.join(work_dir, scenario.name + '.bag')
    try:
        processes.start(['roscore', '-p', str(port)])
        _wait(lambda: master_is_up(uri, '/record_test_bags'), 30.0, 'roscore')
        import rosgraph
        import rospy
        master = rosgraph.Master('/record_test_bags', master_uri=uri)
        master.setParam('/use_sim_time', True)
        for key, value in (('route', scenario.route), ('seed', scenario.seed), ('speedup', float(speedup)),
                           ('sysfs_root', os.path.join(work_dir, 'sysfs'))):
            master.setParam('/sim_agr/%s' % key, value)
        if scenario.real_move_base:
            master.setParam('/sim_agr/move_base', 'real')
        processes.start(['rosrun', 'pecc_ros1', 'sim_agr'])
        if scenario.real_move_base:
            processes.start(['roslaunch', 'pecc_ros1', 'move_base.launch'])
        rospy.init_node('record_test_bags', disable_signals=True)
        _wait(lambda: rospy.get_time() > 0.0, 60.0, 'the sim clock')
        client = _make_action_client()
        # rosrun execs the recorder itself (the `rosbag` CLI would wrap it in a child that outlives a SIGINT).
        recorder = processes.start(['rosrun', 'rosbag', 'record', '--bz2', '-O', partial, '__name:=record'] + TOPICS)
        _wait_for_recorder(master)
        # Rails and pose for the node that replays the bag before its first task; check_bag() verifies it.
        _sleep_sim(LEAD_IN_S)
        say('%s: %s' % (scenario.name, scenario.description))
        _drive(client, scenario, say)
        processes.stop(recorder)
        _wait(lambda: os.path.exists(partial), 20.0, 'rosbag record to close %s (see %s)'
              % (partial, processes.log.name))
        size = keep_bag(partial, bag_path, scenario)
    finally:
        processes.stop_all()
        try:
            import rospy
            rospy.signal_shutdown('recorded')
        except Exception:  # rospy never initialised
            pass
    say('%s: %.2f MB' % (bag_path, size / 1048576.0))
    shutil.rmtree(work_dir, ignore_errors=True)
    return bag_path


def main(argv=None):
    # type: (Optional[List[str]]) -> int
    parser = argparse.ArgumentParser(description='Re-record the sim_agr bags the bag rostests play.')
    parser.add_argument('--scenario', action='append', choices=sorted(SCENARIOS),
                        help='a scenario to record (repeatable; default: all)')
    parser.add_argument('--out-dir', help='where the bags go (default: the package\'s test/bags)')
    parser.add_argument('--speedup', type=float, default=4.0, help='sim time per wall second (default 4)')
    args = parser.parse_args(argv)
    if not (math.isfinite(args.speedup) and args.speedup > 0):
        parser.error('--speedup must be a positive number')
    out_dir = os.path.abspath(args.out_dir) if args.out_dir else default_out_dir()
    names = args.scenario or sorted(SCENARIOS)
    # Each scenario needs a rospy of its own (one init_node per process): a child process each.
    if len(names) > 1:
        status = 0
        for name in names:
            status |= subprocess.call([sys.executable, os.path.abspath(sys.argv[0]), '--scenario', name,
                                       '--out-dir', out_dir, '--speedup', str(args.speedup)])
        return status
    try:
        record(SCENARIOS[names[0]], out_dir, args.speedup)
    except RuntimeError as error:
        print('record_test_bags: %s' % error, file=sys.stderr)
        return 1
    return 0
