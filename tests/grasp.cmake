# The grasp tests also need the grasp simulation library (tests/CMakeLists.txt links only the core targets).
foreach(t test_grasp_sim test_grasp_alloc)
  if(TARGET ${t} AND TARGET psvf_grasp)
    target_link_libraries(${t} PRIVATE psvf_grasp)
  endif()
endforeach()
