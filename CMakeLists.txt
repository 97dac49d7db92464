cmake_minimum_required(VERSION 3.25)
project(regbench VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# The hot paths are written for the vector units of the machine they run on; results are still
# bit-identical across thread counts because no reduction order depends on the thread count.
option(REGBENCH_NATIVE "Compile for the host CPU (-march=native)" ON)
option(REGBENCH_BUILD_TESTS "Build the GoogleTest suites" ON)
option(REGBENCH_BUILD_BENCH "Build the Google Benchmark executables" ON)
# Sanitizers for every file and executable of the build, a list: "address;undefined" for ASan and
# UBSan (scripts/test_sanitized.sh), empty for none.
set(REGBENCH_SANITIZE "" CACHE STRING "Sanitizers of the whole build, e.g. address;undefined")
# libFuzzer targets of tests/fuzz (clang only; scripts/fuzz.sh): every file gets the fuzzer's
# coverage instrumentation, and a sanitizer report aborts (so that libFuzzer records it).
option(REGBENCH_FUZZ "Build the libFuzzer targets in tests/fuzz (clang)" OFF)

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
list(APPEND CMAKE_MODULE_PATH /usr/share/cmake/geographiclib)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Ceres REQUIRED)
# Debian ships two configs named NLopt (C and C++); the C++ one provides NLopt::nlopt_cxx.
find_package(NLopt REQUIRED CONFIG
  HINTS /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/cmake/nlopt_cxx /usr/lib/cmake/nlopt_cxx)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(GeographicLib REQUIRED)
find_package(Threads REQUIRED)
find_package(Pagmo REQUIRED)

# Debian's libceres.a is built for baseline x86-64, where Eigen aligns to 16 bytes and takes heap
# blocks straight from malloc. Eigen's allocation functions are inline, so the linker keeps one copy
# for the whole program; every file of ours must therefore allocate as libceres.a does, or a matrix
# allocated by one copy is freed by the other (a crash whose place moves with unrelated edits).
# EIGEN_MAX_ALIGN_BYTES=16 fixes the alignment; with -march=native, Eigen would still switch to its
# own over-aligning allocator, so there it also gets EIGEN_DONT_VECTORIZE. Our hot loops are plain
# arrays that GCC vectorises for the host either way. regbench/core/eigen_abi.hpp checks it.
# EIGEN_MALLOC_ALREADY_ALIGNED=1 says so explicitly (glibc's malloc is 16-byte aligned on x86-64);
# Eigen would otherwise turn it off under AddressSanitizer and bring the clash back there.
add_compile_definitions(EIGEN_MAX_ALIGN_BYTES=16 EIGEN_MAX_STATIC_ALIGN_BYTES=16
  EIGEN_MALLOC_ALREADY_ALIGNED=1)
if(REGBENCH_NATIVE)
  add_compile_definitions(EIGEN_DONT_VECTORIZE)
endif()

if(REGBENCH_SANITIZE)
  list(JOIN REGBENCH_SANITIZE "," regbench_sanitizers)
  add_compile_options(-fsanitize=${regbench_sanitizers} -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${regbench_sanitizers})
endif()
if(REGBENCH_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "REGBENCH_FUZZ needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link -fno-sanitize-recover=all)
endif()

add_library(regbench_warnings INTERFACE)
target_compile_options(regbench_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
  -Wno-sign-conversion
  # GCC 12 reports Eigen's AVX-512 packet code as maybe-uninitialized / out of bounds (known false
  # positives of the middle end on inlined intrinsics).
  $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized> -Wno-array-bounds)
if(REGBENCH_NATIVE)
  target_compile_options(regbench_warnings INTERFACE -march=native)
endif()

add_subdirectory(core)
add_subdirectory(methods)
add_subdirectory(scenarios)
add_subdirectory(bench)
if(REGBENCH_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

# Position-independent code throughout: the core is a shared library and the static archives also
# go into the Python module. -fno-semantic-interposition keeps the inlining of -fPIE (a public
# function may still be inlined within its file), so the code, and every result, stays as it was.
set(REGBENCH_SCENARIO_PARTS regbench_scenarios_io regbench_scenarios_solve regbench_scenarios_experiment)
set_target_properties(regbench_methods_archive ${REGBENCH_SCENARIO_PARTS} PROPERTIES
  POSITION_INDEPENDENT_CODE ON)
foreach(t regbench_core regbench_methods_archive ${REGBENCH_SCENARIO_PARTS})
  target_compile_options(${t} PRIVATE -fno-semantic-interposition)
endforeach()
if(TARGET regbench_pagmo)
  add_dependencies(regbench regbench_pagmo)
endif()
# The tests check geometry against GeographicLib directly; a shared core no longer passes its
# private link on, so the build tree's users get it here (an installed core needs no such link).
target_link_libraries(regbench_core INTERFACE $<BUILD_INTERFACE:${GeographicLib_LIBRARIES}>)

# ---------------------------------------------------------------------------------------------
# Run-time data and installation. The build tree mirrors the installed layout: build/bin,
# build/lib (+ lib/regbench/ for modules) and build/share/regbench/{presets,scripts}, the latter
# links to the sources, so that every piece is found relative to the core library in both.
include(GNUInstallDirs)
file(RELATIVE_PATH REGBENCH_LIB_TO_DATA ${CMAKE_INSTALL_FULL_LIBDIR}
  ${CMAKE_INSTALL_FULL_DATADIR}/regbench)
file(RELATIVE_PATH REGBENCH_BIN_TO_LIB ${CMAKE_INSTALL_FULL_BINDIR} ${CMAKE_INSTALL_FULL_LIBDIR})
target_compile_definitions(regbench_core PRIVATE REGBENCH_LIB_TO_DATA="${REGBENCH_LIB_TO_DATA}")
file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/share/regbench)
file(CREATE_LINK ${CMAKE_SOURCE_DIR}/scenarios/presets ${CMAKE_BINARY_DIR}/share/regbench/presets
  SYMBOLIC)
file(CREATE_LINK ${CMAKE_SOURCE_DIR}/scripts ${CMAKE_BINARY_DIR}/share/regbench/scripts SYMBOLIC)

# An outside project compiles regbench's headers with the Eigen settings libceres.a needs (above).
target_compile_definitions(regbench_core INTERFACE
  $<INSTALL_INTERFACE:EIGEN_MAX_ALIGN_BYTES=16;EIGEN_MAX_STATIC_ALIGN_BYTES=16;EIGEN_MALLOC_ALREADY_ALIGNED=1>)
if(REGBENCH_NATIVE)
  target_compile_definitions(regbench_core INTERFACE $<INSTALL_INTERFACE:EIGEN_DONT_VECTORIZE>)
endif()
set_target_properties(regbench_core PROPERTIES EXPORT_NAME core)
set_target_properties(regbench_methods_archive PROPERTIES EXPORT_NAME methods_archive)
set_target_properties(regbench_methods PROPERTIES EXPORT_NAME methods)
set_target_properties(regbench_warnings PROPERTIES EXPORT_NAME warnings)
set_target_properties(regbench PROPERTIES INSTALL_RPATH "$ORIGIN/${REGBENCH_BIN_TO_LIB}")
install(TARGETS regbench_core regbench_methods_archive regbench_methods regbench_scenarios
    ${REGBENCH_SCENARIO_PARTS} regbench_warnings EXPORT regbenchTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS regbench RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
if(TARGET regbench-mpi)  # beside regbench, finding the libraries, presets and modules the same way
  set_target_properties(regbench-mpi PROPERTIES INSTALL_RPATH "$ORIGIN/${REGBENCH_BIN_TO_LIB}")
  install(TARGETS regbench-mpi RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
set(REGBENCH_HAVE_PAGMO OFF)
if(TARGET regbench_pagmo)
  set(REGBENCH_HAVE_PAGMO ON)
  install(TARGETS regbench_pagmo LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/regbench)
endif()
install(DIRECTORY core/include/ methods/include/ scenarios/io/include/ scenarios/solve/include/
    scenarios/experiment/include/
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY scenarios/presets DESTINATION ${CMAKE_INSTALL_DATADIR}/regbench)
file(GLOB REGBENCH_PLOT_SCRIPTS ${CMAKE_SOURCE_DIR}/scripts/*.py)
install(FILES ${REGBENCH_PLOT_SCRIPTS} DESTINATION ${CMAKE_INSTALL_DATADIR}/regbench/scripts)
install(FILES LICENSE DESTINATION ${CMAKE_INSTALL_DATADIR}/doc/regbench)
install(EXPORT regbenchTargets NAMESPACE regbench::
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/regbench)
include(CMakePackageConfigHelpers)
configure_file(cmake/regbenchConfig.cmake.in ${CMAKE_BINARY_DIR}/regbenchConfig.cmake @ONLY)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/regbenchConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/regbenchConfig.cmake ${CMAKE_BINARY_DIR}/regbenchConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/regbench)

option(REGBENCH_BUILD_PYTHON "Build the Python package (pybind11)" ON)
if(REGBENCH_BUILD_PYTHON)
  add_subdirectory(python)
endif()

if(REGBENCH_BUILD_TESTS OR REGBENCH_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
if(REGBENCH_BUILD_TESTS)
  add_subdirectory(examples)
endif()
