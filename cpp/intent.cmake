# psvf::intent — the goal posterior over a scene's goals (Eigen only, no I/O).
add_library(psvf_intent
  src/intent/goal_set.cpp
  src/intent/goal_posterior.cpp
)
add_library(psvf::intent ALIAS psvf_intent)
set_target_properties(psvf_intent PROPERTIES EXPORT_NAME intent OUTPUT_NAME psvf_intent)
target_include_directories(psvf_intent PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(psvf_intent PUBLIC psvf_core PRIVATE $<BUILD_INTERFACE:psvf_warnings>)
target_include_directories(psvf_intent PRIVATE ${PSVF_XSIMD_INCLUDE_DIR})
install(TARGETS psvf_intent EXPORT psvfTargets COMPONENT dev
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT dev
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT dev)
