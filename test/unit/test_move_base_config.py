"""config/move_base/ sets only parameters that the real navigation stack reads, and the robot's limits in it
are the simulated AGR's.

Each YAML key is looked up among the names that ros-planning/navigation's sources read in that namespace: the
dynamic_reconfigure .cfg files (gen.add("name", ...)) and the C++ param()/getParam()/searchParam()/hasParam()
calls, in every snapshot in ../shared/vendor (PECC_VENDOR_DIR names another folder). A misspelt name would be
silently ignored by move_base, which then runs on the default."""
import glob
import os
import re
import tarfile

import pytest
import yaml

from pecc_ros1.sim.params import SimParams

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
CONFIG_DIR = os.path.join(ROOT, 'config', 'move_base')
VENDOR_DIR = os.environ.get('PECC_VENDOR_DIR', os.path.join(ROOT, '..', 'shared', 'vendor'))
ARCHIVES = sorted(glob.glob(os.path.join(VENDOR_DIR, 'navigation-*.tar.gz')))

_CFG_NAME = re.compile(r'^\s*\w+\.add\(\s*"(\w+)"', re.M)      # commented-out gen.add lines start with '#'
_CPP_CALL = re.compile(r'(\w+)\s*\.\s*(param|getParam|searchParam|hasParam)\s*(?:<[^>]*>)?\(\s*"([\w/]+)"')
_DEPRECATED = re.compile(r'loadParameterWithDeprecation\(\s*\w+\s*,\s*"(\w+)"')

# Where the names of each namespace are read (paths under navigation/). A receiver restricts a .cpp file to
# the calls on that node handle (obstacle_layer.cpp reads the layer's names on nh, a source's on source_node).
COSTMAP = ['costmap_2d/cfg/Costmap2D.cfg', 'costmap_2d/src/costmap_2d_ros.cpp', 'costmap_2d/src/footprint.cpp']
SOURCES = {
    'costmap_2d::StaticLayer': ['costmap_2d/cfg/GenericPlugin.cfg', 'costmap_2d/plugins/static_layer.cpp'],
    'costmap_2d::ObstacleLayer': ['costmap_2d/cfg/ObstaclePlugin.cfg', ('costmap_2d/plugins/obstacle_layer.cpp', 'nh'),
                                  ('costmap_2d/plugins/obstacle_layer.cpp', 'source_node', 'searchParam')],
    'observation source': [('costmap_2d/plugins/obstacle_layer.cpp', 'source_node')],
    'costmap_2d::InflationLayer': ['costmap_2d/cfg/InflationPlugin.cfg', 'costmap_2d/plugins/inflation_layer.cpp'],
    'move_base': ['move_base/cfg/MoveBase.cfg', 'move_base/src/move_base.cpp'],
    'clear_costmap_recovery/ClearCostmapRecovery': ['clear_costmap_recovery/src/clear_costmap_recovery.cpp'],
    'rotate_recovery/RotateRecovery': [('rotate_recovery/src/rotate_recovery.cpp', 'private_nh')],
    'DWAPlannerROS': ['dwa_local_planner/cfg/DWAPlanner.cfg', 'base_local_planner/src/local_planner_limits/__init__.py',
                      'dwa_local_planner/src/dwa_planner.cpp', 'dwa_local_planner/src/dwa_planner_ros.cpp',
                      'base_local_planner/src/latched_stop_rotate_controller.cpp'],
    'TrajectoryPlannerROS': ['base_local_planner/cfg/BaseLocalPlanner.cfg',
                             'base_local_planner/src/trajectory_planner_ros.cpp'],
    'NavfnROS': ['navfn/src/navfn_ros.cpp'],
    'GlobalPlanner': ['global_planner/cfg/GlobalPlanner.cfg', 'global_planner/src/planner_core.cpp'],
}
PLANNER_FILES = ['dwa_local_planner.yaml', 'base_local_planner.yaml', 'navfn.yaml', 'global_planner.yaml']


def names_in(text, path, receiver=None, call=None):
    """The parameter names a .cfg, .py or .cpp file reads (in a .cpp, on receiver only, by call only)."""
    if not path.endswith('.cpp'):
        return set(_CFG_NAME.findall(text))
    names = {name for handle, method, name in _CPP_CALL.findall(text)
             if receiver in (None, handle) and call in (None, method)}
    return names | (set() if receiver else set(_DEPRECATED.findall(text)))


class Navigation(object):
    """One snapshot's sources, read from the archive without unpacking it."""

    def __init__(self, archive_path):
        with tarfile.open(archive_path) as archive:
            self.files = {member.name[len('navigation/'):]: archive.extractfile(member).read().decode('utf-8')
                          for member in archive.getmembers()
                          if member.isfile() and member.name.endswith(('.cfg', '.cpp', '.py'))}

    def names(self, sources):
        found = set()
        for source in sources:
            path, restriction = (source, ()) if isinstance(source, str) else (source[0], source[1:])
            found |= names_in(self.files[path], path, *restriction)
        return found

    def costmap_names(self, namespace):
        """A costmap's own names, and those move_base reads in its namespace (local_costmap/inscribed_radius)."""
        prefix = namespace + '/'
        from_move_base = {name[len(prefix):] for name in names_in(self.files['move_base/src/move_base.cpp'], '.cpp')
                          if name.startswith(prefix)}
        return self.names(COSTMAP) | from_move_base


def load(name):
    with open(os.path.join(CONFIG_DIR, name)) as stream:
        return yaml.safe_load(stream)


def unknown_keys(values, known, where):
    return ['%s/%s' % (where, key) for key in values if key not in known]


def costmap_problems(navigation, namespace):
    values = dict(load('costmap_common.yaml'), **load(namespace + '.yaml'))
    layer_types = {plugin['name']: plugin['type'] for plugin in values['plugins']}
    # costmap_common's layers not in this costmap's plugins are unused here, but still spelt like a layer.
    for other in ('global_costmap', 'local_costmap'):
        for plugin in load(other + '.yaml')['plugins']:
            layer_types.setdefault(plugin['name'], plugin['type'])
    problems = unknown_keys([key for key in values if key not in layer_types], navigation.costmap_names(namespace),
                            namespace)
    for layer in (key for key in values if key in layer_types):
        layer_values = values[layer]
        known = navigation.names(SOURCES[layer_types[layer]])
        sources = layer_values.get('observation_sources', '').split()
        problems += unknown_keys([key for key in layer_values if key not in sources], known,
                                 namespace + '/' + layer)
        for source in sources:
            problems += unknown_keys(layer_values[source], navigation.names(SOURCES['observation source']),
                                     '%s/%s/%s' % (namespace, layer, source))
    return problems


@pytest.fixture(scope='module', params=ARCHIVES, ids=[os.path.basename(path) for path in ARCHIVES])
def navigation(request):
    return Navigation(request.param)


def test_a_navigation_snapshot_is_there_to_check_against():
    if not ARCHIVES:
        pytest.skip('no navigation snapshot in %s (PECC_VENDOR_DIR names another folder)' % VENDOR_DIR)


@pytest.mark.parametrize('namespace', ['global_costmap', 'local_costmap'])
def test_costmap_keys_are_read_by_costmap_2d(navigation, namespace):
    assert costmap_problems(navigation, namespace) == []


def test_move_base_keys_are_read_by_move_base_and_its_recovery_behaviours(navigation):
    values = load('move_base.yaml')
    behaviours = {behaviour['name']: behaviour['type'] for behaviour in values['recovery_behaviors']}
    problems = unknown_keys([key for key in values if key not in behaviours], navigation.names(SOURCES['move_base']),
                            'move_base')
    for name, behaviour_type in behaviours.items():
        problems += unknown_keys(values.get(name, {}), navigation.names(SOURCES[behaviour_type]), name)
    assert problems == []


@pytest.mark.parametrize('file_name', PLANNER_FILES)
def test_planner_keys_are_read_by_the_planner(navigation, file_name):
    (planner, values), = load(file_name).items()
    assert unknown_keys(values, navigation.names(SOURCES[planner]), planner) == []


def test_names_in_reads_a_cpp_receivers_calls_only():
    text = 'nh.param("a", a_, 1.0); source_node.param("b", b_, 2); source_node.searchParam("c", key);'
    assert names_in(text, 'x.cpp') == {'a', 'b', 'c'}
    assert names_in(text, 'x.cpp', 'source_node') == {'b', 'c'}
    assert names_in(text, 'x.cpp', 'source_node', 'searchParam') == {'c'}


REAL_STACK_GOAL_TOLERANCE_M = 0.3


def test_the_robot_limits_are_the_simulated_agrs():
    params = SimParams()
    dwa = load('dwa_local_planner.yaml')['DWAPlannerROS']
    trajectory = load('base_local_planner.yaml')['TrajectoryPlannerROS']
    for limits in (dwa, trajectory):
        assert limits['max_vel_x'] == 1.0
        assert limits['acc_lim_x'] == params.acc_lim_mps2
        assert limits['max_vel_theta'] == params.turn_rate_max_radps
        # Wider than the stand-in's: the real planners stop only once inside it, one e2e latency late
        # (config/move_base/dwa_local_planner.yaml), and each new plan resets their latch.
        assert limits['xy_goal_tolerance'] == REAL_STACK_GOAL_TOLERANCE_M > params.goal_tolerance_m
    assert dwa['max_vel_trans'] == dwa['max_vel_x']
    assert dwa['min_vel_trans'] == params.min_vel_trans_mps
    assert dwa['max_vel_y'] == dwa['min_vel_y'] == 0.0 and not trajectory['holonomic_robot']
    assert load('costmap_common.yaml')['robot_radius'] == 0.3
