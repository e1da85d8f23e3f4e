# find_package(psvf) consumer: install this build tree to a scratch prefix, then configure, build
# and run a tiny outside project that links psvf::core (tests/consumer/).
add_test(NAME core_find_package_consumer
  COMMAND ${CMAKE_COMMAND}
    -DBUILD_DIR=${PROJECT_BINARY_DIR}
    -DSOURCE_DIR=${CMAKE_CURRENT_LIST_DIR}/consumer
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer_work
    "-DGENERATOR=${CMAKE_GENERATOR}"
    -DCXX=${CMAKE_CXX_COMPILER}
    -P ${CMAKE_CURRENT_LIST_DIR}/consumer/run_consumer.cmake)
set_tests_properties(core_find_package_consumer PROPERTIES TIMEOUT 240 PASS_REGULAR_EXPRESSION "psvf consumer ok")
