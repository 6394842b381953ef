# Installed by catkin_python_setup(); do not run directly.
from setuptools import setup
from catkin_pkg.python_setup import generate_distutils_setup

setup(**generate_distutils_setup(
    packages=[
        'pecc_ros1',
        'pecc_ros1.actuators',
        'pecc_ros1.evaluation',
        'pecc_ros1.hardware',
        'pecc_ros1.models',
        'pecc_ros1.profiling',
        'pecc_ros1.ros',
        'pecc_ros1.ros.robot',
        'pecc_ros1.ros.sim',
        'pecc_ros1.ros.tools',
        'pecc_ros1.sim',
        'pecc_ros1.testing',
    ],
    package_dir={'': '.'},
))
