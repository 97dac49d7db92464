# bench: the regbench CLI and the Google Benchmark executables.
file(GLOB REGBENCH_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
list(FILTER REGBENCH_CLI_SOURCES EXCLUDE REGEX "/main\\.cpp$")
# The subcommands, shared by regbench and regbench-mpi.
add_library(regbench_cli OBJECT ${REGBENCH_CLI_SOURCES})
target_link_libraries(regbench_cli PUBLIC regbench::methods regbench::scenarios PRIVATE regbench_warnings)
add_executable(regbench ${CMAKE_CURRENT_SOURCE_DIR}/cli/main.cpp)
# An OBJECT library's objects reach only the targets that link it directly: every executable names
# regbench::methods itself, so that every method registers.
target_link_libraries(regbench PRIVATE regbench_cli regbench::methods regbench_warnings)

# regbench-mpi: `regbench run` with trials shared among MPI ranks. Only this binary links MPI.
option(REGBENCH_MPI "Build regbench-mpi when MPI is found" ON)
if(REGBENCH_MPI)
  find_package(MPI COMPONENTS CXX)
  if(MPI_CXX_FOUND)
    add_executable(regbench-mpi ${CMAKE_CURRENT_SOURCE_DIR}/mpi/regbench_mpi.cpp)
    target_link_libraries(regbench-mpi PRIVATE regbench_cli regbench::methods MPI::MPI_CXX
      regbench_warnings)
  else()
    message(STATUS "MPI not found: regbench-mpi is not built")
  endif()
endif()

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
