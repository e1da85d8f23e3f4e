# psvf::robot — URDF (urdfdom) -> KDL chain, kinematics, control, arm simulation.
# Dependencies are imported targets (cmake/psvfDependencies.cmake), so that the exported target
# names no library path.
add_library(psvf_robot
  src/robot/robot_model.cpp
  src/robot/twist_solver.cpp
  src/robot/joint_pid.cpp
  src/robot/arm_sim.cpp
  src/robot/cartesian_velocity_controller.cpp
  src/robot/target_positioner.cpp
)
add_library(psvf::robot ALIAS psvf_robot)
set_target_properties(psvf_robot PROPERTIES EXPORT_NAME robot OUTPUT_NAME psvf_robot)
target_include_directories(psvf_robot PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(psvf_robot
  PUBLIC psvf_core psvf_deps::orocos_kdl
  PRIVATE psvf_deps::kdl_parser psvf_deps::urdfdom psvf_deps::tinyxml2 ${CMAKE_DL_LIBS}
          $<BUILD_INTERFACE:psvf_warnings>)
# Where the shipped URDFs are, relative to the file holding this code (psvf::robot_data_dirs):
# from an installed lib/ or bin/ (and the build tree's bin/, tests/, bench/) to share/psvf/robots,
# and robots_data beside the Python module. A static library's code lands in executables anywhere,
# so it also knows the configured prefix (not in the wheel, whose build prefix is a scratch one).
file(RELATIVE_PATH _lib_to_robots ${CMAKE_INSTALL_FULL_LIBDIR} ${CMAKE_INSTALL_FULL_DATADIR}/psvf/robots)
file(RELATIVE_PATH _bin_to_robots ${CMAKE_INSTALL_FULL_BINDIR} ${CMAKE_INSTALL_FULL_DATADIR}/psvf/robots)
set(_robots_relative ${_lib_to_robots} ${_bin_to_robots} ../share/psvf/robots robots_data)
list(REMOVE_DUPLICATES _robots_relative)
string(REPLACE ";" "\\;" _robots_relative "${_robots_relative}")
target_compile_definitions(psvf_robot PRIVATE "PSVF_ROBOTS_RELATIVE_DIRS=\"${_robots_relative}\"")
if(NOT BUILD_SHARED_LIBS AND NOT DEFINED SKBUILD)
  target_compile_definitions(psvf_robot PRIVATE PSVF_ROBOTS_INSTALL_DIR="${CMAKE_INSTALL_FULL_DATADIR}/psvf/robots")
endif()
install(TARGETS psvf_robot EXPORT psvfTargets COMPONENT dev
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT dev
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT dev)

# The shipped URDFs: share/psvf/robots (install and build tree); in the wheel also inside the
# Python package (psvf/robots_data, beside psvf._core) and in the environment's share/psvf/robots
# (beside the binaries in its bin/).
file(GLOB _psvf_urdfs CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/hal/robots/*.urdf)
foreach(urdf ${_psvf_urdfs})
  get_filename_component(_name ${urdf} NAME)
  configure_file(${urdf} ${PSVF_BUILD_DATADIR}/robots/${_name} COPYONLY)
endforeach()
install(FILES ${_psvf_urdfs} DESTINATION ${PSVF_INSTALL_DATADIR}/robots COMPONENT runtime)
if(DEFINED SKBUILD)
  install(FILES ${_psvf_urdfs} DESTINATION psvf/robots_data COMPONENT python)
  install(FILES ${_psvf_urdfs} DESTINATION ${PSVF_WHEEL_DATADIR}/robots COMPONENT python)
endif()
