# psvf_grasp — the grasp-pose manifold simulation loop (paper section III-C), on top of psvf::core.
find_package(Threads REQUIRED)
add_library(psvf_grasp STATIC
  src/grasp/grasp_sim.cpp
)
add_library(psvf::grasp ALIAS psvf_grasp)
target_include_directories(psvf_grasp PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(psvf_grasp PUBLIC psvf_core Threads::Threads PRIVATE $<BUILD_INTERFACE:psvf_warnings>)
