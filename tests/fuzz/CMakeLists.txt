# Fuzz targets: every tests/fuzz/fuzz_<name>.cpp defines LLVMFuzzerTestOneInput.
#  - REGBENCH_FUZZ=ON (clang, scripts/fuzz.sh): each becomes a libFuzzer executable fuzz_<name>
#    (-fsanitize=fuzzer; every file of the build carries the coverage instrumentation).
#  - otherwise (the normal build): each is linked with replay_main.cpp and ctest runs it on its
#    seed corpus, corpus/<name>/, and its saved findings, regressions/<name>/ (test fuzz_replay_<name>).
file(GLOB REGBENCH_FUZZ_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp)
foreach(src ${REGBENCH_FUZZ_SOURCES})
  get_filename_component(target ${src} NAME_WE)
  string(REGEX REPLACE "^fuzz_" "" name ${target})
  if(REGBENCH_FUZZ)
    add_executable(${target} ${src})
    target_link_options(${target} PRIVATE -fsanitize=fuzzer)
  else()
    add_executable(${target} ${src} ${CMAKE_CURRENT_SOURCE_DIR}/replay_main.cpp)
    add_test(NAME fuzz_replay_${name} COMMAND ${target} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name}
      ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name})
    set_tests_properties(fuzz_replay_${name} PROPERTIES TIMEOUT 600)
  endif()
  target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${target} PRIVATE regbench::scenarios regbench_warnings)
  # Only the targets that make or run methods need them; the readers' targets stay small to build and fast to run.
  if(name STREQUAL "solve" OR name STREQUAL "options" OR name STREQUAL "method_values")
    target_link_libraries(${target} PRIVATE regbench::methods)
  endif()
endforeach()
