#!/usr/bin/env python3
"""pecc_node's cost on the robot: CPU seconds per second and peak RSS under a replay at realistic rates,
against a bare rospy node subscribed to the same topics, in one run; and the time from start to the
first decision.

    source .ws/devel/setup.bash      # (or any catkin workspace holding pecc_ros1)
    .venv/bin/python bench/node_overhead.py [--duration 30] [--pose-source feedback|tf] [--port N]

One replay process publishes what a robot running move_base publishes: 6 INA3221 rails (std_msgs/Float64
on /ina_publisher/<rail>) at 100 Hz, the robot's pose at 50 Hz (/move_base/feedback base_position, or
/tf map->base_link with --pose-source tf), the NavfnROS plan at 1 Hz (a replan from the robot to the goal in
--plan-poses poses, published twice back to back as NavfnROS does, the second copy with the goal pose
appended), move_base's status array at 5 Hz with one goal ACTIVE, far enough ahead that every replan ends
at it (a plan that does not is not the task's and is ignored). pecc_node runs
pecc_delta with delta = 1 s (a decision every second, the fake cpufreq tree and a DWA stand-in as its
actuators); the bare node subscribes to the same topics with callbacks that do nothing. Both run at
once on the same stream, so the ratio does not depend on how loaded the machine is.

Targets (issue 11): pecc_node's CPU at most 1.15x the bare subscriber's, its peak RSS at most the bare
one's + 30 MB, its first decision within 2 s of its start. Printed, not asserted.
The roscore, the replay and both nodes run on their own master (a free port unless --port).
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

import psutil

HERE = os.path.dirname(os.path.abspath(__file__))
PACKAGE_DIR = os.path.dirname(HERE)

RAIL_NAMES = ('gpu', 'cpu', 'soc', 'cv', 'vddrq', 'sys5v')
RAIL_POWER_W = {'gpu': 1.2, 'cpu': 4.5, 'soc': 2.1, 'cv': 0.3, 'vddrq': 1.0, 'sys5v': 3.6}
RAIL_HZ = 100.0
POSE_HZ = 50.0
PLAN_HZ = 1.0
STATUS_HZ = 5.0
ROBOT_SPEED_MPS = 0.8
PLAN_STEP_M = 0.025  # NavfnROS on a 0.05 m costmap: a pose every ~2.5 cm (the closest the replay's poses get)
STARTUP_ALLOWANCE_S = 2.0 + 60.0  # the stream's head start and the first decision's timeout
GOAL_ID = 'bench-goal'
MB = 1024.0 * 1024.0
CPU_RATIO_TARGET = 1.15


# ---------------------------------------------------------------------- the replay (a process of its own)
def goal_x_m(args):
    """The goal, as far ahead as the robot drives in the whole run plus a plan of --plan-poses at NavfnROS's
    spacing: the robot never reaches it, so every replan is the task's (ends at its goal)."""
    return ROBOT_SPEED_MPS * (STARTUP_ALLOWANCE_S + args.warmup + args.duration) + args.plan_poses * PLAN_STEP_M


def run_replay(args):
    import rospy
    from actionlib_msgs.msg import GoalID, GoalStatus, GoalStatusArray
    from geometry_msgs.msg import PoseStamped, TransformStamped
    from move_base_msgs.msg import MoveBaseActionFeedback, MoveBaseActionGoal
    from nav_msgs.msg import Path
    from std_msgs.msg import Float64
    from tf2_msgs.msg import TFMessage

    rospy.init_node('replay', disable_signals=True)
    rails = [rospy.Publisher('/ina_publisher/%s' % name, Float64, queue_size=10) for name in RAIL_NAMES]
    feedback_pub = rospy.Publisher('/move_base/feedback', MoveBaseActionFeedback, queue_size=10)
    tf_pub = rospy.Publisher('/tf', TFMessage, queue_size=10)
    # Latched so that a node started mid-task gets the plan and the goal at once (its first decision
    # then measures the node, not the replay's phase).
    plan_pub = rospy.Publisher('/move_base/NavfnROS/plan', Path, queue_size=2, latch=True)
    status_pub = rospy.Publisher('/move_base/status', GoalStatusArray, queue_size=10)
    goal_pub = rospy.Publisher('/move_base/goal', MoveBaseActionGoal, queue_size=1, latch=True)

    start = rospy.Time.now()
    goal_id = GoalID(id=GOAL_ID, stamp=start)
    goal = MoveBaseActionGoal(goal_id=goal_id)
    goal.goal.target_pose.header.frame_id = 'map'
    end_x_m = goal.goal.target_pose.pose.position.x = goal_x_m(args)
    goal_pub.publish(goal)
    status = GoalStatusArray(status_list=[GoalStatus(goal_id=goal_id, status=GoalStatus.ACTIVE)])
    rail_msgs = [Float64(RAIL_POWER_W[name]) for name in RAIL_NAMES]

    def pose_at(x_m, y_m):
        pose = PoseStamped()
        pose.header.frame_id = 'map'
        pose.pose.position.x, pose.pose.position.y = x_m, y_m
        pose.pose.orientation.w = 1.0
        return pose

    def plan_from(x0_m):
        """A replan from x0_m to the goal in --plan-poses poses; and NavfnROS's second copy of it (the goal
        pose appended, the same stamp)."""
        path = Path()
        path.header.frame_id = 'map'
        path.header.stamp = rospy.Time.now()
        step_m = (end_x_m - x0_m) / max(args.plan_poses - 1, 1)
        path.poses = [pose_at(x0_m + k * step_m, 0.01 * math.sin(k * 0.05)) for k in range(args.plan_poses)]
        second = Path(header=path.header, poses=path.poses + [pose_at(end_x_m, 0.0)])
        return path, second

    ticks_per_pose = int(round(RAIL_HZ / POSE_HZ))
    ticks_per_status = int(round(RAIL_HZ / STATUS_HZ))
    ticks_per_plan = int(round(RAIL_HZ / PLAN_HZ))
    period_s = 1.0 / RAIL_HZ
    t0 = time.monotonic()
    tick = 0
    while not rospy.is_shutdown():
        # It stops a plan's length before the goal (were the replay to run past --duration).
        x_m = min(ROBOT_SPEED_MPS * tick * period_s, end_x_m - args.plan_poses * PLAN_STEP_M)
        for pub, msg in zip(rails, rail_msgs):
            pub.publish(msg)
        if tick % ticks_per_pose == 0:
            now = rospy.Time.now()
            if args.pose_source == 'tf':
                transform = TransformStamped()
                transform.header.stamp = now
                transform.header.frame_id = 'map'
                transform.child_frame_id = 'base_link'
                transform.transform.translation.x = x_m
                transform.transform.rotation.w = 1.0
                tf_pub.publish(TFMessage(transforms=[transform]))
            else:
                feedback = MoveBaseActionFeedback()
                feedback.header.stamp = now
                feedback.status.goal_id = goal_id
                feedback.status.status = GoalStatus.ACTIVE
                feedback.feedback.base_position.header.stamp = now
                feedback.feedback.base_position.header.frame_id = 'map'
                feedback.feedback.base_position.pose.position.x = x_m
                feedback.feedback.base_position.pose.orientation.w = 1.0
                feedback_pub.publish(feedback)
        if tick % ticks_per_status == 0:
            status.header.stamp = rospy.Time.now()
            status_pub.publish(status)
        if tick % ticks_per_plan == 0:
            for path in plan_from(x_m):  # a replan from where the robot is: a new plan each second
                plan_pub.publish(path)
        tick += 1
        delay_s = t0 + tick * period_s - time.monotonic()
        if delay_s > 0:
            time.sleep(delay_s)
    return 0


# ---------------------------------------------------------------------- the bare subscriber
def run_bare(args):
    import rospy
    from actionlib_msgs.msg import GoalStatusArray
    from move_base_msgs.msg import MoveBaseActionFeedback, MoveBaseActionGoal, MoveBaseActionResult
    from nav_msgs.msg import Path
    from std_msgs.msg import Float64
    from tf2_msgs.msg import TFMessage

    rospy.init_node('bare_subscriber')

    def ignore(_msg):
        pass
    # The topics and queue sizes pecc_node subscribes with.
    for name in RAIL_NAMES:
        rospy.Subscriber('/ina_publisher/%s' % name, Float64, ignore, queue_size=100)
    rospy.Subscriber('/move_base/NavfnROS/plan', Path, ignore, queue_size=2)
    rospy.Subscriber('/move_base/status', GoalStatusArray, ignore, queue_size=10)
    rospy.Subscriber('/move_base/result', MoveBaseActionResult, ignore, queue_size=10)
    rospy.Subscriber('/move_base/goal', MoveBaseActionGoal, ignore, queue_size=10)
    if args.pose_source == 'tf':
        rospy.Subscriber('/tf', TFMessage, ignore, queue_size=100)
        rospy.Subscriber('/tf_static', TFMessage, ignore, queue_size=100)
    else:
        rospy.Subscriber('/move_base/feedback', MoveBaseActionFeedback, ignore, queue_size=1)
    rospy.spin()
    return 0


# ---------------------------------------------------------------------- pecc_node under cProfile
def run_profiled_node(out_path):
    """pecc_node with a cProfile per thread (rospy runs each subscription in a thread of its own),
    merged into one pstats file at shutdown."""
    import cProfile
    import pstats
    profiles = []
    # CPU time per thread (threads blocked on a lock or a socket cost nothing); Python 3.6 lacks
    # thread_time: process time then, which charges every thread's CPU to whichever is running.
    cpu_timer = getattr(time, 'thread_time', time.process_time)

    def start_profiler(*_ignored):
        profiler = cProfile.Profile(cpu_timer)
        profiles.append(profiler)
        profiler.enable()  # replaces this hook for the thread
    threading.setprofile(start_profiler)
    main_profiler = cProfile.Profile(cpu_timer)
    profiles.append(main_profiler)
    main_profiler.enable()
    from pecc_ros1.ros.robot.node import main as node_main
    try:
        return node_main()
    finally:
        main_profiler.disable()
        stats = None
        for profiler in profiles:
            try:
                stats = pstats.Stats(profiler) if stats is None else stats.add(profiler)
            except TypeError:  # a thread's profiler that saw no call
                continue
        if stats is not None:
            stats.dump_stats(out_path)


# ---------------------------------------------------------------------- the measurement
class Children(object):
    """The processes this bench starts; all stopped (by pid) at the end."""

    def __init__(self, env, log_dir):
        self.env = env
        self.log_dir = log_dir
        self.popens = []

    def start(self, name, argv):
        log = open(os.path.join(self.log_dir, name + '.log'), 'w')
        popen = subprocess.Popen(argv, stdout=log, stderr=subprocess.STDOUT, env=self.env)
        self.popens.append((name, popen, log))
        return popen

    def stop_all(self):
        from pecc_ros1.ros.tools.processes import stop_process
        for _, popen, log in reversed(self.popens):
            stop_process(popen, 10.0)
            log.close()


def cpu_seconds(process):
    times = process.cpu_times()
    return times.user + times.system


def peak_rss_bytes(process):
    """The high-water mark of the resident set (VmHWM) where Linux gives it, else the current RSS."""
    try:
        with open('/proc/%d/status' % process.pid) as stream:
            for line in stream:
                if line.startswith('VmHWM:'):
                    return int(line.split()[1]) * 1024
    except (IOError, OSError):
        pass
    return process.memory_info().rss


def wait_for(predicate, timeout_s, what):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return
        time.sleep(0.01)
    raise RuntimeError('timed out after %.0f s waiting for %s' % (timeout_s, what))


def package_executable(name):
    """A node's executable in the package as ROS finds it (nodes/, else scripts/), like the rostest fixtures."""
    import rospkg
    package_dir = rospkg.RosPack().get_path('pecc_ros1')
    for folder in ('nodes', 'scripts'):
        path = os.path.join(package_dir, folder, name)
        if os.path.exists(path):
            return path
    raise RuntimeError('no %s in %s/nodes or %s/scripts' % (name, package_dir, package_dir))


def node_params(args, work_dir):
    from pecc_ros1.testing.fake_sysfs import make_xavier_cpufreq_tree
    return {
        'profile': os.path.join(PACKAGE_DIR, 'config', 'profiles', 'xavier_reference.csv'),
        'rails': [{'name': name.upper(), 'topic': '/ina_publisher/%s' % name, 'type': 'Float64'}
                  for name in RAIL_NAMES],
        'mode': 'pecc_delta', 'delta': 1.0, 'budget': 5000.0, 'rd_des': 0.5,
        'pose_source': args.pose_source,
        'frequency_backend': 'cpufreq', 'cpufreq_root': make_xavier_cpufreq_tree(os.path.join(work_dir, 'sys')),
        'ledger_path': os.path.join(work_dir, 'ledger.jsonl'),
    }


class FirstDecision(object):
    """Watches /pecc/status for the first status carrying a decision (finite s_max_mps), and the remaining
    distance it shows (it follows the replans only while pecc_node takes them as the task's)."""

    def __init__(self):
        import rospy
        from pecc_ros1.msg import PeccStatus
        self.at_s = None
        self.remaining_m = math.nan
        self._lock = threading.Lock()
        self._sub = rospy.Subscriber('/pecc/status', PeccStatus, self._on_status, queue_size=10)

    def _on_status(self, msg):
        now_s = time.monotonic()
        with self._lock:
            if math.isfinite(msg.s_max_mps) and self.at_s is None:
                self.at_s = now_s
            self.remaining_m = msg.remaining_distance_m


def measure(args):
    import rospy
    work_dir = tempfile.mkdtemp(prefix='pecc_node_overhead_')
    from pecc_ros1.ros.tools.processes import free_port, master_is_up
    port = args.port or free_port()
    uri = 'http://127.0.0.1:%d' % port
    env = dict(os.environ, ROS_MASTER_URI=uri, ROS_HOME=work_dir, ROS_LOG_DIR=os.path.join(work_dir, 'log'))
    os.environ.update(ROS_MASTER_URI=uri, ROS_HOME=work_dir)
    children = Children(env, work_dir)
    me = [sys.executable, os.path.abspath(__file__), '--pose-source', args.pose_source,
          '--plan-poses', str(args.plan_poses), '--warmup', repr(args.warmup), '--duration', repr(args.duration)]
    try:
        children.start('roscore', ['roscore', '-p', str(port)])
        wait_for(lambda: master_is_up(uri, '/node_overhead'), 30.0, 'roscore on port %d' % port)
        rospy.init_node('node_overhead', disable_signals=True)
        for key, value in node_params(args, work_dir).items():
            rospy.set_param('/pecc/%s' % key, value)
        children.start('dwa_standin', [sys.executable, package_executable('dwa_standin')])
        children.start('replay', me + ['--replay'])
        bare = psutil.Process(children.start('bare', me + ['--bare']).pid)
        watcher = FirstDecision()
        time.sleep(2.0)  # the replay and the bare node connected: the stream is flowing
        started_s = time.monotonic()
        command = [package_executable('pecc_node')]
        if args.profile:
            command = [os.path.abspath(__file__), '--profiled-node', os.path.abspath(args.profile)]
        pecc_popen = children.start('pecc_node', [sys.executable] + command + ['__name:=pecc'])
        pecc = psutil.Process(pecc_popen.pid)
        wait_for(lambda: watcher.at_s is not None or pecc_popen.poll() is not None, 60.0, 'the first decision')
        if pecc_popen.poll() is not None:
            raise RuntimeError('pecc_node exited (%s); see %s' % (pecc_popen.returncode,
                                                                  os.path.join(work_dir, 'pecc_node.log')))
        first_decision_s = watcher.at_s - started_s
        time.sleep(args.warmup)
        begin = (time.monotonic(), cpu_seconds(pecc), cpu_seconds(bare), watcher.remaining_m)
        time.sleep(args.duration)
        end = (time.monotonic(), cpu_seconds(pecc), cpu_seconds(bare), watcher.remaining_m)
        wall_s = end[0] - begin[0]
        result = {
            'pecc_cpu': (end[1] - begin[1]) / wall_s, 'bare_cpu': (end[2] - begin[2]) / wall_s,
            'pecc_rss': peak_rss_bytes(pecc), 'bare_rss': peak_rss_bytes(bare),
            'first_decision_s': first_decision_s, 'wall_s': wall_s, 'remaining_m': (begin[3], end[3]),
        }
    finally:
        children.stop_all()
        if args.keep:
            print('logs kept in %s' % work_dir)
        else:
            shutil.rmtree(work_dir, ignore_errors=True)
    return result


def report(result, args):
    cpu_ratio = result['pecc_cpu'] / result['bare_cpu'] if result['bare_cpu'] > 0 else float('inf')
    rss_extra_mb = (result['pecc_rss'] - result['bare_rss']) / MB
    print('replay: %d rails at %.0f Hz, pose at %.0f Hz (%s), plan of %d poses at %.0f Hz (twice), '
          'pecc_delta with delta = 1 s; %.1f s measured after %.1f s of warm-up'
          % (len(RAIL_NAMES), RAIL_HZ, POSE_HZ, args.pose_source, args.plan_poses, PLAN_HZ, result['wall_s'],
             args.warmup))
    print('%-16s %14s %14s' % ('', 'CPU [s/s]', 'peak RSS [MB]'))
    print('%-16s %14.4f %14.1f' % ('pecc_node', result['pecc_cpu'], result['pecc_rss'] / MB))
    print('%-16s %14.4f %14.1f' % ('bare subscriber', result['bare_cpu'], result['bare_rss'] / MB))
    print('CPU ratio        %.3f   (target <= %.2f: %s)'
          % (cpu_ratio, CPU_RATIO_TARGET, 'met' if cpu_ratio <= CPU_RATIO_TARGET else 'MISSED'))
    print('RSS over bare    %+.1f MB (target <= +30 MB: %s)'
          % (rss_extra_mb, 'met' if rss_extra_mb <= 30 else 'MISSED'))
    print('first decision   %.2f s after start (target <= 2 s: %s)'
          % (result['first_decision_s'], 'met' if result['first_decision_s'] <= 2.0 else 'MISSED'))
    begin_m, end_m = result['remaining_m']
    driven_m = ROBOT_SPEED_MPS * result['wall_s']
    print('remaining d_r    %.1f m -> %.1f m while the robot drove %.1f m (%s)'
          % (begin_m, end_m, driven_m, 'the replans were taken' if abs(begin_m - end_m - driven_m) < 0.2 * driven_m
             else 'NOT FOLLOWING THE REPLANS: the figures do not measure the plan path'))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--duration', type=float, default=30.0, help='seconds measured (default 30)')
    parser.add_argument('--warmup', type=float, default=5.0, help='seconds after the first decision, not measured')
    parser.add_argument('--pose-source', choices=('feedback', 'tf'), default='feedback',
                        help='the pose as move_base feedback (default) or as /tf')
    parser.add_argument('--plan-poses', type=int, default=800, help='poses per plan (default 800: 20 m)')
    parser.add_argument('--port', type=int, default=0, help='the master\'s port (default: a free one)')
    parser.add_argument('--keep', action='store_true', help='keep the work directory (node logs)')
    parser.add_argument('--profile', metavar='FILE', help='run pecc_node under cProfile (all threads) and write '
                        'its pstats to FILE (the CPU figures then include the profiler\'s cost)')
    parser.add_argument('--profiled-node', metavar='FILE', help=argparse.SUPPRESS)
    parser.add_argument('--replay', action='store_true', help=argparse.SUPPRESS)
    parser.add_argument('--bare', action='store_true', help=argparse.SUPPRESS)
    args, ros_args = parser.parse_known_args(argv)
    if args.profiled_node:
        return run_profiled_node(args.profiled_node)
    if ros_args:
        parser.error('unrecognized arguments: %s' % ' '.join(ros_args))
    try:
        import pecc_ros1.msg  # noqa: F401  (generated: only in a catkin workspace)
    except ImportError as error:
        parser.error('pecc_ros1\'s messages are not importable (%s): source a catkin workspace holding '
                     'pecc_ros1 first, e.g. `source .ws/devel/setup.bash` after ./dev.sh setup' % error)
    if args.replay:
        return run_replay(args)
    if args.bare:
        return run_bare(args)
    report(measure(args), args)
    return 0


if __name__ == '__main__':
    sys.exit(main())
