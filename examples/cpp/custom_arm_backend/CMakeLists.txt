# A lab's own arm backend, built out of tree against an installed psvf:
#   cmake -S examples/cpp/custom_arm_backend -B build-arm -DCMAKE_PREFIX_PATH=<psvf prefix>
#   cmake --build build-arm && build-arm/custom_arm_backend --lcm-url URL --duration 1
cmake_minimum_required(VERSION 3.18)
project(psvf_custom_arm_backend LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(psvf 0.1 REQUIRED)
add_executable(custom_arm_backend main.cpp damped_arm.cpp)
target_link_libraries(custom_arm_backend PRIVATE psvf::hal psvf::bus)
