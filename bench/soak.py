#!/usr/bin/env python3
"""Soak: pecc_node managing tasks back to back on the simulated AGR for a long stretch of sim time.

    source .ws/devel/setup.bash
    .venv/bin/python bench/soak.py                          # one hour of sim time at speed-up 4 (~16 min)
    .venv/bin/python bench/soak.py --sim-seconds 300        # the short variant CI runs (pecc_soak.test)

It starts a roscore on a free port and test/ros/pecc_soak_world.launch (sim_agr + pecc_node in
pecc_delta + latency_monitor with the RD guard wired to pecc_node), then drives the routes RS, PT, QU in
turn, each with a budget of --j-per-m x its length, until --sim-seconds of sim time have passed, while it
samples pecc_node's resident memory. Pass/fail (issue 7):
- pecc_node's RSS grows by less than 5 MB from the end of the first task to the end of the last one;
- no ledger line lost: pecc_node's ledger has one line per task, in order, with the goal ids the driver
  sent and the outcomes move_base reported, and sim_agr's own task log agrees;
- no task left open: at the end ~status says no task is active.
It also prints the figures: tasks, sim and wall time, the RSS samples' baseline / final / max, and
pecc_node's metered energy against the simulator's ground truth per task.

The rostest test/ros/pecc_soak.test runs the same driver (SoakDriver) for 5 minutes of sim time.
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

MB = 1024.0 * 1024.0
RSS_GROWTH_LIMIT_MB = 5.0
ROUTES = ('RS', 'PT', 'QU')
OUTCOME_BY_STATE = {3: 'succeeded', 4: 'aborted', 2: 'preempted'}  # actionlib_msgs/GoalStatus codes


def node_pid(node_name, caller='/pecc_soak'):
    """The pid of a running ROS node, asked from the node itself (its XML-RPC getPid)."""
    import rosgraph
    from xmlrpc.client import ServerProxy
    uri = rosgraph.Master(caller).lookupNode(node_name)
    code, _message, pid = ServerProxy(uri).getPid(caller)
    if code != 1:
        raise RuntimeError('%s: getPid failed' % node_name)
    return int(pid)


def read_json_lines(path):
    from pecc_ros1.ledger import read_ledger
    return read_ledger(path) if os.path.exists(path) else []


class SoakDriver(object):
    """Tasks back to back through move_base's action until sim_seconds of sim time have passed."""

    def __init__(self, sim_seconds, ledger_path, sim_task_log, routes=ROUTES, j_per_m=36.0, node='/pecc',
                 rss_period_s=2.0, goal_timeout_s=900.0, say=print):
        self.sim_seconds = float(sim_seconds)
        self.ledger_path = ledger_path
        self.sim_task_log = sim_task_log
        self.routes = tuple(routes)
        self.j_per_m = float(j_per_m)
        self.node = node
        self.rss_period_s = float(rss_period_s)
        self.goal_timeout_s = float(goal_timeout_s)
        self.say = say
        self.tasks = []
        self.rss_samples = []  # (sim time [s], RSS [bytes])
        self.last_status = None
        self._lock = threading.Lock()
        self._stop = threading.Event()

    # ------------------------------------------------------------------ running
    def _on_status(self, msg):
        with self._lock:
            self.last_status = msg

    def _sample_rss(self, process):
        import psutil
        import rospy
        while not self._stop.wait(self.rss_period_s):
            try:
                rss = process.memory_info().rss
            except psutil.Error:
                return
            with self._lock:
                self.rss_samples.append((rospy.get_time(), rss))

    def run(self):
        import actionlib
        import psutil
        import rospy
        from move_base_msgs.msg import MoveBaseAction, MoveBaseGoal
        from pecc_ros1.msg import PeccStatus
        from pecc_ros1.ros.sim.demo_client import send_goal_and_wait, wait_until_metering
        from pecc_ros1.sim.routes import get_route
        from pecc_ros1.srv import SetBudget

        rospy.Subscriber(self.node + '/status', PeccStatus, self._on_status, queue_size=5)
        deadline = time.monotonic() + 60.0
        while rospy.get_time() <= 0.0 and time.monotonic() < deadline:
            time.sleep(0.05)
        client = actionlib.ActionClient('move_base', MoveBaseAction)
        if not client.wait_for_server(rospy.Duration(60.0)):
            raise RuntimeError('move_base action server not found')
        rospy.wait_for_service(self.node + '/set_budget', timeout=60.0)
        set_budget = rospy.ServiceProxy(self.node + '/set_budget', SetBudget)
        wait_until_metering(self.node, 60.0)
        process = psutil.Process(node_pid(self.node))
        sampler = threading.Thread(target=self._sample_rss, args=(process,))
        sampler.daemon = True
        sampler.start()
        start_s, wall0 = rospy.get_time(), time.monotonic()
        try:
            while rospy.get_time() - start_s < self.sim_seconds and not rospy.is_shutdown():
                route = get_route(self.routes[len(self.tasks) % len(self.routes)])
                length_m = sum(math.hypot(b[0] - a[0], b[1] - a[1])
                               for a, b in zip(route.waypoints_xy_m[:-1], route.waypoints_xy_m[1:]))
                budget_j = self.j_per_m * length_m
                if not set_budget(budget_j).success:
                    raise RuntimeError('set_budget %.1f J refused' % budget_j)
                goal = MoveBaseGoal()
                goal.target_pose.header.frame_id = 'map'
                goal.target_pose.header.stamp = rospy.Time.now()
                goal.target_pose.pose.position.x, goal.target_pose.pose.position.y = route.waypoints_xy_m[-1]
                goal.target_pose.pose.orientation.w = 1.0
                goal_id, state, in_time = send_goal_and_wait(client, goal, self.goal_timeout_s)
                task = {'goal_id': goal_id, 'route': route.name, 'budget_j': budget_j, 'state': state,
                        'in_time': in_time, 'end_s': rospy.get_time(), 'rss': process.memory_info().rss}
                self.tasks.append(task)
                self.say('task %d %s (%s): %s at sim %.0f s, RSS %.1f MB' % (
                    len(self.tasks), goal_id, route.name, OUTCOME_BY_STATE.get(state, 'state %d' % state),
                    task['end_s'] - start_s, task['rss'] / MB))
                if not in_time:
                    break
        finally:
            self._stop.set()
        # The last ledger line is written at the result, which the driver may see first.
        deadline = time.monotonic() + 10.0
        while len(read_json_lines(self.ledger_path)) < len(self.tasks) and time.monotonic() < deadline:
            time.sleep(0.1)
        time.sleep(1.0)  # a status after the last task's end
        return {'sim_s': rospy.get_time() - start_s, 'wall_s': time.monotonic() - wall0}

    # ------------------------------------------------------------------ verdict
    def failures(self):
        """What the soak must not see; empty when it passed."""
        problems = []
        if not self.tasks:
            return ['no task was driven']
        late = [task['goal_id'] for task in self.tasks if not task['in_time']]
        if late:
            problems.append('task(s) not finished within %.0f s of sim time: %s' % (self.goal_timeout_s, late))
        ledger = read_json_lines(self.ledger_path)
        sent = [task['goal_id'] for task in self.tasks]
        ids = [record.get('task_id') for record in ledger]
        if ids != sent:
            problems.append('ledger lines lost or extra: %d line(s) for %d task(s); missing %s, extra %s'
                            % (len(ids), len(sent), sorted(set(sent) - set(ids)), sorted(set(ids) - set(sent))))
        outcomes = [OUTCOME_BY_STATE.get(task['state'], 'state %d' % task['state']) for task in self.tasks]
        recorded = [record.get('outcome') for record in ledger]
        if ids == sent and recorded != outcomes:
            problems.append('ledger outcomes %s differ from move_base\'s %s' % (recorded, outcomes))
        sim_ids = [task.get('task_id') for task in read_json_lines(self.sim_task_log)]
        if sim_ids and sim_ids != sent:
            problems.append('sim_agr finished %d task(s), the driver saw %d' % (len(sim_ids), len(sent)))
        with self._lock:
            status = self.last_status
        if status is None or status.task_active:
            problems.append('a task is left open at the end: %s' % (status.task_id if status else 'no ~status'))
        growth_mb = self.rss_growth_mb()
        if growth_mb is None:
            problems.append('not enough RSS samples')
        elif growth_mb >= RSS_GROWTH_LIMIT_MB:
            problems.append('pecc_node RSS grew by %.2f MB (limit %.0f MB)' % (growth_mb, RSS_GROWTH_LIMIT_MB))
        return problems

    def rss_growth_mb(self):
        """From the end of the first task (code paths and caches warm) to the end of the last one."""
        if len(self.tasks) < 2:
            return None
        return (self.tasks[-1]['rss'] - self.tasks[0]['rss']) / MB

    def report(self, timing):
        lines = ['soak: %d task(s) in %.0f s of sim time, %.0f s of wall time (real-time factor %.2f)'
                 % (len(self.tasks), timing['sim_s'], timing['wall_s'], timing['sim_s'] / max(timing['wall_s'], 1e-9))]
        with self._lock:
            samples = [rss for _, rss in self.rss_samples]
        if self.tasks:
            growth = self.rss_growth_mb()
            lines.append('pecc_node RSS: %.1f MB after the first task, %.1f MB after the last (growth %s), '
                         'max %.1f MB over %d samples' % (
                             self.tasks[0]['rss'] / MB, self.tasks[-1]['rss'] / MB,
                             'n/a' if growth is None else '%+.2f MB' % growth,
                             max(samples + [0]) / MB, len(samples)))
        ledger = dict((record.get('task_id'), record) for record in read_json_lines(self.ledger_path))
        sim = dict((task.get('task_id'), task) for task in read_json_lines(self.sim_task_log))
        ratios = [ledger[i]['energy_j'] / sim[i]['true_energy_j'] for i in ledger
                  if i in sim and sim[i].get('true_energy_j') and ledger[i].get('energy_j') is not None]
        if ratios:
            ratios.sort()
            lines.append('metered / true energy per task: median %.4f, min %.4f, max %.4f (%d tasks)'
                         % (ratios[len(ratios) // 2], ratios[0], ratios[-1], len(ratios)))
        return lines


# ---------------------------------------------------------------------- the stand-alone run
def wait_master(uri, timeout_s):
    from pecc_ros1.ros.tools.processes import master_is_up
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if master_is_up(uri, '/pecc_soak'):
            return
        time.sleep(0.1)
    raise RuntimeError('no master at %s' % uri)


def wait_sim_time_param(uri, timeout_s):
    """rospy reads /use_sim_time once, at init_node: the launch must have set it before."""
    import rosgraph
    master = rosgraph.Master('/pecc_soak', master_uri=uri)
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        try:
            if master.getParam('/use_sim_time'):
                return
        except Exception:  # not set yet
            pass
        time.sleep(0.1)
    raise RuntimeError('the soak world did not set /use_sim_time')



def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--sim-seconds', type=float, default=3600.0, help='sim time to soak (default 3600)')
    parser.add_argument('--speedup', type=float, default=4.0, help='sim time per wall second (default 4)')
    parser.add_argument('--j-per-m', type=float, default=36.0, help='each task\'s budget per metre of route')
    parser.add_argument('--no-latency-monitor', action='store_true', help='without latency_monitor and its guard')
    parser.add_argument('--port', type=int, default=0, help='the master\'s port (default: a free one)')
    parser.add_argument('--work-dir', help='keep the ledger, the sim task log and the ROS logs there')
    args = parser.parse_args(argv)
    import rospkg
    try:
        import pecc_ros1.msg  # noqa: F401  (generated: only in a catkin workspace)
        world = os.path.join(rospkg.RosPack().get_path('pecc_ros1'), 'test', 'ros', 'pecc_soak_world.launch')
    except (ImportError, rospkg.ResourceNotFound) as error:
        parser.error('source a catkin workspace holding pecc_ros1 first (%s)' % error)
    work_dir = os.path.abspath(args.work_dir) if args.work_dir else tempfile.mkdtemp(prefix='pecc_soak_')
    if not os.path.isdir(work_dir):
        os.makedirs(work_dir)
    from pecc_ros1.ros.tools.processes import free_port
    port = args.port or free_port()
    uri = 'http://127.0.0.1:%d' % port
    os.environ.update(ROS_MASTER_URI=uri, ROS_LOG_DIR=os.path.join(work_dir, 'log'))
    log = open(os.path.join(work_dir, 'roslaunch.log'), 'w')
    processes = []
    status = 1
    try:
        processes.append(subprocess.Popen(['roscore', '-p', str(port)], stdout=log, stderr=subprocess.STDOUT))
        wait_master(uri, 30.0)
        processes.append(subprocess.Popen(
            ['roslaunch', world, 'work_dir:=%s' % work_dir, 'speedup:=%g' % args.speedup,
             'latency_monitor:=%s' % ('false' if args.no_latency_monitor else 'true')],
            stdout=log, stderr=subprocess.STDOUT))
        wait_sim_time_param(uri, 60.0)
        import rospy
        rospy.init_node('pecc_soak', disable_signals=True)
        driver = SoakDriver(args.sim_seconds, os.path.join(work_dir, 'pecc_ledger.jsonl'),
                            os.path.join(work_dir, 'sim_tasks.jsonl'), j_per_m=args.j_per_m,
                            goal_timeout_s=900.0)
        timing = driver.run()
        for line in driver.report(timing):
            print(line)
        problems = driver.failures()
        for problem in problems:
            print('FAILED: %s' % problem)
        status = 1 if problems else 0
        print('soak %s; files in %s' % ('FAILED' if problems else 'passed', work_dir))
    finally:
        from pecc_ros1.ros.tools.processes import stop_process
        for popen in reversed(processes):
            stop_process(popen, 30.0)
        log.close()
    if status == 0 and not args.work_dir:
        shutil.rmtree(work_dir, ignore_errors=True)  # a failed soak keeps its files (the path was printed)
    return status


if __name__ == '__main__':
    sys.exit(main())
