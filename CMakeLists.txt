cmake_minimum_required(VERSION 3.18)
project(psvf VERSION 0.1.0 DESCRIPTION "Positive-Span Virtual Fixtures for shared control" LANGUAGES CXX)

if(DEFINED SKBUILD)
  set(_psvf_python_default ON)
else()
  set(_psvf_python_default OFF)
endif()
option(PSVF_BUILD_PYTHON "Build the pybind11 module psvf._core" ${_psvf_python_default})
option(PSVF_BUILD_TESTS "Build the GoogleTest suite and register it with CTest" OFF)
option(PSVF_BUILD_BENCHMARKS "Build the Google Benchmark programs in bench/" OFF)
option(PSVF_BUILD_RUNTIME "Build the LCM types, HAL and control binaries" ON)
option(PSVF_CHECK_MALLOC "Compile the per-tick paths with EIGEN_RUNTIME_NO_MALLOC guards" OFF)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)

# Warnings for the project's own targets.
add_library(psvf_warnings INTERFACE)
target_compile_options(psvf_warnings INTERFACE -Wall -Wextra -Wpedantic)

if(PSVF_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
endif()

add_subdirectory(cpp)            # psvf::core, psvf::robot
if(PSVF_BUILD_RUNTIME)
  add_subdirectory(lcmtypes)     # psvf_lcm types for C++, Python, Java
  add_subdirectory(hal)          # psvf::hal
  add_subdirectory(cpp/apps)     # psvf-hal, psvf-wam-control, psvf-fixture
endif()
if(PSVF_BUILD_PYTHON)
  add_subdirectory(cpp/src/bindings)
endif()
if(PSVF_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(PSVF_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()

# Installed CMake package: find_package(psvf) gives psvf::core and psvf::robot.
install(EXPORT psvfTargets NAMESPACE psvf:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/psvf COMPONENT dev)
configure_package_config_file(cmake/psvfConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/psvfConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/psvf)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/psvfConfigVersion.cmake COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/psvfConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/psvfConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/psvf COMPONENT dev)
install(DIRECTORY cpp/include/psvf DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} COMPONENT dev)

# Files the Python package reads at run time (found by psvf._resources.shipped_file).
install(DIRECTORY configs data DESTINATION psvf/share COMPONENT python)
