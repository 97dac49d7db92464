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
find_package(Pagmo QUIET)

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
if(REGBENCH_BUILD_TESTS OR REGBENCH_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
