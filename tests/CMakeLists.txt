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

# Every relative link of the Markdown files names a file that exists, and every "FILE.md §n" citation
# of a docs/ page (or scenarios/FORMAT.md) a section the page has.
add_test(NAME Docs.Links COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/scripts/check_links.py ${CMAKE_SOURCE_DIR})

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

# One smoke run per bench/*.sh script that results/ or the README rely on, at a small size, its output
# in a scratch directory (tests/bench_script_smoke.sh): a script that fails, writes nothing, or whose
# own checks report a failure in its output (a solve's "error:" row, "same bytes: NO", no figure)
# fails the suite, so that a script cannot rot unseen between regenerations of results/.
function(regbench_script_smoke name)
  cmake_parse_arguments(S "" "" "EXPECT;ARGS" ${ARGN})
  set(expect)
  foreach(f ${S_EXPECT})
    list(APPEND expect --expect ${f})
  endforeach()
  add_test(NAME BenchScript.${name}
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/bench_script_smoke.sh ${CMAKE_SOURCE_DIR}/bench/${name}.sh ${expect}
            -- ${S_ARGS})
  set_tests_properties(BenchScript.${name} PROPERTIES TIMEOUT 900 LABELS smoke
    ENVIRONMENT "REGBENCH_BUILD_DIR=${CMAKE_BINARY_DIR}"
    FAIL_REGULAR_EXPRESSION "error: |same bytes: NO|no figure|unknown argument")
endfunction()
regbench_script_smoke(ceres_ml_memory ARGS 3 6)
regbench_script_smoke(drift_power EXPECT power.md power.png ARGS --out @OUT@ --trials 2)
regbench_script_smoke(drift_series EXPECT series.md series.csv series.json
  ARGS --out @OUT@ --preset network-hour --hours 0.05 --window 90)
regbench_script_smoke(drift_tracking EXPECT tracking.md tracking.png ARGS --out @OUT@ --trials 2)
regbench_script_smoke(import_speed EXPECT import.md ARGS --presets ssr-3d --runs 1 --out @OUT@/import.md)
regbench_script_smoke(model_bias EXPECT model_bias.md ARGS --out @OUT@ --duration 120)
regbench_script_smoke(peer_compare EXPECT peer.md peer.csv ARGS --out @OUT@ --repeats 1)
regbench_script_smoke(scale EXPECT scale.csv ARGS --out @OUT@ --durations 60 --methods ml-track,ceres-ml --threads 2)
regbench_script_smoke(startup ARGS -n 2)
regbench_script_smoke(window_test_rates EXPECT README.md ARGS --out @OUT@ --trials 1)
if(REGBENCH_BUILD_BENCH)
  regbench_script_smoke(scale_bench EXPECT bench_scale.md ARGS --out @OUT@ --filter ^BM_SolveNetwork/ml-track/10000/)
endif()

add_subdirectory(install)
