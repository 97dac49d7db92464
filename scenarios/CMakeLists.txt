# scenarios: three libraries, one per job, and an umbrella target that links them all.
#   io          data in and out: the strict JSON reader, CSV tables, SENSORS.json / PLOTS.csv,
#               estimate files, output paths, ASTERIX (decode, containers, import).
#   solve       the recorded-data solve: seeds and running a method (shared with the experiment),
#               RESULT.json, windows and their parts, the model check.
#   experiment  the experiment: scenario specs, the simulator, sweeps, the Monte Carlo driver,
#               reports, method comparisons, the IOH export, simulations as ASTERIX recordings.
# Users link regbench::scenarios (all three), or one part when that is all they need.
function(regbench_scenarios_part part)
  file(GLOB_RECURSE sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/src/*.cpp)
  add_library(regbench_scenarios_${part} STATIC ${sources})
  add_library(regbench::scenarios_${part} ALIAS regbench_scenarios_${part})
  target_link_libraries(regbench_scenarios_${part} PUBLIC regbench::core PRIVATE regbench_warnings)
  target_include_directories(regbench_scenarios_${part} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/${part}/include>)
  set_target_properties(regbench_scenarios_${part} PROPERTIES EXPORT_NAME scenarios_${part})
endfunction()
regbench_scenarios_part(io)
regbench_scenarios_part(solve)
regbench_scenarios_part(experiment)
# One way: io <- solve <- experiment. The experiment runs its methods with the solve's run_method
# and seeds (method_run.hpp), and `run --window` solves each trial window by window.
target_link_libraries(regbench_scenarios_solve PUBLIC regbench_scenarios_io)
# GeographicLib: the simulator converts every target position with one LocalCartesian.
target_link_libraries(regbench_scenarios_experiment PUBLIC regbench_scenarios_io regbench_scenarios_solve
  PRIVATE ${GeographicLib_LIBRARIES})

add_library(regbench_scenarios INTERFACE)
add_library(regbench::scenarios ALIAS regbench_scenarios)
target_link_libraries(regbench_scenarios INTERFACE regbench_scenarios_io regbench_scenarios_solve
  regbench_scenarios_experiment)
set_target_properties(regbench_scenarios PROPERTIES EXPORT_NAME scenarios)
