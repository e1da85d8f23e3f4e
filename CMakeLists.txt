cmake_minimum_required(VERSION 3.18)
# The version is written once, in python/psvf/_version.py.
file(STRINGS ${CMAKE_CURRENT_SOURCE_DIR}/python/psvf/_version.py _psvf_version REGEX "^__version__ = ")
string(REGEX REPLACE "^__version__ = \"([0-9.]+)\".*" "\\1" PSVF_VERSION "${_psvf_version}")
project(psvf VERSION ${PSVF_VERSION} DESCRIPTION "Positive-Span Virtual Fixtures for shared control" LANGUAGES CXX)

# The Python wheel (scikit-build-core) builds the module and links psvf's libraries statically into
# psvf._core and the binaries, so that it carries no libraries of its own; a CMake install builds
# shared libraries by default and no Python.
if(DEFINED SKBUILD)
  set(_psvf_python_default ON)
  set(_psvf_shared_default OFF)
else()
  set(_psvf_python_default OFF)
  set(_psvf_shared_default ON)
endif()
option(PSVF_BUILD_PYTHON "Build the pybind11 module psvf._core" ${_psvf_python_default})
option(PSVF_BUILD_TESTS "Build the GoogleTest suite and register it with CTest" OFF)
option(PSVF_BUILD_BENCHMARKS "Build the Google Benchmark programs in bench/" OFF)
option(PSVF_BUILD_RUNTIME "Build the LCM types, HAL and control binaries" ON)
option(BUILD_SHARED_LIBS "Build psvf's libraries as shared libraries" ${_psvf_shared_default})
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

# Install layout (GNUInstallDirs): bin/, lib/, include/psvf/, share/psvf/, lib/cmake/psvf/.
set(PSVF_INSTALL_DATADIR ${CMAKE_INSTALL_DATADIR}/psvf)
set(PSVF_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/psvf)
# Installed binaries and libraries find psvf's shared libraries relative to themselves.
file(RELATIVE_PATH _psvf_bin_to_lib ${CMAKE_INSTALL_FULL_BINDIR} ${CMAKE_INSTALL_FULL_LIBDIR})
set(CMAKE_INSTALL_RPATH "$ORIGIN;$ORIGIN/${_psvf_bin_to_lib}")
# The build tree mirrors the layout where run-time files are looked up: build/bin (binaries) and
# build/share/psvf (data), so that build/bin, build/tests and build/bench find ../share/psvf.
set(PSVF_BUILD_DATADIR ${PROJECT_BINARY_DIR}/share/psvf)
# The wheel: binaries into the environment's bin/, data into the environment's share/psvf/.
if(DEFINED SKBUILD)
  set(PSVF_WHEEL_BINDIR ${SKBUILD_SCRIPTS_DIR})
  set(PSVF_WHEEL_DATADIR ${SKBUILD_DATA_DIR}/share/psvf)
endif()

set(PSVF_DEPS_RUNTIME ${PSVF_BUILD_RUNTIME})
include(cmake/psvfDependencies.cmake)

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

# Installed CMake package: find_package(psvf) gives psvf::core, psvf::robot, psvf::sim, and with
# the runtime psvf::lcm, psvf::hal, psvf::bus (components: dev = libraries, headers, CMake files;
# runtime = binaries and share/psvf).
install(EXPORT psvfTargets NAMESPACE psvf:: DESTINATION ${PSVF_INSTALL_CMAKEDIR} COMPONENT dev)
configure_package_config_file(cmake/psvfConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/psvfConfig.cmake
  INSTALL_DESTINATION ${PSVF_INSTALL_CMAKEDIR} PATH_VARS PSVF_INSTALL_DATADIR)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/psvfConfigVersion.cmake COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/psvfConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/psvfConfigVersion.cmake
  cmake/psvfDependencies.cmake DESTINATION ${PSVF_INSTALL_CMAKEDIR} COMPONENT dev)
# Every public header, whatever layer (core/, robot/, sim/, grasp/, intent/, assist/, ...).
install(DIRECTORY cpp/include/psvf DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} COMPONENT dev)

# Shipped configs and data: share/psvf/ of a CMake install; in the wheel, inside the Python package
# (psvf/share, found by psvf._resources.shipped_file).
install(DIRECTORY configs data DESTINATION ${PSVF_INSTALL_DATADIR} COMPONENT runtime)
if(DEFINED SKBUILD)
  install(DIRECTORY configs data DESTINATION psvf/share COMPONENT python)
endif()
