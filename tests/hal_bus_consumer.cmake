# find_package(psvf) consumer of psvf::hal and psvf::bus: installs this build tree to a scratch
# prefix, builds examples/cpp/custom_arm_backend/ (a lab's own arm backend registered with the HAL's
# factory) against it and runs it for a second on the bus, on a private port of its own.
add_test(NAME hal_bus_find_package_consumer
  COMMAND ${CMAKE_COMMAND}
    -DBUILD_DIR=${PROJECT_BINARY_DIR}
    -DSOURCE_DIR=${PROJECT_SOURCE_DIR}/examples/cpp/custom_arm_backend
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/hal_bus_consumer_work
    "-DGENERATOR=${CMAKE_GENERATOR}"
    -DCXX=${CMAKE_CXX_COMPILER}
    -DEXE=custom_arm_backend
    "-DARGS=--lcm-url\\;udpm://239.255.76.67:@RANDOM_PORT@?ttl=0\\;--duration\\;1"
    -P ${CMAKE_CURRENT_LIST_DIR}/consumer/run_consumer.cmake)
set_tests_properties(hal_bus_find_package_consumer PROPERTIES TIMEOUT 300
  PASS_REGULAR_EXPRESSION "psvf custom arm backend ok")
