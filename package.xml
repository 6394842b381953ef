<?xml version="1.0"?>
<package format="3">
  <name>pecc_ros1</name>
  <version>0.1.0</version>
  <description>
    PECC, the Predictable Energy Consumption Controller: chooses the CPU frequency and the local
    planner's speed cap of an autonomous ground robot so that each navigation task finishes as fast as
    possible while spending its energy budget predictably. Runs beside an unmodified move_base.
  </description>
  <maintainer email="pecc@example.org">pecc_ros1 developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <buildtool_depend condition="$ROS_PYTHON_VERSION == 2">python-setuptools</buildtool_depend>
  <buildtool_depend condition="$ROS_PYTHON_VERSION == 3">python3-setuptools</buildtool_depend>

  <build_depend>message_generation</build_depend>
  <build_depend>dynamic_reconfigure</build_depend>
  <build_depend>std_msgs</build_depend>
  <build_depend>geometry_msgs</build_depend>
  <build_depend>nav_msgs</build_depend>
  <build_depend>sensor_msgs</build_depend>

  <exec_depend>message_runtime</exec_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>dynamic_reconfigure</exec_depend>
  <exec_depend>actionlib</exec_depend>
  <exec_depend>actionlib_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>move_base_msgs</exec_depend>
  <exec_depend>map_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>diagnostic_updater</exec_depend>
  <exec_depend>tf2_ros</exec_depend>
  <exec_depend>rosbag</exec_depend>
  <exec_depend>rosgraph</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>roslaunch</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend condition="$ROS_PYTHON_VERSION == 2">python-rospkg</exec_depend>
  <exec_depend condition="$ROS_PYTHON_VERSION == 3">python3-rospkg</exec_depend>
  <exec_depend condition="$ROS_PYTHON_VERSION == 2">python-numpy</exec_depend>
  <exec_depend condition="$ROS_PYTHON_VERSION == 3">python3-numpy</exec_depend>
  <exec_depend condition="$ROS_PYTHON_VERSION == 3">python3-yaml</exec_depend>
  <exec_depend condition="$ROS_PYTHON_VERSION == 3">python3-matplotlib</exec_depend>
  <!-- progress bars of profile_sweep, train_models and pecc_evaluate (the node shows none) -->
  <exec_depend condition="$ROS_PYTHON_VERSION == 3">python3-tqdm</exec_depend>
  <!-- INA260 over I2C; rosdep resolves python3-smbus2 to nothing on focal, the pip key works on both. -->
  <exec_depend condition="$ROS_PYTHON_VERSION == 3">python3-smbus2-pip</exec_depend>
  <!-- Not declared, because rosdep has no key for them: PuLP (only for the reference MILP solver,
       `pip install pulp`) and torch (only for training models: python3-pytorch-pip pulls torchvision
       too; on a Jetson use NVIDIA's wheel). The node needs neither. Nor dask/distributed: only
       pecc_evaluate with a scheduler imports them (dev side, requirements.txt). -->

  <test_depend>rostest</test_depend>
  <test_depend condition="$ROS_PYTHON_VERSION == 3">python3-pytest</test_depend>
  <test_depend condition="$ROS_PYTHON_VERSION == 3">python3-hypothesis</test_depend>
  <test_depend condition="$ROS_PYTHON_VERSION == 3">python3-psutil</test_depend>
</package>
