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
# A windowed solve: one process = the Slurm array's parts and merge = regbench-mpi (with MPI).
if(TARGET regbench-mpi AND MPIEXEC_EXECUTABLE)
  set(REGBENCH_WINDOWED_MPI ${MPIEXEC_EXECUTABLE})
endif()
add_test(NAME Windowed.SolveEqualEverywhere
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mpi/windowed_solve_everywhere.sh ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR}/bin
    ${REGBENCH_WINDOWED_MPI})
set_tests_properties(Windowed.SolveEqualEverywhere PROPERTIES TIMEOUT 900)
# `solve --window` on constant, stepping and drifting biases from a simulator of the test's own
# (numpy, not the project's generator): windows, fusion and both tests against that truth, and
# regbench-mpi under mpirun -n 2 equal to one process (with MPI). `ctest -L independent`.
add_test(NAME Windowed.IndependentSimulator
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/independent_drift.py ${CMAKE_BINARY_DIR}/bin
    ${REGBENCH_WINDOWED_MPI})
set_tests_properties(Windowed.IndependentSimulator PROPERTIES TIMEOUT 600 LABELS "independent;drift")
# A tracking run: the CLI = Python = regbench-mpi track under mpirun -n 1 and -n 2 (with MPI).
add_test(NAME Track.EqualEverywhere
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mpi/track_everywhere.sh ${CMAKE_BINARY_DIR}/bin ${CMAKE_BINARY_DIR}/python
    ${REGBENCH_WINDOWED_MPI})
set_tests_properties(Track.EqualEverywhere PROPERTIES TIMEOUT 900)

# The hostile probe's findings replayed through the binary (and the Python module): each must be
# a clear error or a right answer (tests/hostile_replay.py lists them).
add_test(NAME Hostile.Replay COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/hostile_replay.py ${CMAKE_BINARY_DIR}/bin)
set_tests_properties(Hostile.Replay PROPERTIES TIMEOUT 600 ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python")

# The scripts' trials.csv column names (scripts/trial_columns.py) and the Python package's
# (python/regbench/tidy.py) against trial_columns.hpp, which the writer uses.
add_test(NAME Scripts.TrialColumns COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_trial_columns.py)

# One smoke run per Google Benchmark family, at its smallest size, so that a benchmark that aborts
# or reports an error (guarded.hpp) fails the suite. bench_methods registers the smallest sizes
# itself (--smoke, one iteration each); the others pick theirs by filter, with a short minimum time
# where the family sets none.
if(REGBENCH_BUILD_BENCH)
  function(regbench_bench_smoke exe family)
    add_test(NAME BenchSmoke.${exe}.${family} COMMAND ${exe} ${ARGN} --benchmark_min_time=0.01)
    set_tests_properties(BenchSmoke.${exe}.${family} PROPERTIES TIMEOUT 600 LABELS smoke
      FAIL_REGULAR_EXPRESSION "ERROR OCCURRED;Failed to match any benchmarks")
  endfunction()
  foreach(family Solve CeresOnTwoRadars3D CeresMlForm TwoRadars2000Plots3D MlTrackScaling GaVsPagmoSga
                 Scaling MonteCarloTrial)
    regbench_bench_smoke(bench_methods ${family} --smoke --benchmark_filter=^${family}/)
  endforeach()
  foreach(family PaperMeanDistance PaperMeanDistanceDirect PairwiseSumOfSquares PairwiseJacobian
                 MlSumOfSquares MlProfile)
    regbench_bench_smoke(bench_objectives ${family} --benchmark_filter=^BM_${family}/N:2/M:100/)
  endforeach()
  regbench_bench_smoke(bench_alignment Align --benchmark_filter=^BM_Align/N:2/M:100/)
  regbench_bench_smoke(bench_paper_ga PaperGaDefaultRun --benchmark_filter=^BM_PaperGaDefaultRun/)
  regbench_bench_smoke(bench_paper_ga MeanDistance --benchmark_filter=^BM_MeanDistance$)
  regbench_bench_smoke(bench_paper_ga MeanDistanceDirect --benchmark_filter=^BM_MeanDistanceDirect$)
  regbench_bench_smoke(bench_asterix Decode --benchmark_filter=^BM_Decode/targets:40/)
  regbench_bench_smoke(bench_asterix Import --benchmark_filter=^BM_Import/targets:40/)
  regbench_bench_smoke(bench_asterix ImportFile --benchmark_filter=^BM_ImportFile/targets:40/)
  foreach(method ml-track ceres-ml)
    regbench_bench_smoke(bench_scale SolveNetwork.${method} --benchmark_filter=^BM_SolveNetwork/${method}/10000/)
  endforeach()
  # A benchmark that throws (here: an option ml-track refuses) is reported, and the binary goes on.
  add_test(NAME BenchGuard.bench_methods.ReportsAThrowingBenchmark
    COMMAND bench_methods --smoke --benchmark_filter=^MlTrackScaling/straight/)
  set_tests_properties(BenchGuard.bench_methods.ReportsAThrowingBenchmark PROPERTIES TIMEOUT 60
    ENVIRONMENT "REGBENCH_BENCH_ML_TRACK_OPTIONS={\"no_such_option\": 1}"
    PASS_REGULAR_EXPRESSION "ERROR OCCURRED: 'field 'ml-track.no_such_option'")
endif()

add_subdirectory(install)
