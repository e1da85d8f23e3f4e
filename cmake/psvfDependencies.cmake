# Imported targets for psvf's dependencies, included by the build (top-level CMakeLists.txt) and by
# the installed psvfConfig.cmake, so that exported targets name targets, never library paths.
#   Eigen3::Eigen            Eigen's own config
#   psvf_deps::orocos_kdl    KDL's config sets variables only (orocos_kdl_LIBRARIES = a bare name)
#   psvf_deps::kdl_parser    kdl_parser's config runs ament scripts and breaks in a venv: found directly
#   psvf_deps::urdfdom       urdfdom_model + console_bridge + tinyxml(2), by library (only the parser is used)
#   PkgConfig::LCM           LCM ships a pkg-config file (PSVF_DEPS_RUNTIME)
#   PkgConfig::LIBEVDEV      libevdev, for the evdev gamepad (PSVF_DEPS_RUNTIME)
#   OpenSSL::Crypto          the e-stop reset's HMAC (PSVF_DEPS_RUNTIME)
# PSVF_DEPS_ROBOT / PSVF_DEPS_RUNTIME select what is needed (default ON).
include(CMakeFindDependencyMacro)
if(NOT DEFINED PSVF_DEPS_ROBOT)
  set(PSVF_DEPS_ROBOT ON)
endif()
if(NOT DEFINED PSVF_DEPS_RUNTIME)
  set(PSVF_DEPS_RUNTIME ON)
endif()

# find_dependency inside the package config (it returns from it on failure); REQUIRED in the build.
macro(_psvf_find_package)
  if(CMAKE_FIND_PACKAGE_NAME STREQUAL "psvf")
    find_dependency(${ARGN})
  else()
    find_package(${ARGN} REQUIRED)
  endif()
endmacro()

_psvf_find_package(Eigen3 3.4 NO_MODULE)  # the packet primitives psvf's kernels use are 3.4's

function(_psvf_imported_library target)
  cmake_parse_arguments(A "" "HEADER" "NAMES;LINK" ${ARGN})
  if(TARGET ${target})
    return()
  endif()
  string(MAKE_C_IDENTIFIER "PSVF_${target}" var)
  find_library(${var}_LIBRARY NAMES ${A_NAMES})
  if(NOT ${var}_LIBRARY)
    message(FATAL_ERROR "psvf: library ${A_NAMES} (for ${target}) not found")
  endif()
  add_library(${target} UNKNOWN IMPORTED)
  set_target_properties(${target} PROPERTIES IMPORTED_LOCATION "${${var}_LIBRARY}")
  if(A_HEADER)
    find_path(${var}_INCLUDE_DIR NAMES ${A_HEADER} PATH_SUFFIXES urdfdom)
    if(NOT ${var}_INCLUDE_DIR)
      message(FATAL_ERROR "psvf: header ${A_HEADER} (for ${target}) not found")
    endif()
    set_target_properties(${target} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${${var}_INCLUDE_DIR}")
  endif()
  if(A_LINK)
    set_target_properties(${target} PROPERTIES INTERFACE_LINK_LIBRARIES "${A_LINK}")
  endif()
endfunction()

if(PSVF_DEPS_ROBOT)
  _psvf_find_package(orocos_kdl)
  _psvf_imported_library(psvf_deps::orocos_kdl NAMES ${orocos_kdl_LIBRARIES} orocos-kdl HEADER kdl/chain.hpp
    LINK Eigen3::Eigen)
  _psvf_imported_library(psvf_deps::tinyxml NAMES tinyxml)
  _psvf_imported_library(psvf_deps::tinyxml2 NAMES tinyxml2 HEADER tinyxml2.h)
  _psvf_imported_library(psvf_deps::console_bridge NAMES console_bridge)
  _psvf_imported_library(psvf_deps::urdfdom NAMES urdfdom_model HEADER urdf_parser/urdf_parser.h
    LINK "psvf_deps::console_bridge;psvf_deps::tinyxml")
  _psvf_imported_library(psvf_deps::kdl_parser NAMES kdl_parser HEADER kdl_parser/kdl_parser.hpp
    LINK "psvf_deps::orocos_kdl;psvf_deps::urdfdom;psvf_deps::tinyxml2")
endif()

if(PSVF_DEPS_RUNTIME)
  _psvf_find_package(PkgConfig)
  if(NOT TARGET PkgConfig::LCM)
    pkg_check_modules(LCM REQUIRED QUIET IMPORTED_TARGET lcm)
  endif()
  _psvf_find_package(OpenSSL COMPONENTS Crypto)
  if(NOT TARGET PkgConfig::LIBEVDEV)
    pkg_check_modules(LIBEVDEV REQUIRED QUIET IMPORTED_TARGET libevdev)
  endif()
endif()
