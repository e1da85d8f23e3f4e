# psvf::sim — the in-process shared-control pipeline of the experiment (input → PSVF → plant).
add_library(psvf_sim
  src/sim/palm_plant.cpp
  src/sim/plants.cpp
  src/sim/wam_palm.cpp
  src/sim/teleop_pipeline.cpp
)
add_library(psvf::sim ALIAS psvf_sim)
set_target_properties(psvf_sim PROPERTIES EXPORT_NAME sim OUTPUT_NAME psvf_sim POSITION_INDEPENDENT_CODE ON)
target_include_directories(psvf_sim PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(psvf_sim PUBLIC psvf_core psvf_robot psvf_assist PRIVATE $<BUILD_INTERFACE:psvf_warnings>)
install(TARGETS psvf_sim EXPORT psvfTargets COMPONENT dev
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT dev
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT dev)
