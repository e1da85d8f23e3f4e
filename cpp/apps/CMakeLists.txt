# The bus layer: psvf_bus (LCM helpers and the node classes the binaries are thin mains around)
# and the control binaries psvf-hal, psvf-wam-control, psvf-fixture.
add_library(psvf_bus
  src/bus.cpp
  src/validate.cpp
  src/loop_stats.cpp
  src/hal_node.cpp
  src/wam_control_node.cpp
  src/fixture_node.cpp
  src/estop_auth.cpp
)
add_library(psvf::bus ALIAS psvf_bus)
set_target_properties(psvf_bus PROPERTIES EXPORT_NAME bus OUTPUT_NAME psvf_bus)
target_include_directories(psvf_bus PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# OpenSSL::Crypto comes from cmake/psvfDependencies.cmake.
target_link_libraries(psvf_bus PUBLIC psvf_lcm_cpp psvf_hal psvf_core psvf_assist psvf_robot Eigen3::Eigen
  PRIVATE OpenSSL::Crypto $<BUILD_INTERFACE:psvf_warnings>)
install(TARGETS psvf_bus EXPORT psvfTargets COMPONENT dev
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT dev
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT dev)
install(DIRECTORY include/psvf DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} COMPONENT dev)

set(PSVF_APPS)
foreach(app hal wam-control fixture)
  string(REPLACE "-" "_" src ${app})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/src/main_${src}.cpp)
    add_executable(psvf-${app} src/main_${src}.cpp)
    target_link_libraries(psvf-${app} PRIVATE psvf_bus psvf_warnings)
    # build/bin, beside build/share/psvf (where the binaries look for the URDFs).
    set_target_properties(psvf-${app} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
    list(APPEND PSVF_APPS psvf-${app})
  endif()
endforeach()
if(PSVF_APPS)
  install(TARGETS ${PSVF_APPS} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT runtime)
  # The wheel: into the environment's bin/ (on PATH, where `psvf launch` finds them).
  if(DEFINED SKBUILD)
    install(TARGETS ${PSVF_APPS} RUNTIME DESTINATION ${PSVF_WHEEL_BINDIR} COMPONENT python)
  endif()
endif()
