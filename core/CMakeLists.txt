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
  execute_process(COMMAND ${GIT_EXECUTABLE} rev-parse HEAD WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
    OUTPUT_VARIABLE regbench_head OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE regbench_git_status
    ERROR_QUIET)
  if(regbench_git_status EQUAL 0 AND regbench_head MATCHES "^[0-9a-f]+$")
    set(REGBENCH_GIT_COMMIT ${regbench_head})
    foreach(ref HEAD "")
      if(ref STREQUAL "")
        execute_process(COMMAND ${GIT_EXECUTABLE} symbolic-ref -q HEAD WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
          OUTPUT_VARIABLE ref OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
      endif()
      if(NOT ref STREQUAL "")
        execute_process(COMMAND ${GIT_EXECUTABLE} rev-parse --path-format=absolute --git-path ${ref}
          WORKING_DIRECTORY ${CMAKE_SOURCE_DIR} OUTPUT_VARIABLE ref_path OUTPUT_STRIP_TRAILING_WHITESPACE
          ERROR_QUIET)
        if(EXISTS "${ref_path}")
          set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${ref_path}")
        endif()
      endif()
    endforeach()
  endif()
endif()
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/src/version.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/version.cpp @ONLY)
target_sources(regbench_core PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/version.cpp)
