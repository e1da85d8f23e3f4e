# psvf::assist — the assistance laws behind one interface (Eigen only, no I/O).
add_library(psvf_assist
  src/assist/assist_params.cpp
  src/assist/assist_law.cpp
  src/assist/laws.cpp
)
add_library(psvf::assist ALIAS psvf_assist)
set_target_properties(psvf_assist PROPERTIES EXPORT_NAME assist OUTPUT_NAME psvf_assist)
target_include_directories(psvf_assist PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(psvf_assist PUBLIC psvf_intent psvf_core PRIVATE $<BUILD_INTERFACE:psvf_warnings>)
install(TARGETS psvf_assist EXPORT psvfTargets COMPONENT dev
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT dev
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT dev)
