cmake_minimum_required(VERSION 3.10)
project(wbrd_interfaces)

# Pip-only machines (scripts/setup.sh): the ROS 2 Jazzy wheels, ament_cmake and rosidl
# included, live in the checkout's .venv, which no setup.bash puts on CMAKE_PREFIX_PATH. When
# ament_cmake is not found otherwise (no ROS 2 install sourced, nothing exported), use that
# .venv: its prefix and its Python, so `cd ros2_ws && ../.venv/bin/colcon build` works as
# typed. A sourced ROS 2 install, or an exported CMAKE_PREFIX_PATH, is used as it is.
find_package(ament_cmake QUIET)
if(NOT ament_cmake_FOUND)
  get_filename_component(_wbrd_src "${CMAKE_CURRENT_SOURCE_DIR}" REALPATH)
  get_filename_component(_wbrd_venv "${_wbrd_src}/../../.venv" ABSOLUTE)
  if(EXISTS "${_wbrd_venv}/bin/python")
    message(STATUS "wbrd_interfaces: ROS 2 prefix = ${_wbrd_venv} (the checkout's .venv)")
    list(APPEND CMAKE_PREFIX_PATH "${_wbrd_venv}")
    set(ENV{AMENT_PREFIX_PATH} "${_wbrd_venv}")
    if(NOT Python3_EXECUTABLE)
      set(Python3_EXECUTABLE "${_wbrd_venv}/bin/python" CACHE FILEPATH "the .venv's Python")
    endif()
  endif()
endif()
find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
find_package(builtin_interfaces REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/Actuation.msg"
  "msg/BoardState.msg"
  "msg/Contact.msg"
  "srv/SetRate.srv"
  "srv/Seek.srv"
  DEPENDENCIES std_msgs builtin_interfaces
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
