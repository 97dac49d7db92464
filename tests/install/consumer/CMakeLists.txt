# A project outside regbench, built against an installed regbench (tests/install/run.sh).
cmake_minimum_required(VERSION 3.25)
project(regbench_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(regbench CONFIG REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE regbench::methods regbench::scenarios)
