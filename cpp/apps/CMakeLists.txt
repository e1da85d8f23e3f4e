# The bus layer: psvf_bus (LCM helpers and the node classes the binaries are thin mains around)
# and the control binaries psvf-hal, psvf-wam-control, psvf-fixture.
add_library(psvf_bus STATIC
  src/bus.cpp
  src/validate.cpp
  src/loop_stats.cpp
  src/hal_node.cpp
  src/wam_control_node.cpp
  src/fixture_node.cpp
  src/estop_auth.cpp
)
add_library(psvf::bus ALIAS psvf_bus)
target_include_directories(psvf_bus PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
target_link_libraries(psvf_bus PUBLIC psvf_lcm_cpp psvf_hal psvf_core psvf_assist psvf_robot Eigen3::Eigen
                      PRIVATE OpenSSL::Crypto psvf_warnings)

set(PSVF_APPS)
foreach(app hal wam-control fixture)
  string(REPLACE "-" "_" src ${app})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/src/main_${src}.cpp)
    add_executable(psvf-${app} src/main_${src}.cpp)
    target_link_libraries(psvf-${app} PRIVATE psvf_bus psvf_warnings)
    list(APPEND PSVF_APPS psvf-${app})
  endif()
endforeach()
if(PSVF_APPS)
  # Installed inside the Python package, where `psvf launch` looks for them.
  install(TARGETS ${PSVF_APPS} RUNTIME DESTINATION psvf/bin COMPONENT python)
endif()
