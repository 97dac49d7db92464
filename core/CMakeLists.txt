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
