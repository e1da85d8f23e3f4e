# A control binary outside the source tree: find_package(psvf), link psvf::robot and load the
# installed WAM URDF (<prefix>/share/psvf/robots).
cmake_minimum_required(VERSION 3.18)
project(psvf_robot_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(psvf 0.1 REQUIRED)
get_filename_component(_prefix "${psvf_DIR}/../../.." ABSOLUTE)
add_executable(psvf_consumer consumer.cpp)
target_link_libraries(psvf_consumer PRIVATE psvf::robot)
target_compile_definitions(psvf_consumer PRIVATE PSVF_INSTALLED_ROBOTS="${_prefix}/share/psvf/robots")
