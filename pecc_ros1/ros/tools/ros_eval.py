"""ros_eval: a few evaluation setups run end to end through ROS, compared with their in-process twins.

The in-process evaluation (pecc_ros1.evaluation) drives the simulator with pecc_node's own controller
code, without a master. This module replays some of its setups (controller, route, RD_des, budget, seed)
through the real graph - sim_agr + pecc_node, as launch/sim_demo.launch wires them (demo_client:=false),
on a master of its own - and hands both sets of rows to pecc_ros1.evaluation.ros_compare.compare_runs().
What the ROS runs add: message timing, sim time, the actuators' threads, the DWA and cpufreq round trips,
metering from noisy 50 Hz rails stamped on arrival. One liberty of the in-process runner is not taken
here: a task starts at the pair the previous one left (until pecc_node's first decision lands, ~0.2 s).

One graph serves every setup: per task the driver sets /sim_agr/seed (read at each goal), pecc_node's
mode, rd_des, omega and delta (dynamic_reconfigure) and the budget (~set_budget), then sends the route's
goal and collects the sim's ~last_task (ground truth) and pecc_node's ledger line. A run whose records
never come, or on which the sim drove another route or seed than the setup's, raises RuntimeError
(pecc_evaluate then reports the ROS side as failed) rather than becoming a nan or a twin of another run.

    python3 -m pecc_ros1.ros.tools.ros_eval --routes RS --seeds 2 --setups 4 --out /tmp/ros_eval
    (in the workspace environment: devel/setup.bash sourced; the process must not be a ROS node yet)

From code: compare_through_ros(in_process_rows, count, profile_path, ...) -> (comparison, ros_rows).
"""
import argparse
import collections
import json
import math
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
from typing import Callable, Dict, List, Optional, Sequence, Tuple

from pecc_ros1.evaluation.ros_compare import compare_runs, comparison_markdown
from pecc_ros1.ros.tools.processes import free_port

NODE_NAME = 'pecc_ros_eval'
SETUP_FIELDS = ('controller', 'mode', 'route', 'rd_des_m', 'budget_level', 'budget_j', 'seed')
DEFAULT_SPEEDUP = 4.0      # pecc_node keeps up with the sim's 7 rails x 50 Hz up to ~5x on 2 cores
LogFunction = Optional[Callable[[str], None]]


# ---------------------------------------------------------------------------------------- ROS-free
def _interleave_by(rows, key):
    # type: (Sequence[Dict], str) -> List[Dict]
    """rows reordered round robin over row[key] (first of each value, then second of each, ...)."""
    groups = collections.OrderedDict()  # type: Dict[object, List[Dict]]
    for row in rows:
        groups.setdefault(row[key], []).append(row)
    ordered = []  # type: List[Dict]
    depth = 0
    while len(ordered) < len(rows):
        ordered.extend(group[depth] for group in groups.values() if depth < len(group))
        depth += 1
    return ordered


def pick_setups(in_process_rows, count):
    # type: (Sequence[Dict], int) -> List[Dict]
    """count setups spread over the controllers (round robin, in their order of appearance) and, within
    each controller, over the routes; the fields of SETUP_FIELDS only."""
    by_controller = collections.OrderedDict()  # type: Dict[str, List[Dict]]
    for row in in_process_rows:
        by_controller.setdefault(row['controller'], []).append(row)
    spread = [_interleave_by(rows, 'route') for rows in by_controller.values()]
    picked = []  # type: List[Dict]
    depth = 0
    while len(picked) < count and any(depth < len(rows) for rows in spread):
        for rows in spread:
            if depth < len(rows) and len(picked) < count:
                picked.append(dict((name, rows[depth][name]) for name in SETUP_FIELDS))
        depth += 1
    return picked


def ros_row(setup, sim_task, ledger_record, outcome):
    # type: (Dict, Optional[Dict], Optional[Dict], str) -> Dict
    """The row of a ROS run, with the keys compare_runs() matches and compares (energy: the sim's truth)."""
    nan = math.nan
    sim_task = sim_task or {}
    ledger_record = ledger_record or {}
    energy_j = sim_task.get('true_energy_j')
    energy_j = nan if energy_j is None else float(energy_j)
    row = collections.OrderedDict((name, setup[name]) for name in SETUP_FIELDS)
    row.update([
        ('outcome', outcome), ('succeeded', outcome == 'succeeded'),
        ('duration_s', float(sim_task.get('duration_s', nan))), ('energy_j', energy_j),
        ('metered_energy_j', float(ledger_record['energy_j']) if ledger_record.get('energy_j') is not None else nan),
        ('ebu', energy_j / float(setup['budget_j']) if float(setup['budget_j']) > 0 else nan),
        ('distance_m', float(sim_task.get('distance_m', nan))),
        ('decisions', len(ledger_record.get('decisions') or [])),
        ('plans', sim_task.get('plan_version')),
    ])
    return row


def check_records(setup, sim_task, ledger_record):
    # type: (Dict, Optional[Dict], Optional[Dict]) -> None
    """RuntimeError when a ROS run cannot stand for its setup: the sim's task summary or pecc_node's ledger
    line never came, or the sim drove another route or seed (e.g. /sim_agr/seed not read at the goal).
    Compared anyway, such a run would be a silent nan or a twin of another run."""
    if sim_task is None:
        raise RuntimeError('no task summary from sim_agr (~last_task) for %s seed %s' % (setup['route'], setup['seed']))
    if ledger_record is None:
        raise RuntimeError('no ledger line from pecc_node for %s seed %s' % (setup['route'], setup['seed']))
    driven = (sim_task.get('route'), sim_task.get('seed'))
    if driven != (setup['route'], int(setup['seed'])):
        raise RuntimeError('sim_agr drove route %s seed %s for the setup %s seed %s'
                           % (driven + (setup['route'], setup['seed'])))


# ---------------------------------------------------------------------------------------- the ROS graph
class RosGraph(object):
    """sim_agr + pecc_node under a roslaunch (and master) of their own, on a free port."""

    def __init__(self, profile_path, speedup=DEFAULT_SPEEDUP, work_dir=None, port=None):
        self.port = port or free_port()
        self.work_dir = os.path.abspath(work_dir or tempfile.mkdtemp(prefix='pecc_ros_eval_'))
        if not os.path.isdir(self.work_dir):
            os.makedirs(self.work_dir)
        self.ledger_path = os.path.join(self.work_dir, 'pecc_ledger.jsonl')
        self.master_uri = 'http://localhost:%d' % self.port
        self._command = ['roslaunch', '-p', str(self.port), 'pecc_ros1', 'sim_demo.launch', 'demo_client:=false',
                         'latency_monitor:=false', 'output:=log', 'speedup:=%g' % speedup,
                         'profile:=%s' % os.path.abspath(profile_path), 'work_dir:=%s' % self.work_dir]
        self._process = None  # type: Optional[subprocess.Popen]
        self._log = None

    def start(self):
        env = dict(os.environ, ROS_MASTER_URI=self.master_uri)
        self._log = open(os.path.join(self.work_dir, 'roslaunch.log'), 'w')
        self._process = subprocess.Popen(self._command, env=env, stdout=self._log, stderr=subprocess.STDOUT,
                                         preexec_fn=os.setsid)
        return self

    def stop(self, timeout_s=20.0):
        if self._process is None or self._process.poll() is not None:
            return
        os.killpg(self._process.pid, signal.SIGINT)   # roslaunch shuts its nodes down on SIGINT
        try:
            self._process.wait(timeout_s)
        except subprocess.TimeoutExpired:
            os.killpg(self._process.pid, signal.SIGKILL)
            self._process.wait()
        self._log.close()

    def check_alive(self):
        if self._process is not None and self._process.poll() is not None:
            raise RuntimeError('roslaunch exited with %s; see %s/roslaunch.log' % (self._process.returncode,
                                                                                 self.work_dir))


class RosTaskDriver(object):
    """Runs one setup at a time on a running RosGraph (the process becomes a ROS node of its master)."""

    def __init__(self, graph, delta_s=10.0, omega=1.0, goal_timeout_s=1200.0, connect_timeout_s=60.0):
        os.environ['ROS_MASTER_URI'] = graph.master_uri
        import actionlib
        import rospy
        from dynamic_reconfigure.client import Client
        from move_base_msgs.msg import MoveBaseAction
        from std_msgs.msg import String
        from pecc_ros1.ros.sim.demo_client import wait_until_metering
        from pecc_ros1.srv import SetBudget
        self._rospy = rospy
        self.graph = graph
        self.delta_s = float(delta_s)
        self.omega = float(omega)
        self.goal_timeout_s = float(goal_timeout_s)
        rospy.init_node(NODE_NAME, anonymous=True, disable_signals=True)
        self._lock = threading.Lock()
        self._tasks = {}  # type: Dict[str, Dict]
        rospy.Subscriber('/sim_agr/last_task', String, self._on_task, queue_size=5)
        deadline = time.monotonic() + connect_timeout_s
        while rospy.get_time() <= 0.0:
            graph.check_alive()
            if time.monotonic() > deadline:
                raise RuntimeError('no sim clock within %.0f s' % connect_timeout_s)
            time.sleep(0.1)
        self.move_base = actionlib.ActionClient('move_base', MoveBaseAction)
        if not self.move_base.wait_for_server(rospy.Duration(connect_timeout_s)):
            raise RuntimeError('move_base action server not found')
        rospy.wait_for_service('/pecc/set_budget', timeout=connect_timeout_s)
        self.set_budget = rospy.ServiceProxy('/pecc/set_budget', SetBudget)
        self.pecc = Client('/pecc', timeout=connect_timeout_s)
        wait_until_metering('/pecc', connect_timeout_s)

    def _on_task(self, message):
        task = json.loads(message.data)
        with self._lock:
            self._tasks[task['task_id']] = task

    def run(self, setup):
        # type: (Dict) -> Dict
        from actionlib_msgs.msg import GoalStatus
        from move_base_msgs.msg import MoveBaseGoal
        from pecc_ros1.ros.sim.demo_client import read_ledger_record, send_goal_and_wait
        from pecc_ros1.sim.routes import get_route
        rospy = self._rospy
        rospy.set_param('/sim_agr/seed', int(setup['seed']))
        self.pecc.update_configuration({'mode': setup['mode'], 'rd_des': float(setup['rd_des_m']),
                                        'omega': self.omega, 'delta': self.delta_s})
        response = self.set_budget(float(setup['budget_j']))
        if not response.success:
            raise RuntimeError('set_budget: %s' % response.message)
        goal = MoveBaseGoal()
        goal.target_pose.header.frame_id = 'map'
        goal.target_pose.header.stamp = rospy.Time.now()
        goal.target_pose.pose.position.x, goal.target_pose.pose.position.y = \
            get_route(setup['route']).waypoints_xy_m[-1]
        goal.target_pose.pose.orientation.w = 1.0
        goal_id, state, _finished = send_goal_and_wait(self.move_base, goal, self.goal_timeout_s)
        outcome = 'succeeded' if state == GoalStatus.SUCCEEDED else 'state %d' % state
        deadline = time.monotonic() + 15.0
        sim_task = ledger = None
        while time.monotonic() < deadline and (sim_task is None or ledger is None):
            with self._lock:
                sim_task = self._tasks.get(goal_id)
            ledger = read_ledger_record(self.graph.ledger_path, goal_id)
            time.sleep(0.1)
        check_records(setup, sim_task, ledger)
        return ros_row(setup, sim_task, ledger, outcome)


def _log_to_stderr(text):
    # type: (str) -> None
    sys.stderr.write(text + '\n')


def run_setups_through_ros(setups, profile_path, speedup=DEFAULT_SPEEDUP, delta_s=10.0, omega=1.0,
                           work_dir=None, log=None):
    # type: (Sequence[Dict], str, float, float, float, Optional[str], LogFunction) -> List[Dict]
    """Each setup (SETUP_FIELDS) driven through one sim_agr + pecc_node graph; its ROS row (ros_row)."""
    log = log or _log_to_stderr
    graph = RosGraph(profile_path, speedup, work_dir).start()
    rows = []
    try:
        driver = RosTaskDriver(graph, delta_s=delta_s, omega=omega)
        for index, setup in enumerate(setups):
            started = time.monotonic()
            row = driver.run(setup)
            rows.append(row)
            log('ros_eval: %d/%d %s %s seed %s RD %.2f %s budget: %s, %.1f s, %.1f J (%.1f s wall)' % (
                index + 1, len(setups), setup['controller'], setup['route'], setup['seed'], setup['rd_des_m'],
                setup['budget_level'], row['outcome'], row['duration_s'], row['energy_j'],
                time.monotonic() - started))
    finally:
        graph.stop()
    return rows


def compare_through_ros(in_process_rows, count, profile_path, speedup=DEFAULT_SPEEDUP, delta_s=10.0, omega=1.0,
                        work_dir=None, log=None):
    # type: (Sequence[Dict], int, str, float, float, float, Optional[str], LogFunction) -> Tuple[Dict, List[Dict]]
    """Replay count of the in-process setups through ROS: (compare_runs() of the two, the ROS rows)."""
    setups = pick_setups(in_process_rows, count)
    ros_rows = run_setups_through_ros(setups, profile_path, speedup, delta_s, omega, work_dir, log)
    return compare_runs(in_process_rows, ros_rows), ros_rows


# ---------------------------------------------------------------------------------------- CLI
def build_parser():
    parser = argparse.ArgumentParser(prog='ros_eval', description=__doc__.split('\n')[0])
    parser.add_argument('--out', required=True, help='output directory: ros_compare.json, ros_compare.md')
    parser.add_argument('--routes', nargs='+', default=['RS'])
    parser.add_argument('--rd-des', nargs='+', type=float, default=[0.5])
    parser.add_argument('--budget-factors', nargs='+', type=float, default=[1.15])
    parser.add_argument('--seeds', type=int, default=2)
    parser.add_argument('--controllers', nargs='+', default=['ee', 'pecc0', 'pecc_cal'])
    parser.add_argument('--setups', type=int, default=4, help='how many in-process setups to replay through ROS')
    parser.add_argument('--speedup', type=float, default=DEFAULT_SPEEDUP)
    parser.add_argument('--delta', type=float, default=10.0)
    parser.add_argument('--profile', default=None, help='profile CSV (default: the reference profile)')
    parser.add_argument('--jobs', type=int, default=1)
    return parser


def main(argv=None):
    from pecc_ros1.evaluation import grid
    from pecc_ros1.profile import Profile, default_profile_path
    args = build_parser().parse_args(argv)
    profile_path = args.profile or default_profile_path()
    spec = grid.GridSpec(routes=args.routes, rd_des_m=args.rd_des, budget_factors=args.budget_factors,
                         seeds=args.seeds, controllers=args.controllers, delta_s=args.delta)
    result = grid.run_grid(spec, Profile.from_csv(profile_path), jobs=args.jobs)
    if not os.path.isdir(args.out):
        os.makedirs(args.out)
    comparison, ros_rows = compare_through_ros(result.rows, args.setups, profile_path, args.speedup, args.delta,
                                               work_dir=os.path.join(args.out, 'ros_graph'))
    with open(os.path.join(args.out, 'ros_compare.json'), 'w') as handle:
        json.dump({'comparison': comparison, 'ros_rows': ros_rows}, handle, indent=1, sort_keys=True)
    markdown = comparison_markdown(comparison)
    with open(os.path.join(args.out, 'ros_compare.md'), 'w') as handle:
        handle.write('\n'.join(markdown) + '\n')
    sys.stdout.write('\n'.join(markdown) + '\n')
    return 0 if all(row['succeeded'] for row in ros_rows) else 1


if __name__ == '__main__':
    sys.exit(main())
