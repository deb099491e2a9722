cmake_minimum_required(VERSION 3.21)
project(dual_grasp_msgs)

# pip path (scikit-build-core sets SKBUILD): the ROS 2 wheels form a ROS prefix at the root of
# the Python environment doing the build; let CMake and the ament index search it.
if(SKBUILD)
  find_package(Python3 REQUIRED COMPONENTS Interpreter)
  execute_process(COMMAND "${Python3_EXECUTABLE}" -c "import sys; print(sys.prefix)"
    OUTPUT_VARIABLE _dg_env_prefix OUTPUT_STRIP_TRAILING_WHITESPACE COMMAND_ERROR_IS_FATAL ANY)
  list(PREPEND CMAKE_PREFIX_PATH "${_dg_env_prefix}")
  set(ENV{AMENT_PREFIX_PATH} "${_dg_env_prefix}:$ENV{AMENT_PREFIX_PATH}")
endif()

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(trajectory_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/GraspPlan.msg"
  "msg/AdmittanceState.msg"
  "srv/PlanGrasp.srv"
  DEPENDENCIES std_msgs geometry_msgs trajectory_msgs
)

# PyPI-wheel fix (PLATFORM.md): the ROS 2 wheels export their *__rosidl_generator_py targets
# with the include dirs of the machine they were built on (/opt/python/cp311-cp311/...), and
# CMake refuses to generate with "includes non-existent path". Point every imported target
# whose include dirs do not exist here at this interpreter's Python and NumPy headers. On an
# apt ROS install the paths exist and nothing is changed.
find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module NumPy)
get_property(_dg_imported DIRECTORY PROPERTY IMPORTED_TARGETS)
foreach(_dg_target IN LISTS _dg_imported)
  if(NOT _dg_target MATCHES "__rosidl_generator_py$")
    continue()
  endif()
  get_target_property(_dg_dirs ${_dg_target} INTERFACE_INCLUDE_DIRECTORIES)
  if(NOT _dg_dirs)
    continue()
  endif()
  set(_dg_missing FALSE)
  foreach(_dg_dir IN LISTS _dg_dirs)
    if(NOT EXISTS "${_dg_dir}")
      set(_dg_missing TRUE)
    endif()
  endforeach()
  if(_dg_missing)
    message(STATUS "dual_grasp_msgs: rewriting include dirs of ${_dg_target} (wheel build paths)")
    set_target_properties(${_dg_target} PROPERTIES
      INTERFACE_INCLUDE_DIRECTORIES "${Python3_INCLUDE_DIRS};${Python3_NumPy_INCLUDE_DIRS}")
  endif()
endforeach()

ament_export_dependencies(rosidl_default_runtime)
ament_package()
