"""Fixtures of the pecc_node rostests: the world around the node, faked with real ROS plumbing.

- processes: pecc_node and the DWA stand-in as child processes (so a test can start, kill and restart
  them and read their exit status), with their private parameters set on the rostest master;
- FakeMoveBase: move_base's action topics (status array at 10 Hz, results, goals);
- RailPublisher: power rails (std_msgs/Float32, Float64, sensor_msgs/BatteryState) at 20 Hz;
- PosePublisher: the robot pose as tf map->base_link and/or /move_base/feedback base_position;
- Observer: the latest /pecc/status, /diagnostics by name, /rosout lines of the node, DWA's config.
"""
import atexit
import http.client
import json
import math
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
import xmlrpc.client

import rosgraph
import rospkg
import rospy
from actionlib_msgs.msg import GoalID, GoalStatus, GoalStatusArray
from diagnostic_msgs.msg import DiagnosticArray
from dynamic_reconfigure.msg import Config as ConfigMsg
from geometry_msgs.msg import PoseStamped, TransformStamped
from move_base_msgs.msg import MoveBaseActionFeedback, MoveBaseActionGoal, MoveBaseActionResult
from nav_msgs.msg import Path
from rosgraph_msgs.msg import Log
from sensor_msgs.msg import BatteryState
from std_msgs.msg import Float32, Float64

from pecc_ros1.testing.fake_sysfs import make_xavier_cpufreq_tree
from pecc_ros1.ledger import read_ledger
from pecc_ros1.profile import Profile
from pecc_ros1.ros.tools.processes import stop_process
# test/ holds the profile pytest uses too (one definition of it).
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.realpath(__file__))))
from closed_form_profile import closed_form_profile  # noqa: E402
from waiting import wait_for  # noqa: F401  (fx.wait_for in the tests)

PACKAGE_DIR = rospkg.RosPack().get_path('pecc_ros1')
DWA_NS = '/move_base/DWAPlannerROS'
NODE = '/pecc'
RAILS = [{'name': 'cpu', 'topic': '/power/cpu', 'type': 'Float32'},
         {'name': 'gpu', 'topic': '/power/gpu', 'type': 'Float64'},
         {'name': 'battery', 'topic': '/power/battery', 'type': 'BatteryState'}]
RAIL_POWER_W = {'cpu': 10.0, 'gpu': 5.0, 'battery': 6.0}  # battery: 12 V x -0.5 A
TOTAL_POWER_W = sum(RAIL_POWER_W.values())
POLICIES = ('policy0', 'policy2', 'policy4', 'policy6')

# The tests' own closed-form profile (test/closed_form_profile.py), as the CSV pecc_node loads.
_PROFILE_DIR = tempfile.mkdtemp(prefix='pecc_rostest_profile_')
atexit.register(shutil.rmtree, _PROFILE_DIR, True)
PROFILE_PATH = os.path.join(_PROFILE_DIR, 'profile.csv')
closed_form_profile('pecc rostest profile').write_csv(PROFILE_PATH)


def profile():
    return Profile.from_csv(PROFILE_PATH)


# ---------------------------------------------------------------------- processes
def _script(name):
    """A node's executable (nodes/) or an offline tool (scripts/)."""
    for folder in ('nodes', 'scripts'):
        path = os.path.join(PACKAGE_DIR, folder, name)
        if os.path.exists(path):
            return path
    raise AssertionError('no %s in %s/nodes or %s/scripts' % (name, PACKAGE_DIR, PACKAGE_DIR))


LOG_DIR = os.path.join(rospkg.get_log_dir(), 'pecc_rostest')  # cleaned by `rosclean purge`


class Process(object):
    """A child process running one of the package's scripts; its output is kept in a file (LOG_DIR).

    node: its ROS name, for a node whose registration the master must forget when it is killed (uri: its
    XML-RPC URI, once the master has listed it with this process's pid)."""

    def __init__(self, script, args=(), log_dir=LOG_DIR, node=None):
        if not os.path.isdir(log_dir):
            os.makedirs(log_dir)
        self.log_path = tempfile.mktemp(prefix='%s-' % script, suffix='.log', dir=log_dir)
        self._log = open(self.log_path, 'w')
        self.node = node
        self.uri = None
        self.popen = subprocess.Popen([sys.executable, _script(script)] + list(args), stdout=self._log,
                                      stderr=subprocess.STDOUT, env=dict(os.environ))

    def signal(self, signum):
        self.popen.send_signal(signum)

    def wait(self, timeout_s):
        try:
            return self.popen.wait(timeout_s)
        except subprocess.TimeoutExpired:
            return None

    def kill(self, timeout_s=10.0):
        """SIGKILL; once the process has ended (None if it does not within timeout_s), the master forgets
        its node (forget_killed_node). Returns the exit status."""
        if self.node and self.uri is None:
            self.uri = node_uri(self.node, self.popen.pid)
        self.popen.kill()
        status = self.wait(timeout_s)
        if status is not None:
            self._forget()
        return status

    def stop(self, timeout_s=10.0):
        """SIGINT, as roslaunch does; then SIGKILL if it does not end. Returns the exit status."""
        status = stop_process(self.popen, timeout_s)
        if status == -signal.SIGKILL:
            self._forget()
        self._log.close()
        return status

    def _forget(self):
        if self.node and self.uri:
            forget_killed_node(self.node, self.uri)

    def output(self):
        self._log.flush()
        with open(self.log_path) as stream:
            return stream.read()


def set_private_params(node, params):
    if rospy.has_param(node):
        rospy.delete_param(node)
    for key, value in params.items():
        rospy.set_param('%s/%s' % (node, key), value)


def start_dwa_standin(initial=None, namespace=DWA_NS):
    """A dwa_standin process; initial: DWA values it starts from (on the parameter server, like a YAML)."""
    if rospy.has_param(namespace):
        rospy.delete_param(namespace)
    for key, value in (initial or {}).items():
        rospy.set_param('%s/%s' % (namespace, key), value)
    process = Process('dwa_standin', ['__name:=dwa_standin'])
    wait_for(lambda: service_up(namespace + '/set_parameters'), 20.0, 'the DWA stand-in')
    return process


def service_up(name):
    try:
        rospy.wait_for_service(name, 0.2)
        return True
    except rospy.ROSException:
        return False


class _Timeout(xmlrpc.client.Transport):
    """A node's XML-RPC port may by now be another process's, which may never answer: 2 s at most."""

    def make_connection(self, host):
        connection = xmlrpc.client.Transport.make_connection(self, host)
        connection.timeout = 2.0
        return connection


def node_uri(name, pid):
    """The XML-RPC URI the master has for the node name, if the process answering there is pid; else None."""
    try:
        uri = rosgraph.Master('/pecc_test').lookupNode(name)
        code, _message, answer = xmlrpc.client.ServerProxy(uri, transport=_Timeout()).getPid('/pecc_test')
    except (rosgraph.MasterError, OSError, http.client.HTTPException, xmlrpc.client.Error):
        return None
    return uri if code == 1 and answer == pid else None


def forget_killed_node(name, uri):
    """Makes the master drop the registration of a node killed at uri, before another node of its name starts.

    A node killed with SIGKILL unregisters nothing: the master keeps its XML-RPC URI, and when the next
    node of that name registers, it sends that URI a shutdown ("new node registered with same name").
    By then the kernel may have given the port to another process: CI saw a restarted pecc_node of
    pecc_faults_state shut down so in init_node by pecc_kill's master (a rostest running in parallel, on a
    master of its own, whose killed /pecc had had that port). Forgotten now, the dead URI gets nothing more.

    The master drops every registration of a name when that name registers from another URI (sending the
    old one its shutdown at once, while the port is still free); a throwaway subscription from a URI
    nobody listens on does that, and unregistering it leaves no record of the name.
    """
    master = rosgraph.Master(name)
    try:
        if master.lookupNode(name) != uri:
            return  # forgotten already, or a newer node of that name's: not ours
    except rosgraph.MasterError:
        return
    nobody = 'http://127.0.0.1:1/'  # tcpmux's port: nothing listens there
    topic = name + '/forgotten_after_a_kill'
    master.registerSubscriber(topic, '*', nobody)
    master.unregisterSubscriber(topic, nobody)
    try:
        left = master.lookupNode(name)
    except rosgraph.MasterError:
        return
    if left in (uri, nobody):  # else a new node of that name (a respawn) has registered since: fine
        raise AssertionError('the master still lists %s, at %s' % (name, left))


def start_pecc_node(params, wait=True):
    """pecc_node with these private parameters (on /pecc); waits until the master lists this process as
    /pecc (a killed node's registration is gone: Process.kill) and its set_budget service answers."""
    set_private_params(NODE, params)
    process = Process('pecc_node', ['__name:=pecc'], node=NODE)

    def up():
        if process.popen.poll() is not None:
            return True
        process.uri = process.uri or node_uri(NODE, process.popen.pid)
        return process.uri and service_up(NODE + '/set_budget')
    if wait:
        wait_for(up, 30.0, 'pecc_node to start')
        if process.popen.poll() is not None:
            raise AssertionError('pecc_node exited with %s:\n%s' % (process.popen.returncode, process.output()))
    return process


def node_params(tmp_dir, **overrides):
    params = {'profile': PROFILE_PATH, 'rails': RAILS, 'ledger_path': os.path.join(tmp_dir, 'ledger.jsonl'),
              'state_path': os.path.join(tmp_dir, 'state.json'),
              'frequency_backend': 'none', 'control_rate_hz': 10.0, 'status_rate_hz': 5.0,
              'speed_timeout_s': 1.0, 'speed_retry_max_s': 1.0}
    params.update(overrides)
    return params


def shutdown_via_xmlrpc(node=NODE):
    """What `rosnode kill` does: ask the node's XML-RPC server to shut down.

    The node may go down before it answers; xmlrpc.client then retries once and finds nobody listening.
    Like rosnode, that counts as delivered: the caller checks that the process ended.
    """
    uri = rosgraph.Master('/pecc_test').lookupNode(node)
    try:
        xmlrpc.client.ServerProxy(uri).shutdown('/pecc_test', 'rosnode kill')
    except (OSError, http.client.HTTPException):
        pass


def dynparam(*args):
    """rosrun dynamic_reconfigure dynparam ARGS (the CLI a user types); returns (status, output)."""
    completed = subprocess.run(['rosrun', 'dynamic_reconfigure', 'dynparam'] + list(args), stdout=subprocess.PIPE,
                               stderr=subprocess.STDOUT, universal_newlines=True, timeout=30)
    return completed.returncode, completed.stdout


# ---------------------------------------------------------------------- hardware
def make_cpufreq_tree(tmp_dir):
    """A Xavier-like cpufreq tree (4 policies, schedutil) under tmp_dir; returns its cpu root."""
    return make_xavier_cpufreq_tree(os.path.join(tmp_dir, 'sys'))


def read_policy(cpu_root, policy, name):
    with open(os.path.join(cpu_root, 'cpufreq', policy, name)) as stream:
        return stream.read().strip()


def policy_files(cpu_root, name):
    return [read_policy(cpu_root, policy, name) for policy in POLICIES]


def khz(f_hz):
    return str(int(round(f_hz / 1e3)))


class ReadOnly(object):
    """A directory of the test's own made read-only by a bind mount on itself, as a disk remounted ro:
    every write under it fails with EROFS, root's too; clear() unmounts it (so does close_world).
    Needs root (CAP_SYS_ADMIN), as the rostests have."""

    mounted = []  # type: list  # every ReadOnly set and not yet cleared

    def __init__(self, path):
        self.path = path

    def set(self):
        for args in (['--bind', self.path, self.path], ['-o', 'remount,ro,bind', self.path]):
            completed = subprocess.run(['mount'] + args, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                       universal_newlines=True)
            if args[0] == '--bind' and completed.returncode == 0:
                ReadOnly.mounted.append(self)
            if completed.returncode != 0:
                self.clear()
                raise AssertionError('mount %s failed (the test needs root to make %s read-only): %s'
                                     % (' '.join(args), self.path, completed.stdout))

    def clear(self):
        if self in ReadOnly.mounted:
            subprocess.run(['umount', self.path], check=True)
            ReadOnly.mounted.remove(self)


def ledger(tmp_dir):
    path = os.path.join(tmp_dir, 'ledger.jsonl')
    return read_ledger(path) if os.path.exists(path) else []


# ---------------------------------------------------------------------- publishers
class Repeater(object):
    """Calls fn every period_s in a thread until stopped."""

    def __init__(self, period_s, fn):
        self._period_s = period_s
        self._fn = fn
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run)
        self._thread.daemon = True
        self._thread.start()

    def _run(self):
        while not self._stop.is_set() and not rospy.is_shutdown():
            self._fn()
            self._stop.wait(self._period_s)

    def stop(self):
        self._stop.set()
        self._thread.join(2.0)


class RailPublisher(object):
    """Publishes every rail at 20 Hz; pause(name) stops one, inject(name, values) sends extra samples."""

    def __init__(self, rails=RAILS, powers_w=RAIL_POWER_W):
        self.powers_w = dict(powers_w)
        self.paused = set()
        self._lock = threading.Lock()
        self._pubs = {}
        for rail in rails:
            cls = {'Float32': Float32, 'Float64': Float64, 'BatteryState': BatteryState}[rail['type']]
            self._pubs[rail['name']] = (rospy.Publisher(rail['topic'], cls, queue_size=100), rail['type'])
        wait_for(lambda: all(pub.get_num_connections() > 0 for pub, _ in self._pubs.values()), 15.0,
                 'pecc_node to subscribe to the rails')
        self._repeater = Repeater(0.05, self._publish_all)

    def _message(self, kind, power_w, stamp=None):
        if kind == 'BatteryState':
            msg = BatteryState()
            msg.header.stamp = stamp if stamp is not None else rospy.Time.now()
            msg.voltage = 12.0
            msg.current = -power_w / 12.0
            return msg
        return (Float32 if kind == 'Float32' else Float64)(power_w)

    def _publish_all(self):
        with self._lock:
            for name, (pub, kind) in self._pubs.items():
                if name not in self.paused:
                    pub.publish(self._message(kind, self.powers_w[name]))

    def pause(self, name):
        with self._lock:
            self.paused.add(name)

    def resume(self, name):
        with self._lock:
            self.paused.discard(name)

    def inject(self, name, powers_w):
        """Extra raw samples on a Float rail (NaN, inf, negative, absurd ...)."""
        with self._lock:
            pub, kind = self._pubs[name]
            for power_w in powers_w:
                pub.publish(self._message(kind, power_w))

    def inject_battery_stamp(self, name, stamp):
        with self._lock:
            pub, kind = self._pubs[name]
            pub.publish(self._message(kind, self.powers_w[name], stamp=stamp))

    def stop(self):
        self._repeater.stop()


class PosePublisher(object):
    """The robot at (x, y): tf map->base_link (use_tf) and/or /move_base/feedback (feedback_xy)."""

    def __init__(self, use_tf=False, feedback=True, enabled=True):
        self.xy = (0.0, 0.0)
        self.feedback_xy = None  # None: same as xy
        self.enabled = enabled
        self.feedback_enabled = True  # False: tf only (move_base between goals, or gone)
        self._broadcaster = None
        if use_tf:
            import tf2_ros
            self._broadcaster = tf2_ros.TransformBroadcaster()
        self._feedback = (rospy.Publisher('/move_base/feedback', MoveBaseActionFeedback, queue_size=1)
                          if feedback else None)
        self._repeater = Repeater(0.05, self._publish)

    def _publish(self):
        if not self.enabled:
            return
        now = rospy.Time.now()
        if self._broadcaster is not None:
            transform = TransformStamped()
            transform.header.stamp = now
            transform.header.frame_id = 'map'
            transform.child_frame_id = 'base_link'
            transform.transform.translation.x, transform.transform.translation.y = self.xy
            transform.transform.rotation.w = 1.0
            self._broadcaster.sendTransform(transform)
        if self._feedback is not None and self.feedback_enabled:
            msg = MoveBaseActionFeedback()
            msg.header.stamp = now
            msg.feedback.base_position.header.stamp = now
            msg.feedback.base_position.header.frame_id = 'map'
            x, y = self.feedback_xy if self.feedback_xy is not None else self.xy
            msg.feedback.base_position.pose.position.x = x
            msg.feedback.base_position.pose.position.y = y
            msg.feedback.base_position.pose.orientation.w = 1.0
            self._feedback.publish(msg)

    def stop(self):
        self._repeater.stop()


def pose_stamped(x_m, y_m, frame_id='map'):
    """A PoseStamped at (x_m, y_m), facing +x: a goal or a start pose."""
    msg = PoseStamped()
    msg.header.frame_id = frame_id
    msg.pose.position.x, msg.pose.position.y = x_m, y_m
    msg.pose.orientation.w = 1.0
    return msg


class Float64Recorder(object):
    """Every std_msgs/Float64 received on a set of topics, with its arrival time (time.monotonic)."""

    def __init__(self, topics):
        self._lock = threading.Lock()
        self.messages = {topic: [] for topic in topics}
        self._subscribers = [rospy.Subscriber(topic, Float64, self._on_message, callback_args=topic)
                             for topic in topics]

    def _on_message(self, message, topic):
        with self._lock:
            self.messages[topic].append((time.monotonic(), message.data))

    def latest(self, topic):
        with self._lock:
            return self.messages[topic][-1][1] if self.messages[topic] else None

    def since(self, topic, start):
        with self._lock:
            return [value for stamp, value in self.messages[topic] if stamp >= start]

    def count_since(self, topic, since):
        return len(self.since(topic, since))

    def wait_quiet(self, topics, quiet_s=0.3, timeout_s=10.0):
        """Until none of topics has had a message for quiet_s (a stream the test stopped has drained);
        returns the time.monotonic() it was quiet from."""
        def quiet():
            now = time.monotonic()
            return all(not self.since(topic, now - quiet_s) for topic in topics) and now
        return wait_for(quiet, timeout_s, '%s quiet for %.1f s' % (', '.join(topics), quiet_s))

    def wait_for(self, predicate, timeout_s):
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline and not rospy.is_shutdown():
            if predicate():
                return True
            time.sleep(0.02)
        return predicate()


def straight_plan(length_m=10.0, step_m=0.1):
    plan = Path()
    plan.header.frame_id = 'map'
    plan.header.stamp = rospy.Time.now()
    for k in range(int(round(length_m / step_m)) + 1):
        pose = PoseStamped()
        pose.header.frame_id = 'map'
        pose.pose.position.x = k * step_m
        pose.pose.orientation.w = 1.0
        plan.poses.append(pose)
    return plan


class FakeMoveBase(object):
    """move_base's action topics: /move_base/goal, status (10 Hz), result; and the global plan."""

    def __init__(self):
        self._lock = threading.Lock()
        self._statuses = {}  # goal id -> [GoalID, status code]
        self.goal_pub = rospy.Publisher('/move_base/goal', MoveBaseActionGoal, queue_size=10)
        self.status_pub = rospy.Publisher('/move_base/status', GoalStatusArray, queue_size=10)
        self.result_pub = rospy.Publisher('/move_base/result', MoveBaseActionResult, queue_size=10)
        self.plan_pub = rospy.Publisher('/move_base/NavfnROS/plan', Path, queue_size=2)
        wait_for(lambda: all(p.get_num_connections() > 0 for p in
                             (self.goal_pub, self.status_pub, self.result_pub, self.plan_pub)),
                 15.0, 'pecc_node to subscribe to move_base')
        self._repeater = Repeater(0.1, self.publish_status)

    def publish_status(self):
        with self._lock:
            array = GoalStatusArray()
            array.header.stamp = rospy.Time.now()
            array.status_list = [GoalStatus(goal_id=goal_id, status=code) for goal_id, code in self._statuses.values()]
        self.status_pub.publish(array)

    def send_goal(self, goal_id, x_m=None, plan=True, plan_length_m=10.0, active_after_s=0.0, goal_msg=True):
        """A goal at (x_m, 0) (default: the plan's end) accepted (ACTIVE) at once or after active_after_s,
        with its plan (from the origin along x) published twice. goal_msg False: no /move_base/goal
        message (publish_goal sends it later); returns the GoalID."""
        if x_m is None:
            x_m = plan_length_m
        gid = GoalID(id=goal_id, stamp=rospy.Time.now())
        if goal_msg:
            self.publish_goal(gid, x_m)
        if plan:
            self.publish_plan(straight_plan(plan_length_m))
        if active_after_s:
            time.sleep(active_after_s)
        with self._lock:
            self._statuses[goal_id] = [gid, GoalStatus.ACTIVE]
        self.publish_status()
        return gid

    def publish_goal(self, gid, x_m):
        goal = MoveBaseActionGoal()
        goal.header.stamp = gid.stamp
        goal.goal_id = gid
        goal.goal.target_pose.header.frame_id = 'map'
        goal.goal.target_pose.pose.position.x = x_m
        goal.goal.target_pose.pose.orientation.w = 1.0
        self.goal_pub.publish(goal)

    def publish_plan(self, path):
        self.plan_pub.publish(path)
        self.plan_pub.publish(path)

    def finish(self, goal_id, code, send_result=True):
        with self._lock:
            entry = self._statuses[goal_id]
            entry[1] = code
            gid = entry[0]
        if send_result:
            result = MoveBaseActionResult()
            result.header.stamp = rospy.Time.now()
            result.status.goal_id = gid
            result.status.status = code
            self.result_pub.publish(result)
        self.publish_status()

    def forget(self):
        with self._lock:
            self._statuses.clear()

    def stop(self):
        self._repeater.stop()


# ---------------------------------------------------------------------- observers
class Observer(object):
    """Latest /pecc/status, /diagnostics statuses of the node by name, its /rosout lines, DWA's config."""

    def __init__(self):
        from pecc_ros1.msg import PeccStatus
        self._lock = threading.Lock()
        self.status = None
        self.statuses = 0
        self.diagnostics = {}
        self.rosout = []
        self.dwa = None
        self.dwa_updates = 0
        self._subs = [
            rospy.Subscriber(NODE + '/status', PeccStatus, self._on_status, queue_size=10),
            rospy.Subscriber('/diagnostics', DiagnosticArray, self._on_diagnostics, queue_size=10),
            rospy.Subscriber('/rosout', Log, self._on_rosout, queue_size=100),
            rospy.Subscriber(DWA_NS + '/parameter_updates', ConfigMsg, self._on_dwa, queue_size=10),
        ]

    def _on_status(self, msg):
        with self._lock:
            self.status = msg
            self.statuses += 1

    def _on_diagnostics(self, msg):
        with self._lock:
            for status in msg.status:
                if status.name.startswith('pecc: '):
                    values = {item.key: item.value for item in status.values}
                    self.diagnostics[status.name[len('pecc: '):]] = (status.level, status.message, values)

    def _on_rosout(self, msg):
        if msg.name == NODE:
            with self._lock:
                self.rosout.append((msg.level, msg.msg))

    def _on_dwa(self, msg):
        values = {p.name: p.value for p in msg.doubles}
        with self._lock:
            self.dwa = values
            self.dwa_updates += 1

    def diagnostic(self, name):
        with self._lock:
            return self.diagnostics.get(name)

    def rosout_lines(self, level=None, containing=''):
        with self._lock:
            return [text for lvl, text in self.rosout if (level is None or lvl == level) and containing in text]

    def close(self):
        for sub in self._subs:
            sub.unregister()


def dwa_values(observer):
    """(max_vel_x, max_vel_trans, min_vel_x, min_vel_trans) as DWA last published them."""
    values = observer.dwa or {}
    return tuple(values.get(key) for key in ('max_vel_x', 'max_vel_trans', 'min_vel_x', 'min_vel_trans'))


def close(a, b, tol=1e-6):
    return a is not None and b is not None and abs(a - b) <= tol


def finite(value):
    return value is not None and math.isfinite(value)


def dump(obj):
    return json.dumps(obj, indent=1, sort_keys=True, default=str)


def start_world(**overrides):
    """(tmp_dir, observer, DWA stand-in, pecc_node with node_params(tmp_dir, **overrides)): how a fault
    test's world begins; close_world ends it."""
    tmp_dir = tempfile.mkdtemp(prefix='pecc_rostest_')
    observer = Observer()
    standin = start_dwa_standin()
    return tmp_dir, observer, standin, start_pecc_node(node_params(tmp_dir, **overrides))


def close_world(parts, processes, observer, tmp_dir):
    """Ends a test's world: the fake robot parts first (no samples or goals into a stopping node), then the
    processes in the order given (pecc_node before the DWA stand-in, so it can restore what it found), the
    observer last; then the test's files (a directory made read-only is writable again first)."""
    for read_only in list(ReadOnly.mounted):
        read_only.clear()
    for part in parts:
        part.stop()
    for process in processes:
        process.stop()
    observer.close()
    shutil.rmtree(tmp_dir, ignore_errors=True)
