# One GoogleTest executable per test_*.cpp, each test discovered by ctest.
find_package(GTest REQUIRED)
include(GoogleTest)
file(GLOB REGBENCH_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(src ${REGBENCH_TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE regbench::methods regbench::scenarios GTest::gtest_main
    regbench_warnings)
  target_compile_definitions(${name} PRIVATE REGBENCH_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
    REGBENCH_BINARY_DIR="${CMAKE_BINARY_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900)
endforeach()

# regbench-mpi against a one-process run, under mpirun -n 2 (when MPI was found).
if(TARGET regbench-mpi AND MPIEXEC_EXECUTABLE)
  add_test(NAME Mpi.EqualsLocalRunAndResumes
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mpi/mpi_equals_local.sh ${CMAKE_BINARY_DIR}/bin ${MPIEXEC_EXECUTABLE})
  set_tests_properties(Mpi.EqualsLocalRunAndResumes PROPERTIES TIMEOUT 900)
endif()

add_subdirectory(install)
