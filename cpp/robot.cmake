# psvf::robot — URDF (urdfdom) -> KDL chain, kinematics, control, arm simulation.
find_package(orocos_kdl REQUIRED)          # sets orocos_kdl_INCLUDE_DIRS / orocos_kdl_LIBRARIES only
find_package(urdfdom REQUIRED)
# kdl_parser's CMake config runs ament scripts and breaks in a venv: locate it directly.
find_library(KDL_PARSER_LIBRARY NAMES kdl_parser REQUIRED)
find_path(KDL_PARSER_INCLUDE_DIR NAMES kdl_parser/kdl_parser.hpp REQUIRED)
find_library(TINYXML_LIBRARY NAMES tinyxml REQUIRED)
find_library(TINYXML2_LIBRARY NAMES tinyxml2 REQUIRED)
# urdfdom's own targets pull in console_bridge::console_bridge, which a find_package(psvf) consumer
# would have to find too; link the libraries by path instead (only the URDF parser is used).
find_library(URDFDOM_MODEL_LIBRARY NAMES urdfdom_model REQUIRED)
find_library(CONSOLE_BRIDGE_LIBRARY NAMES console_bridge REQUIRED)

add_library(psvf_robot STATIC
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
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  ${orocos_kdl_INCLUDE_DIRS})
target_include_directories(psvf_robot PRIVATE ${KDL_PARSER_INCLUDE_DIR} ${urdfdom_INCLUDE_DIRS})
target_link_libraries(psvf_robot
  PUBLIC psvf_core ${orocos_kdl_LIBRARIES}
  PRIVATE ${KDL_PARSER_LIBRARY} ${URDFDOM_MODEL_LIBRARY} ${CONSOLE_BRIDGE_LIBRARY} ${TINYXML_LIBRARY}
          ${TINYXML2_LIBRARY} $<BUILD_INTERFACE:psvf_warnings>)
# Where the shipped URDFs live, for the default model lookup.
target_compile_definitions(psvf_robot PRIVATE PSVF_ROBOTS_SOURCE_DIR="${PROJECT_SOURCE_DIR}/hal/robots"
  PSVF_ROBOTS_INSTALL_DIR="${CMAKE_INSTALL_FULL_DATADIR}/psvf/robots")
install(TARGETS psvf_robot EXPORT psvfTargets COMPONENT dev ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT dev)
# The shipped URDFs: inside the Python package (psvf/robots_data) and under share/psvf/robots.
install(DIRECTORY ${PROJECT_SOURCE_DIR}/hal/robots/ DESTINATION psvf/robots_data COMPONENT python
  FILES_MATCHING PATTERN "*.urdf")
install(DIRECTORY ${PROJECT_SOURCE_DIR}/hal/robots/ DESTINATION ${CMAKE_INSTALL_DATADIR}/psvf/robots COMPONENT dev
  FILES_MATCHING PATTERN "*.urdf")
