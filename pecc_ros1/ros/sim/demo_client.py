"""demo_client: drive one route once per controller through pecc_node and move_base, print them side by side.

For each controller (a pecc_node mode; EE first): set the mode and RD_des on pecc_node's
dynamic_reconfigure server, set the task's budget (pecc_node's ~set_budget service), send the route's
goal to move_base, wait for the result, then collect the run: pecc_node's ledger line (measured energy,
budget, EBU, decisions), the simulator's ~last_task (true energy) and, when latency_monitor runs, the
e2e latency and observed reaction distance of the run's planning cycles. Without a given ~budget, the
PECC runs get budget_factor x the energy the EE run used, and EE's EBU is computed against that budget
too (as in the paper, where EE and PECC share a budget).

ROS API
  Action client  move_base (move_base_msgs/MoveBaseAction)
  Service client <pecc_node>/set_budget (pecc_ros1/SetBudget); dynamic_reconfigure <pecc_node>;
                 ~reset_service (std_srvs/Trigger), when set
  Subscribed     <sim_node>/last_task (std_msgs/String, JSON); /latency_monitor/latency_s and
                 /latency_monitor/observed_rd_m (std_msgs/Float64), when present
  Parameters     ~route (str, RS), ~controllers (str 'ee pecc_cal' or list), ~budget (float J, 0 = from
                 EE), ~budget_factor (1.15), ~rd_des (m, 0.5), ~pecc_node (/pecc), ~sim_node (/sim_agr),
                 ~ledger_path (pecc_node's ~ledger_path), ~goal_timeout_s (sim s, 900),
                 ~connect_timeout_s (wall s, 60), ~summary_path ('' = none: JSON of the
                 runs, the budget and how it was set, and the printed table, written once all runs are done),
                 ~reset_service ('' = none; under the real move_base sim_agr's ~reset, called before each
                 run: the robot back at the route's start, move_base's costmaps cleared)
The table functions are ROS-free (unit-tested); rospy and friends are imported by the client only.
"""
import json
import math
import os
import sys
import threading
import time
from typing import Dict, List, Optional, Sequence

EE = 'ee'
NODE_NAME = 'demo_client'


# ---------------------------------------------------------------------------------------- ROS-free
def parse_controllers(value):
    # type: (object) -> List[str]
    """~controllers: 'ee pecc_cal', 'ee,pecc0' or a list; EE must come first when the budget comes from it."""
    if isinstance(value, (list, tuple)):
        names = [str(item).strip() for item in value]
    else:
        names = str(value).replace(',', ' ').split()
    names = [name for name in names if name]
    if not names:
        raise ValueError('~controllers: no controller given (e.g. "ee pecc_cal")')
    return names


def read_ledger_record(path, task_id):
    # type: (str, str) -> Optional[Dict]
    """The ledger line of task_id (the last one, if repeated), None when absent; broken lines are skipped."""
    if not os.path.exists(path):
        return None
    found = None
    with open(path) as handle:
        for line in handle:
            try:
                record = json.loads(line)
            except ValueError:
                continue
            if isinstance(record, dict) and record.get('task_id') == task_id:
                found = record
    return found


def decision_pairs(ledger_record):
    # type: (Optional[Dict]) -> List[tuple]
    """The (f_hz, s_max_mps) of each decision of a ledger record, in order."""
    decisions = (ledger_record or {}).get('decisions') or []
    return [(float(d['f_hz']), float(d['s_max_mps'])) for d in decisions if 'f_hz' in d and 's_max_mps' in d]


def _mean(values):
    return sum(values) / len(values) if values else math.nan


def _field(record, key):
    # type: (Optional[Dict], str) -> float
    """record[key] as a float; nan when the record or the value is missing (a JSON null)."""
    value = (record or {}).get(key)
    return math.nan if value is None else float(value)


def make_run(controller, goal_id, outcome, ledger_record, sim_task, latencies_s, observed_rd_m):
    # type: (str, str, str, Optional[Dict], Optional[Dict], Sequence[float], Sequence[float]) -> Dict
    """One run's row: what pecc_node measured (ledger), the simulator's ground truth, the observed latency."""
    duration_s = _field(ledger_record, 'duration_s')
    return {
        'controller': controller, 'goal_id': goal_id, 'outcome': outcome,
        'duration_s': duration_s if math.isfinite(duration_s) else _field(sim_task, 'duration_s'),
        'energy_j': _field(ledger_record, 'energy_j'),
        'true_energy_j': _field(sim_task, 'true_energy_j'),
        'ledger_budget_j': _field(ledger_record, 'budget_j'),
        'pairs': decision_pairs(ledger_record),
        'distance_m': _field(sim_task, 'distance_m'),
        'plan_version': (sim_task or {}).get('plan_version'),
        'latency_mean_s': _mean(list(latencies_s)),
        'observed_rd_max_m': max(observed_rd_m) if observed_rd_m else math.nan,
    }


def _pairs_text(pairs, limit=4):
    # type: (Sequence[tuple], int) -> str
    if not pairs:
        return '-'
    shown = ['%.2f/%.2f' % (f_hz / 1e9, s_mps) for f_hz, s_mps in pairs[:limit]]
    if len(pairs) > limit:
        shown.append('... %.2f/%.2f' % (pairs[-1][0] / 1e9, pairs[-1][1]))
    return ' '.join(shown)


def _number(value, digits):
    return ('%.*f' % (digits, value)) if isinstance(value, float) and math.isfinite(value) else '-'


def summary_table(runs, budget_j, reference=EE):
    # type: (Sequence[Dict], float, str) -> List[str]
    """The side-by-side table: per run travel time, RTT (EE time / its time), energy measured by pecc_node
    and the sim's truth, the common budget and EBU = energy / budget, decisions and the pairs chosen."""
    reference_time = next((run['duration_s'] for run in runs if run['controller'] == reference
                           and run['outcome'] == 'succeeded'), math.nan)
    header = ('controller', 'result', 'time [s]', 'RTT', 'energy [J]', 'true [J]', 'budget [J]', 'EBU',
              'decisions', 'pairs f [GHz]/s_max [m/s]', 'latency [s]', 'RD obs. max [m]')
    rows = [header]
    for run in runs:
        ebu = run['energy_j'] / budget_j if budget_j > 0 and math.isfinite(run['energy_j']) else math.nan
        rtt = reference_time / run['duration_s'] if run['duration_s'] > 0 else math.nan
        rows.append((run['controller'], run['outcome'], _number(run['duration_s'], 1), _number(rtt, 3),
                     _number(run['energy_j'], 1), _number(run['true_energy_j'], 1), _number(budget_j, 1),
                     _number(ebu, 3), str(len(run['pairs'])), _pairs_text(run['pairs']),
                     _number(run['latency_mean_s'], 3), _number(run['observed_rd_max_m'], 2)))
    widths = [max(len(row[column]) for row in rows) for column in range(len(header))]
    lines = []
    for index, row in enumerate(rows):
        lines.append('  '.join(cell.ljust(width) if column in (0, 1, 9) else cell.rjust(width)
                               for column, (cell, width) in enumerate(zip(row, widths))).rstrip())
        if index == 0:
            lines.append('  '.join('-' * width for width in widths))
    return lines


def write_summary(path, document):
    # type: (str, Dict) -> None
    """document as JSON at path, whole or not at all (written beside it, then renamed): whoever waits for
    the file never reads half of it."""
    partial = path + '.partial'
    with open(partial, 'w') as handle:
        json.dump(document, handle, indent=1, sort_keys=True, allow_nan=True)
    os.rename(partial, path)


# ---------------------------------------------------------------------------------------- ROS helpers
def wait_until_metering(node_name, timeout_s=30.0, settle_s=1.0):
    """Wait until node_name (pecc_node) meters every rail of its ~rails and hears move_base's action
    status, then settle_s of sim time.

    Subscribed at the master is not yet connected: a busy publisher may accept a connection seconds
    later, and a task started before would miss energy. So after the subscriptions are registered it
    waits for the node's "Power rails" diagnostic to be OK (every rail fresh), and for the publishers of
    the action's status and result to list node_name among their connections (a goal accepted before
    would start the task late: its first seconds unmetered)."""
    import rosgraph
    import rospy
    from diagnostic_msgs.msg import DiagnosticArray
    rails = rospy.get_param(node_name + '/rails', [])
    topics = [rospy.resolve_name(str(rail.get('topic', rail.get('name', '')))) for rail in rails]
    master = rosgraph.Master(rospy.get_name())
    deadline = time.monotonic() + timeout_s
    while True:
        subscribers = dict((topic, nodes) for topic, nodes in master.getSystemState()[1])
        missing = [topic for topic in topics if node_name not in subscribers.get(topic, [])]
        if not missing:
            break
        if time.monotonic() > deadline or rospy.is_shutdown():
            raise RuntimeError('%s does not subscribe to %s' % (node_name, ', '.join(missing)))
        time.sleep(0.1)
    rails_status = '%s: Power rails' % node_name.strip('/')
    while not rospy.is_shutdown():
        if time.monotonic() > deadline:
            raise RuntimeError('%s never reported every rail fresh' % node_name)
        try:
            array = rospy.wait_for_message('/diagnostics', DiagnosticArray, timeout=5.0)
        except rospy.ROSException:
            continue
        if any(status.name == rails_status and status.level == 0 for status in array.status):
            break
    wait_until_connected(master, node_name, _action_topics(master, node_name), deadline)
    end_s = rospy.get_time() + settle_s
    while rospy.get_time() < end_s and time.monotonic() < deadline + 10.0 and not rospy.is_shutdown():
        time.sleep(0.02)


ACTION_STATUS_TYPE = 'actionlib_msgs/GoalStatusArray'
ACTION_RESULT_SUFFIX = 'ActionResult'


def _action_topics(master, node_name):
    """The action status and result topics node_name subscribes to."""
    types = dict(master.getTopicTypes())
    subscribed = [topic for topic, nodes in master.getSystemState()[1] if node_name in nodes]
    return [topic for topic in subscribed
            if types.get(topic) == ACTION_STATUS_TYPE or types.get(topic, '').endswith(ACTION_RESULT_SUFFIX)]


def wait_until_connected(master, subscriber_name, topics, deadline):
    """Until every publisher of each topic lists subscriber_name among its connections (getBusInfo), or
    time.monotonic() passes deadline (RuntimeError)."""
    import rospy
    while True:
        publishers = dict(master.getSystemState()[0])
        missing = [topic for topic in topics
                   if not _publishers_connected(master, publishers.get(topic, []), topic, subscriber_name)]
        if not missing:
            return
        if time.monotonic() > deadline or rospy.is_shutdown():
            raise RuntimeError('the publishers of %s have not connected %s' % (', '.join(missing), subscriber_name))
        time.sleep(0.1)


def _publishers_connected(master, publishers, topic, subscriber_name):
    from xmlrpc.client import ServerProxy
    import rospy
    for publisher in publishers:
        try:
            _code, _message, connections = ServerProxy(master.lookupNode(publisher)).getBusInfo(rospy.get_name())
        except Exception:  # noqa: BLE001 - a publisher going away or not answering: not connected yet
            return False
        # getBusInfo rows: (id, the other end's caller id, direction, transport, topic, connected, info)
        if not any(row[4] == topic and row[1] == subscriber_name and row[2] == 'o' for row in connections):
            return False
    return bool(publishers)


def send_goal_and_wait(action_client, goal, timeout_s):
    """Send goal on an actionlib.ActionClient and wait for its end (timeout_s of ROS time: cancelled then).

    Returns (goal id, final GoalStatus status, finished in time). A plain ActionClient, not the simple
    one: a server that accepts at once (sim_agr does) can report the goal's transition before
    SimpleActionClient.send_goal() has stored its handle, which it logs as an error."""
    import rospy
    from actionlib import CommState
    done = threading.Event()

    def on_transition(handle):
        if handle.get_comm_state() == CommState.DONE:
            done.set()
    handle = action_client.send_goal(goal, on_transition)
    goal_id = handle.comm_state_machine.action_goal.goal_id.id
    deadline_s = rospy.get_time() + timeout_s
    while not done.wait(0.05):
        if rospy.is_shutdown():
            break
        if rospy.get_time() > deadline_s:
            handle.cancel()
            done.wait(10.0)
            return goal_id, handle.get_goal_status(), False
    return goal_id, handle.get_goal_status(), True


# ---------------------------------------------------------------------------------------- the client
class DemoClient(object):
    def __init__(self):
        import actionlib
        import rospy
        from dynamic_reconfigure.client import Client
        from move_base_msgs.msg import MoveBaseAction
        from std_msgs.msg import Float64, String
        from pecc_ros1.srv import SetBudget
        self._rospy = rospy
        self.route = str(rospy.get_param('~route', 'RS'))
        self.controllers = parse_controllers(rospy.get_param('~controllers', 'ee pecc_cal'))
        self.budget_j = float(rospy.get_param('~budget', 0.0))
        self.budget_from_ee = self.budget_j <= 0.0
        self.budget_factor = float(rospy.get_param('~budget_factor', 1.15))
        self.rd_des_m = float(rospy.get_param('~rd_des', 0.5))
        pecc = rospy.get_param('~pecc_node', '/pecc').rstrip('/')
        sim_node = rospy.get_param('~sim_node', '/sim_agr').rstrip('/')
        self.ledger_path = str(rospy.get_param('~ledger_path', ''))
        self.goal_timeout_s = float(rospy.get_param('~goal_timeout_s', 900.0))
        connect_timeout_s = float(rospy.get_param('~connect_timeout_s', 60.0))
        self.summary_path = str(rospy.get_param('~summary_path', ''))
        self.reset_service = str(rospy.get_param('~reset_service', ''))
        if self.budget_j <= 0.0 and self.controllers[0] != EE:
            raise ValueError('~controllers: with no ~budget the budget comes from the EE run, so ee must come '
                             'first (got %s)' % ' '.join(self.controllers))
        if not self.ledger_path:
            raise ValueError('~ledger_path: pecc_node\'s ledger is needed (its ~ledger_path)')
        from pecc_ros1.sim.routes import get_route
        self.goal_xy = tuple(float(v) for v in get_route(self.route).waypoints_xy_m[-1])
        self._lock = threading.Lock()
        self._sim_tasks = {}  # type: Dict[str, Dict]
        self._latencies_s = []  # type: List[float]
        self._rd_m = []  # type: List[float]
        rospy.Subscriber(sim_node + '/last_task', String, self._on_sim_task, queue_size=5)
        rospy.Subscriber('/latency_monitor/latency_s', Float64, self._collect(self._latencies_s), queue_size=50)
        rospy.Subscriber('/latency_monitor/observed_rd_m', Float64, self._collect(self._rd_m), queue_size=50)
        self._say('waiting for the sim clock, move_base and %s (up to %.0f s)' % (pecc, connect_timeout_s))
        deadline = time.monotonic() + connect_timeout_s
        while rospy.get_time() <= 0.0 and time.monotonic() < deadline and not rospy.is_shutdown():
            time.sleep(0.05)
        self.move_base = actionlib.ActionClient('move_base', MoveBaseAction)
        if not self.move_base.wait_for_server(rospy.Duration(connect_timeout_s)):
            raise RuntimeError('move_base action server not found')
        if self.reset_service:
            from std_srvs.srv import Trigger
            rospy.wait_for_service(self.reset_service, timeout=connect_timeout_s)
            self.reset = rospy.ServiceProxy(self.reset_service, Trigger)
        rospy.wait_for_service(pecc + '/set_budget', timeout=connect_timeout_s)
        self.set_budget = rospy.ServiceProxy(pecc + '/set_budget', SetBudget)
        self.pecc = Client(pecc, timeout=connect_timeout_s)
        wait_until_metering(pecc, connect_timeout_s)

    def _say(self, text):
        self._rospy.loginfo('[demo] %s', text)

    def _on_sim_task(self, message):
        try:
            task = json.loads(message.data)
        except ValueError:
            return
        with self._lock:
            self._sim_tasks[task.get('task_id')] = task

    def _collect(self, values):
        def callback(message):
            with self._lock:
                values.append(float(message.data))
        return callback

    def run(self):
        # type: () -> int
        runs = []
        for controller in self.controllers:
            if self._rospy.is_shutdown():  # Ctrl-C or the launch ending: report what was driven
                break
            run = self.drive(controller)
            runs.append(run)
            if controller == EE and self.budget_j <= 0.0:
                if not math.isfinite(run['energy_j']):
                    self._say('the EE run gave no energy: cannot derive the budget; stopping')
                    break
                self.budget_j = self.budget_factor * run['energy_j']
                self._say('budget for the PECC runs: %.1f J (%.2f x EE\'s %.1f J)'
                          % (self.budget_j, self.budget_factor, run['energy_j']))
        self.report(runs)
        return 0 if runs and all(run['outcome'] == 'succeeded' for run in runs) else 1

    def drive(self, controller):
        # type: (str) -> Dict
        from actionlib_msgs.msg import GoalStatus
        from move_base_msgs.msg import MoveBaseGoal
        rospy = self._rospy
        if self.reset_service:   # under the real move_base: the robot drives back to no start by itself
            response = self.reset()
            if not response.success:
                raise RuntimeError('%s refused: %s' % (self.reset_service, response.message))
            self._say('reset: %s' % response.message)
        self.pecc.update_configuration({'mode': controller, 'rd_des': self.rd_des_m})
        if controller != EE or self.budget_j > 0.0:
            response = self.set_budget(self.budget_j)
            if not response.success:
                raise RuntimeError('set_budget refused: %s' % response.message)
        goal = MoveBaseGoal()
        goal.target_pose.header.frame_id = 'map'
        goal.target_pose.header.stamp = rospy.Time.now()
        goal.target_pose.pose.position.x, goal.target_pose.pose.position.y = self.goal_xy
        goal.target_pose.pose.orientation.w = 1.0
        with self._lock:
            del self._latencies_s[:]
            del self._rd_m[:]
        started_wall = time.monotonic()
        self._say('%s: driving route %s to (%.1f, %.1f)%s' % (controller, self.route, self.goal_xy[0],
                                                             self.goal_xy[1], '' if controller == EE and
                                                             self.budget_j <= 0 else ', budget %.1f J' % self.budget_j))
        goal_id, state, finished = send_goal_and_wait(self.move_base, goal, self.goal_timeout_s)
        outcome = {GoalStatus.SUCCEEDED: 'succeeded', GoalStatus.ABORTED: 'aborted',
                   GoalStatus.PREEMPTED: 'preempted'}.get(state, 'state %d' % state)
        if not finished:
            outcome = 'timed out'
        elif outcome.startswith('state') and rospy.is_shutdown():
            outcome = 'interrupted'   # Ctrl-C or the launch ending before the goal did
        ledger, sim_task = self._wait_for_records(goal_id)
        with self._lock:
            run = make_run(controller, goal_id, outcome, ledger, sim_task, self._latencies_s, self._rd_m)
        self._say('%s: %s in %.1f s of sim time (%.1f s wall), %s J measured, %s J true'
                  % (controller, outcome, run['duration_s'], time.monotonic() - started_wall,
                     _number(run['energy_j'], 1), _number(run['true_energy_j'], 1)))
        return run

    def _wait_for_records(self, goal_id, timeout_s=10.0):
        """pecc_node's ledger line and the sim's task summary of goal_id (None for what does not come)."""
        deadline = time.monotonic() + timeout_s
        ledger = sim_task = None
        while time.monotonic() < deadline and not self._rospy.is_shutdown():
            ledger = read_ledger_record(self.ledger_path, goal_id)
            with self._lock:
                sim_task = self._sim_tasks.get(goal_id)
            if ledger is not None and sim_task is not None:
                break
            time.sleep(0.1)
        if ledger is None:
            self._say('no ledger line for %s in %s' % (goal_id, self.ledger_path))
        return ledger, sim_task

    def report(self, runs):
        origin = ' (%.2f x the EE run\'s energy)' % self.budget_factor if self.budget_from_ee else ''
        lines = ['', 'PECC on the simulated AGR: route %s, RD_des %.2f m, budget %.1f J%s'
                 % (self.route, self.rd_des_m, self.budget_j, origin)]
        table = summary_table(runs, self.budget_j)
        lines += table
        lines += ['', 'energy: measured by pecc_node from the rails (ledger %s); true: the simulator\'s ground '
                      'truth. RTT = EE travel time / travel time; EBU = energy / budget.' % self.ledger_path, '']
        sys.stdout.write('\n'.join(lines) + '\n')
        sys.stdout.flush()
        if self.summary_path:
            write_summary(self.summary_path, {
                'route': self.route, 'rd_des_m': self.rd_des_m, 'budget_j': self.budget_j,
                'budget_from_ee': self.budget_from_ee, 'budget_factor': self.budget_factor,
                'controllers': self.controllers, 'table': table,
                'runs': [dict(run, pairs=[list(pair) for pair in run['pairs']]) for run in runs]})


def main():
    import rospy
    from dynamic_reconfigure import DynamicReconfigureCallbackException
    rospy.init_node(NODE_NAME)
    try:
        client = DemoClient()
        status = client.run()
    except (ValueError, RuntimeError, rospy.ROSException, DynamicReconfigureCallbackException) as error:
        # rospy.ROSException covers a service call that failed; dynamic_reconfigure raises its own
        rospy.logfatal('demo_client: %s: %s', type(error).__name__, error)
        status = 1
    rospy.signal_shutdown('demo finished')
    return status
