cmake_minimum_required(VERSION 3.0.2)
project(pecc_ros1)

find_package(catkin REQUIRED COMPONENTS
  dynamic_reconfigure
  message_generation
  std_msgs
  geometry_msgs
)

# The Python package pecc_ros1/ (core + ROS shell) is installed through setup.py.
catkin_python_setup()

add_message_files(FILES PeccStatus.msg RailPowers.msg)
add_service_files(FILES SetBudget.srv EstimateTask.srv)
generate_messages(DEPENDENCIES std_msgs geometry_msgs)

generate_dynamic_reconfigure_options(cfg/PECC.cfg cfg/DWAPlanner.cfg)

catkin_package(CATKIN_DEPENDS message_runtime dynamic_reconfigure std_msgs geometry_msgs)

# CMake >= 3.12 re-globs at build time, so a new script or rostest is picked up without --force-cmake
# (Melodic's CMake 3.10 lacks it: there, re-run cmake after adding one).
set(PECC_GLOB_FLAGS)
if(NOT CMAKE_VERSION VERSION_LESS 3.12)
  set(PECC_GLOB_FLAGS CONFIGURE_DEPENDS)
endif()

# nodes/: the ROS nodes' executables; scripts/: the offline tools. Both are a few lines calling a main().
file(GLOB PECC_SCRIPTS ${PECC_GLOB_FLAGS} RELATIVE ${PROJECT_SOURCE_DIR}
  ${PROJECT_SOURCE_DIR}/nodes/* ${PROJECT_SOURCE_DIR}/scripts/*)
catkin_install_python(PROGRAMS ${PECC_SCRIPTS}
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

install(DIRECTORY launch cfg config rviz
  DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  # The real-stack rostests (test/ros/real_*.test) need the real move_base: a robot's ros-*-navigation,
  # or the workspace `./dev.sh nav` builds, sourced before this one is configured (dev.sh does it).
  find_package(move_base QUIET)
  if(NOT move_base_FOUND)
    message(STATUS "move_base not found: the real-stack rostests (test/ros/real_*.test) are left out")
  endif()
  file(GLOB PECC_ROSTESTS ${PECC_GLOB_FLAGS} ${PROJECT_SOURCE_DIR}/test/ros/*.test)
  foreach(test_file ${PECC_ROSTESTS})
    get_filename_component(test_name ${test_file} NAME)
    if(move_base_FOUND OR NOT test_name MATCHES "^real_")
      add_rostest(${test_file})
    endif()
  endforeach()
endif()
