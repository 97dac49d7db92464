# Every example is run by ctest at a small size, so that none can stop working unnoticed. Each
# starts from an empty output directory (the commands refuse to write into a full one).
function(regbench_example name)
  set(out ${CMAKE_CURRENT_BINARY_DIR}/${name})
  add_test(NAME example.${name}
    COMMAND bash -c "rm -rf \"$1\" && mkdir -p \"$1\" && shift && exec bash \"$@\"" example ${out} ${ARGN})
  set_tests_properties(example.${name} PROPERTIES TIMEOUT 600)
endfunction()
set(here ${CMAKE_CURRENT_SOURCE_DIR})
regbench_example(custom_scenario ${here}/custom_scenario/run.sh --trials 3 ${CMAKE_BINARY_DIR}/bin
  ${CMAKE_CURRENT_BINARY_DIR}/custom_scenario)
regbench_example(custom_method ${here}/custom_method/run.sh ${CMAKE_BINARY_DIR} 3
  ${CMAKE_CURRENT_BINARY_DIR}/custom_method)
if(REGBENCH_BUILD_PYTHON)
  regbench_example(analysis ${here}/analysis/run.sh ${CMAKE_BINARY_DIR}/bin ${CMAKE_BINARY_DIR}/python
    ${CMAKE_CURRENT_BINARY_DIR}/analysis 4)
endif()
