# A tiny project of a user of the engine: find_package(calib) against an
# installed tree, a calibration built and solved in memory.
cmake_minimum_required(VERSION 3.25)
project(calib_downstream LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(calib REQUIRED)
add_executable(downstream main.cc)
target_link_libraries(downstream PRIVATE calib::analysis)
