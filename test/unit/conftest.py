"""Shared fixtures for the ROS-free core tests, and the skips for what a machine lacks (ROS, torch, matplotlib)."""
import ast
import importlib.util
import os
import sys

import pytest
from hypothesis import settings

# CI replays the same examples every run (a red CI must be reproducible); on a developer's machine
# hypothesis explores new ones each time, which is how it finds bugs.
# No deadline in either: a loaded CI machine makes a single example slow, which is not a bug.
settings.register_profile('ci', derandomize=True, print_blob=True, deadline=None)
settings.register_profile('dev', deadline=None)
settings.load_profile('ci' if os.environ.get('CI') else 'dev')

# test/ holds the profile the rostests use too (one definition of it).
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from closed_form_profile import closed_form_profile  # noqa: E402


@pytest.fixture
def xavier_profile():
    return closed_form_profile(source='toy')


# --- Tests that need what only a development machine has. ---
# The robot's Python 3.6 venv (.venv36, ./dev.sh test) has neither ROS nor torch nor matplotlib. A test file that
# imports ROS (rospy, a message package, pecc_ros1.ros) is skipped there as a whole, with the reason; a test that
# needs torch or matplotlib says so with pytest.importorskip.
ROS_TOP_LEVEL = ('rospy', 'roslib', 'rospkg', 'rosgraph', 'rosbag', 'roslaunch', 'rostest', 'actionlib',
                 'dynamic_reconfigure', 'diagnostic_updater', 'tf2_ros', 'genpy')


def installed(module):
    try:
        return importlib.util.find_spec(module) is not None
    except (ImportError, ValueError):
        return False


ROS_INSTALLED = installed('rospy')


def import_time_imports(node):
    """The modules a file imports when it loads: every import outside function bodies."""
    for child in ast.iter_child_nodes(node):
        if isinstance(child, ast.Import):
            for alias in child.names:
                yield alias.name
        elif isinstance(child, ast.ImportFrom) and child.module and not child.level:
            yield child.module
        elif not isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)):
            for name in import_time_imports(child):
                yield name


def imports_ros(path):
    """True if the test file imports a ROS module or pecc_ros1.ros when it loads (it cannot load without ROS)."""
    with open(str(path), encoding='utf-8') as stream:
        tree = ast.parse(stream.read(), filename=str(path))
    return any(name.split('.')[0] in ROS_TOP_LEVEL or name.split('.')[0].endswith(('_msgs', '_srvs'))
               or name == 'pecc_ros1.ros' or name.startswith('pecc_ros1.ros.') for name in import_time_imports(tree))


class RosTestModule(pytest.Module):
    def collect(self):
        pytest.skip('%s needs ROS (imports rospy, a message package or pecc_ros1.ros): not installed here'
                    % os.path.basename(str(self.path)))


def pytest_pycollect_makemodule(module_path, parent):
    if not ROS_INSTALLED and imports_ros(module_path):
        return RosTestModule.from_parent(parent, path=module_path)
    return None

