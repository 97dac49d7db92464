# core: the shared problem definition. Depends on nothing else in regbench.
file(GLOB REGBENCH_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
# Shared: one registry for the executables, the Python module and the loadable method modules
# (pagmo), which all find their pieces relative to this library (build/lib, or an installed libdir).
add_library(regbench_core SHARED ${REGBENCH_CORE_SOURCES})
add_library(regbench::core ALIAS regbench_core)
set_target_properties(regbench_core PROPERTIES OUTPUT_NAME regbench_core
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib VERSION ${PROJECT_VERSION} SOVERSION 0)
target_include_directories(regbench_core PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  PRIVATE ${GeographicLib_INCLUDE_DIRS})
target_link_libraries(regbench_core PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE ${GeographicLib_LIBRARIES} ${CMAKE_DL_LIBS} regbench_warnings)
# The objective's inner loops: sqrt must vectorise (no errno), nothing else is relaxed.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/src/objectives.cpp PROPERTIES
  COMPILE_OPTIONS "-O3;-fno-math-errno;-fopenmp-simd")

# The version and the git commit at configure time, in one generated file (only it recompiles when
# the commit moves). The commit re-configures the build: CMake watches HEAD and the branch it names.
set(REGBENCH_GIT_COMMIT unknown)
find_package(Git QUIET)
if(GIT_FOUND)
  # Only the source tree's own checkout counts, not a repository it was unpacked inside.
  execute_process(COMMAND ${GIT_EXECUTABLE} rev-parse --show-toplevel HEAD WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
    OUTPUT_VARIABLE regbench_git OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE regbench_git_status
    ERROR_QUIET)
  string(REPLACE "\n" ";" regbench_git "${regbench_git}")
  list(LENGTH regbench_git regbench_git_lines)
  set(regbench_head "")
  if(regbench_git_status EQUAL 0 AND regbench_git_lines EQUAL 2)
    list(GET regbench_git 0 regbench_toplevel)
    list(GET regbench_git 1 regbench_head)
    file(REAL_PATH "${regbench_toplevel}" regbench_toplevel)
    file(REAL_PATH "${CMAKE_SOURCE_DIR}" regbench_source)
    if(NOT regbench_toplevel STREQUAL regbench_source)
      set(regbench_head "")
    endif()
  endif()
  if(regbench_head MATCHES "^[0-9a-f]+$")
    set(REGBENCH_GIT_COMMIT ${regbench_head})
    execute_process(COMMAND ${GIT_EXECUTABLE} symbolic-ref -q HEAD WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
      OUTPUT_VARIABLE regbench_branch OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
    foreach(ref IN ITEMS HEAD ${regbench_branch})
      execute_process(COMMAND ${GIT_EXECUTABLE} rev-parse --path-format=absolute --git-path ${ref}
        WORKING_DIRECTORY ${CMAKE_SOURCE_DIR} OUTPUT_VARIABLE ref_path OUTPUT_STRIP_TRAILING_WHITESPACE
        ERROR_QUIET)
      if(EXISTS "${ref_path}")
        set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${ref_path}")
      endif()
    endforeach()
  endif()
endif()
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/src/version.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/version.cpp @ONLY)
target_sources(regbench_core PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/version.cpp)
