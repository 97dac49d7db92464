# core: the shared problem definition. Depends on nothing else in regbench.
file(GLOB REGBENCH_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(regbench_core STATIC ${REGBENCH_CORE_SOURCES})
add_library(regbench::core ALIAS regbench_core)
target_include_directories(regbench_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${GeographicLib_INCLUDE_DIRS})
target_link_libraries(regbench_core PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE ${GeographicLib_LIBRARIES} regbench_warnings)
# The objective's inner loops: sqrt must vectorise (no errno), nothing else is relaxed.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/src/objectives.cpp PROPERTIES
  COMPILE_OPTIONS "-O3;-fno-math-errno;-fopenmp-simd")
