cmake_minimum_required(VERSION 3.8)
project(formation_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(action_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/CameraTrigger.msg"
  "msg/CoverageGaps.msg"
  "msg/CoverageSummary.msg"
  "msg/FormationOffsets.msg"
  "msg/MissionGeometry.msg"
  "msg/MissionState.msg"
  "msg/PolynomialTrajectory.msg"
  "msg/PoseAck.msg"
  "srv/RequestInspection.srv"
  "action/ExecuteMission.action"
  DEPENDENCIES builtin_interfaces std_msgs geometry_msgs action_msgs
)

# ROS 2 wheels from PyPI export include directories of the machine they were built on
# (e.g. /opt/python/cp311-cp311/include/python3.11). CMake refuses imported targets whose
# INTERFACE_INCLUDE_DIRECTORIES do not exist, so drop those entries. On a regular ROS 2
# install every path exists and this loop changes nothing.
get_property(_imported DIRECTORY PROPERTY IMPORTED_TARGETS)
foreach(_target IN LISTS _imported)
  get_target_property(_dirs ${_target} INTERFACE_INCLUDE_DIRECTORIES)
  if(_dirs)
    set(_kept "")
    foreach(_dir IN LISTS _dirs)
      if(_dir MATCHES "^\\$<" OR EXISTS "${_dir}")
        list(APPEND _kept "${_dir}")
      endif()
    endforeach()
    set_target_properties(${_target} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_kept}")
  endif()
endforeach()

ament_export_dependencies(rosidl_default_runtime)
ament_package()
