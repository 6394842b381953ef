"""package.xml declares a rosdep key for every module the package imports (rosdep installs only what is
declared: a missing key is a robot where `rosrun pecc_ros1 ...` dies on an ImportError)."""
import ast
import os
import sys
import xml.etree.ElementTree as ElementTree

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
# Python module -> rosdep key, where the two names differ.
ROSDEP_KEY = {'numpy': 'python3-numpy', 'yaml': 'python3-yaml', 'matplotlib': 'python3-matplotlib',
              'smbus2': 'python3-smbus2-pip', 'rospkg': 'python3-rospkg', 'psutil': 'python3-psutil'}
# Deliberately undeclared, each for a reason package.xml states (no rosdep key; never needed by the node).
UNDECLARED = {'pulp', 'torch'}
SOURCE_DIRS = ('pecc_ros1', 'nodes', 'scripts')


def declared_keys():
    root = ElementTree.parse(os.path.join(ROOT, 'package.xml')).getroot()
    return {element.text.strip() for element in root
            if element.tag.endswith('depend') and element.text}


def imported_modules(path):
    with open(path, 'rb') as stream:
        tree = ast.parse(stream.read(), filename=path)
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield alias.name.split('.')[0]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            yield node.module.split('.')[0]


def python_sources():
    for folder in SOURCE_DIRS:
        for directory, _, names in os.walk(os.path.join(ROOT, folder)):
            for name in names:
                path = os.path.join(directory, name)
                if name.endswith('.py') or (folder in ('nodes', 'scripts') and '.' not in name):
                    yield path


def third_party_imports():
    stdlib = getattr(sys, 'stdlib_module_names', None)
    if stdlib is None:
        pytest.skip('needs Python >= 3.10 to tell the standard library apart')
    found = {}
    for path in python_sources():
        for module in imported_modules(path):
            if module not in stdlib and module != 'pecc_ros1':
                found.setdefault(module, os.path.relpath(path, ROOT))
    return found


def test_every_imported_module_has_a_declared_rosdep_key():
    keys = declared_keys()
    missing = {module: where for module, where in third_party_imports().items()
               if module not in UNDECLARED and ROSDEP_KEY.get(module, module) not in keys}
    assert not missing, 'imported but not in package.xml (module: first file): %s' % missing


def test_the_scan_sees_the_ros_imports():
    """The test above would pass vacuously if the scan found nothing."""
    modules = third_party_imports()
    assert {'rospy', 'numpy', 'dynamic_reconfigure', 'move_base_msgs'} <= set(modules)
