# bench: the regbench CLI and the Google Benchmark executables.
file(GLOB REGBENCH_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
add_executable(regbench ${REGBENCH_CLI_SOURCES})
target_link_libraries(regbench PRIVATE regbench::methods regbench::scenarios regbench_warnings)

if(REGBENCH_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  file(GLOB REGBENCH_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
  foreach(src ${REGBENCH_BENCH_SOURCES})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE regbench::methods regbench::scenarios benchmark::benchmark
      regbench_warnings)
  endforeach()
endif()
