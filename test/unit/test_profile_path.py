"""default_profile_path finds the reference profile by path in a source tree, an install space or on
ROS_PACKAGE_PATH (no rospkg: the core imports no ROS)."""
import os

from pecc_ros1 import profile as profile_module
from pecc_ros1.profile import REFERENCE_PROFILE, default_profile_path


def _touch(path):
    os.makedirs(os.path.dirname(path))
    open(path, 'w').close()
    return path


def test_the_source_tree_profile_comes_first():
    path = default_profile_path()
    assert os.path.isfile(path) and path.endswith(os.path.join('config', 'profiles', 'xavier_reference.csv'))


def test_an_install_space_has_it_in_share(tmp_path, monkeypatch):
    module = tmp_path / 'lib' / 'python3' / 'dist-packages' / 'pecc_ros1' / 'profile.py'
    monkeypatch.setattr(profile_module, '__file__', str(module))
    monkeypatch.delenv('ROS_PACKAGE_PATH', raising=False)
    shipped = _touch(str(tmp_path / 'share' / 'pecc_ros1' / REFERENCE_PROFILE))
    assert default_profile_path() == shipped


def test_else_a_package_on_ros_package_path_else_the_missing_source_path(tmp_path, monkeypatch):
    module = tmp_path / 'src' / 'pecc_ros1' / 'pecc_ros1' / 'profile.py'
    monkeypatch.setattr(profile_module, '__file__', str(module))
    monkeypatch.setenv('ROS_PACKAGE_PATH', os.pathsep.join([str(tmp_path / 'elsewhere'), str(tmp_path / 'ws')]))
    missing = str(tmp_path / 'src' / 'pecc_ros1' / REFERENCE_PROFILE)
    assert default_profile_path() == missing
    on_path = _touch(str(tmp_path / 'ws' / 'pecc_ros1' / REFERENCE_PROFILE))
    assert default_profile_path() == on_path
