# psvf::hal — device interfaces (arm, target positioner, input device) and their backends:
# simulated WAM and DENSO (wrapping psvf::robot's simulations), scripted/replayed gamepads and a
# real Linux gamepad through libevdev; a factory by name where a lab registers its own backends.
# hal/robots/ holds the URDFs (robot layer). Exported, with its headers, for out-of-tree backends.
add_library(psvf_hal
  src/corner_mapping.cpp
  src/gamepad_sim.cpp
  src/gamepad_evdev.cpp
  src/factory.cpp
  src/sim_devices.cpp
)
add_library(psvf::hal ALIAS psvf_hal)
set_target_properties(psvf_hal PROPERTIES EXPORT_NAME hal OUTPUT_NAME psvf_hal)
target_include_directories(psvf_hal PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(psvf_hal PUBLIC psvf_core psvf_robot Eigen3::Eigen
  PRIVATE psvf_lcm_cpp PkgConfig::LIBEVDEV $<BUILD_INTERFACE:psvf_warnings>)
install(TARGETS psvf_hal EXPORT psvfTargets COMPONENT dev
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT dev
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT dev)
install(DIRECTORY include/psvf DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} COMPONENT dev)
