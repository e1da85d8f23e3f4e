# psvf::core — Eigen only, no I/O. xsimd (header-only, for a vectorised arc tangent) is included by
# sources only, never by an installed header: a build dependency, not one of the installed package.
# Found by its header: Debian's xsimd config links an `xtl` target that it does not define.
find_path(PSVF_XSIMD_INCLUDE_DIR NAMES xsimd/xsimd.hpp)
if(NOT PSVF_XSIMD_INCLUDE_DIR)
  message(FATAL_ERROR "psvf: xsimd headers (xsimd/xsimd.hpp) not found; Debian/Ubuntu: libxsimd-dev")
endif()
file(STRINGS "${PSVF_XSIMD_INCLUDE_DIR}/xsimd/config/xsimd_config.hpp" _psvf_xsimd_major
     REGEX "^#define XSIMD_VERSION_MAJOR [0-9]+")
string(REGEX REPLACE ".* ([0-9]+)$" "\\1" _psvf_xsimd_major "${_psvf_xsimd_major}")
if(NOT _psvf_xsimd_major OR _psvf_xsimd_major LESS 8)
  message(FATAL_ERROR "psvf: xsimd >= 8 is needed, found '${_psvf_xsimd_major}' in ${PSVF_XSIMD_INCLUDE_DIR}")
endif()
add_library(psvf_core
  src/core/status.cpp
  src/core/positive_span_fixture.cpp
  src/core/linear_fixture.cpp
  src/core/cone_projection.cpp
  src/core/fixture_generators.cpp
  src/core/rotations.cpp
)
add_library(psvf::core ALIAS psvf_core)
set_target_properties(psvf_core PROPERTIES EXPORT_NAME core OUTPUT_NAME psvf_core)
target_include_directories(psvf_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(psvf_core PUBLIC Eigen3::Eigen PRIVATE $<BUILD_INTERFACE:psvf_warnings>)
target_include_directories(psvf_core PRIVATE ${PSVF_XSIMD_INCLUDE_DIR})
if(PSVF_CHECK_MALLOC)
  target_compile_definitions(psvf_core PUBLIC PSVF_CHECK_MALLOC EIGEN_RUNTIME_NO_MALLOC)
endif()
install(TARGETS psvf_core EXPORT psvfTargets COMPONENT dev
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT dev
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT dev)
