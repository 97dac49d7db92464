# A project of one's own built against an installed regbench (find_package), with a method of its
# own that the harness runs beside the library's: examples/custom_method/run.sh builds and runs it.
cmake_minimum_required(VERSION 3.25)
project(regbench_custom_method LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)  # as regbench's headers need (std::numbers)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(regbench CONFIG REQUIRED)  # -DCMAKE_PREFIX_PATH=<regbench's install prefix>
# The method's object file is linked into the program, so its REGBENCH_REGISTER_METHOD runs at start.
add_executable(custom_method main.cpp compass_search.cpp)
target_link_libraries(custom_method PRIVATE regbench::methods regbench::scenarios)
