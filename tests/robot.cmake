# find_package(psvf) consumer of psvf::robot: install this build tree to a scratch prefix, then
# configure, build and run tests/robot_consumer/ (reuses the core's driver script).
add_test(NAME robot_find_package_consumer
  COMMAND ${CMAKE_COMMAND}
    -DBUILD_DIR=${PROJECT_BINARY_DIR}
    -DSOURCE_DIR=${CMAKE_CURRENT_LIST_DIR}/robot_consumer
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/robot_consumer_work
    "-DGENERATOR=${CMAKE_GENERATOR}"
    -DCXX=${CMAKE_CXX_COMPILER}
    -P ${CMAKE_CURRENT_LIST_DIR}/consumer/run_consumer.cmake)
set_tests_properties(robot_find_package_consumer PROPERTIES TIMEOUT 300 PASS_REGULAR_EXPRESSION "psvf robot consumer ok")
