# A control binary outside the source tree: find_package(psvf) and link psvf::core.
cmake_minimum_required(VERSION 3.18)
project(psvf_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(psvf 0.1 REQUIRED)
add_executable(psvf_consumer consumer.cpp)
target_link_libraries(psvf_consumer PRIVATE psvf::core)
