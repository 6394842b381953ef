"""What a scan of the sources' imports can tell: package.xml declares a rosdep key for every module the package
imports (rosdep installs only what is declared: a missing key is a robot where `rosrun pecc_ros1 ...` dies on an
ImportError); the layering (ROS only in pecc_ros1/ros/, a core free of the tooling, no import circles); thin
executables; no unused import."""
import ast
import io
import os
import re
import sys
import tokenize
import xml.etree.ElementTree as ElementTree

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
# Python module -> rosdep key, where the two names differ.
ROSDEP_KEY = {'numpy': 'python3-numpy', 'yaml': 'python3-yaml', 'matplotlib': 'python3-matplotlib',
              'smbus2': 'python3-smbus2-pip', 'rospkg': 'python3-rospkg', 'psutil': 'python3-psutil',
              'tqdm': 'python3-tqdm'}
# Deliberately undeclared, each for a reason package.xml states (no rosdep key; never needed by the node).
UNDECLARED = {'pulp', 'torch', 'distributed'}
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


# --- The layering: only pecc_ros1/ros/ talks to ROS, the core stays free of the tooling, no circles. ---
ROS_TOP_LEVEL = {'rospy', 'roslib', 'rospkg', 'rosgraph', 'rosbag', 'roslaunch', 'rostest', 'rosunit', 'actionlib',
                 'dynamic_reconfigure', 'diagnostic_updater', 'tf2_ros', 'genpy'}
GENERATED = ('pecc_ros1.msg', 'pecc_ros1.srv', 'pecc_ros1.cfg')  # built by catkin into the devel space
CORE_FORBIDDEN = ('pecc_ros1.sim', 'pecc_ros1.evaluation', 'pecc_ros1.profiling', 'pecc_ros1.ros', 'pecc_ros1.testing')
CORE_PACKAGES = ('pecc_ros1.actuators', 'pecc_ros1.hardware', 'pecc_ros1.models')


def within(name, prefix):
    return name == prefix or name.startswith(prefix + '.')


def is_ros(name):
    top = name.split('.')[0]
    return (top in ROS_TOP_LEVEL or top.endswith('_msgs') or top.endswith('_srvs')
            or any(within(name, generated) for generated in GENERATED))


def module_name(relpath):
    """pecc_ros1/sim/run.py -> pecc_ros1.sim.run; nodes/pecc_node -> nodes/pecc_node (a script, no module)."""
    if not relpath.endswith('.py'):
        return relpath
    parts = relpath[:-len('.py')].split('/')
    return '.'.join(parts[:-1] if parts[-1] == '__init__' else parts)


def is_package(relpath):
    return relpath.endswith('/__init__.py')


def resolved_imports(relpath, source, known_modules):
    """(line, imported module) for every import anywhere in the source, inside functions too.
    `from a.b import c` counts as a.b.c where that is a module (of the tree or generated), else a.b."""
    tree = ast.parse(source, filename=relpath)
    package = module_name(relpath) if is_package(relpath) else module_name(relpath).rpartition('.')[0]
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield node.lineno, alias.name
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ''
            if node.level:
                anchor = package.split('.')[:len(package.split('.')) - node.level + 1]
                base = '.'.join(anchor + ([base] if base else []))
            for alias in node.names:
                candidate = base + '.' + alias.name
                if candidate in known_modules or candidate in GENERATED:
                    yield node.lineno, candidate
                else:
                    yield node.lineno, base


def layering_violations(sources):
    """sources: {path relative to the repository: text}. Returns one message per broken rule, naming the file
    and the import: ROS outside pecc_ros1/ros/, a pecc_ros1/ros/ module without ROS, the core importing the
    tooling, and import circles among pecc_ros1 modules."""
    known = {module_name(path) for path in sources if path.startswith('pecc_ros1/')}
    imports = {path: list(resolved_imports(path, text, known)) for path, text in sources.items()}
    found = []
    for path, lines in sorted(imports.items()):
        name = module_name(path)
        in_ros = within(name, 'pecc_ros1.ros')
        ros_lines = [(line, module) for line, module in lines if is_ros(module)]
        if not in_ros:
            found += ['%s:%d imports %s: only pecc_ros1/ros/ may import ROS' % (path, line, module)
                      for line, module in sorted(set(ros_lines))]
        elif not ros_lines and not is_package(path):
            found.append('%s imports no ROS module: every module under pecc_ros1/ros/ does' % path)
        if path.count('/') == 1 and path.startswith('pecc_ros1/') or any(within(name, p) for p in CORE_PACKAGES):
            found += ['%s:%d imports %s: the core imports none of sim, evaluation, profiling, ros, testing'
                      % (path, line, module) for line, module in sorted(set(lines))
                      if any(within(module, forbidden) for forbidden in CORE_FORBIDDEN)]
    found += circle_messages(imports, known)
    return found


def circle_messages(imports, known):
    path_of = {module_name(path): path for path in imports if module_name(path) in known}
    edges = {name: {} for name in path_of}
    for name, path in path_of.items():
        for line, module in imports[path]:
            if module in path_of and module != name:
                edges[name].setdefault(module, line)
    messages = []
    for component in strongly_connected(edges):
        inside = sorted('%s:%d imports %s' % (path_of[a], line, b)
                        for a in component for b, line in edges[a].items() if b in component)
        messages.append('import circle among %s: %s' % (', '.join(sorted(component)), '; '.join(inside)))
    return messages


def strongly_connected(edges):
    """Tarjan's algorithm, iterative; yields the components with more than one module."""
    index, low, on_stack, stack, counter = {}, {}, set(), [], [0]
    for root in sorted(edges):
        if root in index:
            continue
        work = [(root, iter(sorted(edges[root])))]
        index[root] = low[root] = counter[0]
        counter[0] += 1
        stack.append(root)
        on_stack.add(root)
        while work:
            node, children = work[-1]
            child = next(children, None)
            if child is None:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[node])
                if low[node] == index[node]:
                    component = set()
                    while True:
                        member = stack.pop()
                        on_stack.discard(member)
                        component.add(member)
                        if member == node:
                            break
                    if len(component) > 1:
                        yield component
            elif child not in index:
                index[child] = low[child] = counter[0]
                counter[0] += 1
                stack.append(child)
                on_stack.add(child)
                work.append((child, iter(sorted(edges[child]))))
            elif child in on_stack:
                low[node] = min(low[node], index[child])


def read_sources(folders):
    sources = {}
    for folder in folders:
        for directory, _, names in os.walk(os.path.join(ROOT, folder)):
            for name in names:
                path = os.path.join(directory, name)
                if name.endswith('.py') or (folder in ('nodes', 'scripts') and '.' not in name):
                    with open(path, encoding='utf-8') as stream:
                        sources[os.path.relpath(path, ROOT).replace(os.sep, '/')] = stream.read()
    return sources


def test_the_layering_holds():
    violations = layering_violations(read_sources(SOURCE_DIRS))
    assert not violations, '\n'.join(['the layering is broken (%d):' % len(violations)] + violations)


def test_layering_flags_ros_outside_the_ros_package():
    found = layering_violations({'pecc_ros1/energy.py': 'import math\n\ndef f():\n    import rospy\n',
                                 'pecc_ros1/sim/run.py': 'from geometry_msgs.msg import Twist\n',
                                 'pecc_ros1/testing/x.py': 'from pecc_ros1.msg import PeccStatus\n',
                                 'nodes/tool': 'from std_srvs.srv import Empty\n'})
    assert sorted(found) == [
        'nodes/tool:1 imports std_srvs.srv: only pecc_ros1/ros/ may import ROS',
        'pecc_ros1/energy.py:4 imports rospy: only pecc_ros1/ros/ may import ROS',
        'pecc_ros1/sim/run.py:1 imports geometry_msgs.msg: only pecc_ros1/ros/ may import ROS',
        'pecc_ros1/testing/x.py:1 imports pecc_ros1.msg: only pecc_ros1/ros/ may import ROS']


def test_layering_wants_ros_in_every_ros_module():
    found = layering_violations({'pecc_ros1/ros/__init__.py': '', 'pecc_ros1/ros/a.py': 'import os\n',
                                 'pecc_ros1/ros/b.py': 'import dynamic_reconfigure.client\n',
                                 'pecc_ros1/ros/c.py': 'from pecc_ros1 import msg\n'})
    assert found == ['pecc_ros1/ros/a.py imports no ROS module: every module under pecc_ros1/ros/ does']


def test_layering_keeps_the_core_off_the_tooling():
    found = layering_violations({'pecc_ros1/policy.py': 'from pecc_ros1.sim import physics\n',
                                 'pecc_ros1/models/cli.py': 'import pecc_ros1.profiling.sweep as s\n',
                                 'pecc_ros1/hardware/ina.py': 'from ..testing import fake_sysfs, synthetic\n',
                                 'pecc_ros1/testing/fake_sysfs.py': '',
                                 'pecc_ros1/sim/physics.py': 'from pecc_ros1.evaluation import grid\n'})
    assert sorted(found) == [
        'pecc_ros1/hardware/ina.py:1 imports pecc_ros1.testing.fake_sysfs: '
        'the core imports none of sim, evaluation, profiling, ros, testing',
        'pecc_ros1/hardware/ina.py:1 imports pecc_ros1.testing: '
        'the core imports none of sim, evaluation, profiling, ros, testing',
        'pecc_ros1/models/cli.py:1 imports pecc_ros1.profiling.sweep: '
        'the core imports none of sim, evaluation, profiling, ros, testing',
        'pecc_ros1/policy.py:1 imports pecc_ros1.sim.physics: '
        'the core imports none of sim, evaluation, profiling, ros, testing']


def test_layering_finds_import_circles_through_functions_and_submodules():
    found = layering_violations({'pecc_ros1/evaluation/__init__.py': '',
                                 'pecc_ros1/evaluation/cli.py': 'def main():\n    from pecc_ros1.sim import run\n',
                                 'pecc_ros1/sim/__init__.py': '',
                                 'pecc_ros1/sim/run.py': 'from pecc_ros1.sim import routes\n',
                                 'pecc_ros1/sim/routes.py': 'from .. import evaluation\nfrom ..evaluation import cli\n',
                                 'pecc_ros1/sim/lone.py': 'import pecc_ros1.sim.routes\n'})
    assert found == [
        'import circle among pecc_ros1.evaluation.cli, pecc_ros1.sim.routes, pecc_ros1.sim.run: '
        'pecc_ros1/evaluation/cli.py:2 imports pecc_ros1.sim.run; '
        'pecc_ros1/sim/routes.py:2 imports pecc_ros1.evaluation.cli; '
        'pecc_ros1/sim/run.py:1 imports pecc_ros1.sim.routes']


# --- Executables: nodes/ and scripts/ hold a few lines that import a main() and call it. ---
MAX_EXECUTABLE_LINES = 15


def thin_executable_problem(path, source):
    """None if the source is a thin entry point (no function or class of its own, imports a main (`main` or
    `*_main`) from pecc_ros1 and calls it, at most MAX_EXECUTABLE_LINES lines of code), else what is wrong."""
    tree = ast.parse(source, filename=path)
    nodes = list(ast.walk(tree))
    if any(isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef, ast.Lambda)) for node in nodes):
        return '%s defines a function or class: it belongs in pecc_ros1, behind a main()' % path
    mains = {alias.asname or alias.name for node in nodes
             if isinstance(node, ast.ImportFrom) and (node.module or '').startswith('pecc_ros1.')
             for alias in node.names if alias.name == 'main' or alias.name.endswith('_main')}
    calls = {node.func.id for node in nodes if isinstance(node, ast.Call) and isinstance(node.func, ast.Name)}
    if not mains & calls:
        return '%s does not import a main from pecc_ros1 and call it' % path
    docstring = ast.get_docstring(tree, clean=False) or ''
    code = [line for line in source.splitlines()
            if line.strip() and not line.lstrip().startswith('#')]
    length = len(code) - len(docstring.splitlines())
    if length > MAX_EXECUTABLE_LINES:
        return '%s has %d lines of code (at most %d: the work belongs behind its main())' % (
            path, length, MAX_EXECUTABLE_LINES)
    return None


def test_every_executable_is_a_thin_main():
    sources = read_sources(('nodes', 'scripts'))
    assert len(sources) >= 10, 'nodes/ and scripts/ hold the executables: %s' % sorted(sources)
    problems = [problem for problem in (thin_executable_problem(path, text) for path, text in sorted(sources.items()))
                if problem]
    assert not problems, '\n'.join(problems)


THIN = '#!/usr/bin/env python3\n"""Doc."""\nimport sys\n\nfrom pecc_ros1.x import main\n\nsys.exit(main())\n'


def test_thin_executable_check_accepts_a_main_and_refuses_the_rest():
    assert thin_executable_problem('nodes/a', THIN) is None
    assert 'does not import a main' in thin_executable_problem('nodes/b', THIN.replace('sys.exit(main())', 'pass'))
    assert thin_executable_problem('nodes/f', THIN.replace('main', 'sweep_main')) is None
    assert 'does not import a main' in thin_executable_problem('nodes/c', THIN.replace('import main', 'import run'))
    assert 'defines a function' in thin_executable_problem('nodes/d', THIN + 'def helper():\n    pass\n')
    assert 'lines of code' in thin_executable_problem('nodes/e', THIN + 'x = 1\n' * MAX_EXECUTABLE_LINES)


# --- Unused imports, `# type:` comments read (ruff's F401 reads none, so it is off in ruff.toml). ---
CHECKED_DIRS = SOURCE_DIRS + ('test', 'bench')
IDENTIFIER = re.compile(r'[A-Za-z_][A-Za-z0-9_]*')


def type_comment_names(source):
    names = set()
    for token in tokenize.generate_tokens(io.StringIO(source).readline):
        if token.type == tokenize.COMMENT and token.string[1:].lstrip().startswith('type:'):
            names.update(IDENTIFIER.findall(token.string.split(':', 1)[1]))
    return names


def string_constants(node):
    """The str literals under node (ast.Str up to Python 3.7, ast.Constant from 3.8, when ast.Str went)."""
    if sys.version_info < (3, 8):
        return [element.s for element in ast.walk(node) if isinstance(element, ast.Str)]
    return [element.value for element in ast.walk(node)
            if isinstance(element, ast.Constant) and isinstance(element.value, str)]


def unused_imports(path, source):
    """'path:line name' for each imported name that neither the code, `__all__`, nor a `# type:` comment uses.
    A line marked `# noqa: F401` (an import for its side effect) is skipped."""
    tree = ast.parse(source, filename=path)
    lines = source.splitlines()
    used = type_comment_names(source)
    for node in ast.walk(tree):
        if isinstance(node, ast.Name):
            used.add(node.id)
        elif isinstance(node, ast.Assign) and any(isinstance(t, ast.Name) and t.id == '__all__' for t in node.targets):
            used.update(string_constants(node.value))
    found = []
    for node in ast.walk(tree):
        if not isinstance(node, (ast.Import, ast.ImportFrom)) or getattr(node, 'module', None) == '__future__':
            continue
        marked = re.search(r'#\s*noqa(?::[\sA-Z0-9,]*F401|\s*$|\s+\()', lines[node.lineno - 1])
        for alias in node.names:
            bound = alias.asname or alias.name.split('.')[0]
            if bound != '*' and bound not in used and not marked:
                found.append('%s:%d %s' % (path, node.lineno, alias.asname or alias.name))
    return found


def test_no_unused_import():
    found = [line for path, text in sorted(read_sources(CHECKED_DIRS).items()) for line in unused_imports(path, text)]
    assert not found, 'imported but unused (path:line name):\n' + '\n'.join(found)


def test_unused_import_check_reads_type_comments():
    source = ('import os\nimport json  # noqa: F401  (side effect)\nimport re\nfrom typing import List, Dict\n'
              'from a import B as C\nfrom a import E\n__all__ = [\'E\']\n\n\ndef f(x):\n'
              '    # type: (List[int]) -> None\n    return os.sep\n')
    assert unused_imports('m.py', source) == ['m.py:3 re', 'm.py:4 Dict', 'm.py:5 C']
