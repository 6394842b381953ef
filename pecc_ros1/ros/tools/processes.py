"""Child processes of the tools that start a ROS graph of their own (ros_eval, record_test_bags, the
benches, the rostests): a free port for its rosmaster, whether that master answers yet, and stopping a
child as roslaunch does."""
import signal
import socket
import subprocess

import rosgraph


def free_port():
    # type: () -> int
    """A port nothing listens on now (the OS picks it; another process may still take it before use)."""
    with socket.socket() as sock:
        sock.bind(('127.0.0.1', 0))
        return sock.getsockname()[1]


def master_is_up(master_uri, caller_id='/pecc_ros1_tools'):
    # type: (str, str) -> bool
    """True when a rosmaster answers at master_uri (a roscore just started needs a moment)."""
    try:
        rosgraph.Master(caller_id, master_uri=master_uri).getPid()
        return True
    except Exception:  # connection refused, a timeout, or not a master: not up (yet)
        return False


def stop_process(popen, timeout_s):
    # type: (subprocess.Popen, float) -> int
    """SIGINT (a ROS node shuts down cleanly on it, restoring what it changed), then SIGKILL if it has not
    ended within timeout_s. Returns the exit status."""
    if popen.poll() is None:
        popen.send_signal(signal.SIGINT)
        try:
            popen.wait(timeout_s)
        except subprocess.TimeoutExpired:
            popen.kill()
            popen.wait()
    return popen.returncode
