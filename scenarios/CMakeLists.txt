# scenarios: scenario specs, the simulator, the Monte Carlo driver, recorded-data I/O and reports.
file(GLOB REGBENCH_SCENARIO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/asterix/*.cpp)
if(NOT REGBENCH_SCENARIO_SOURCES)  # while the library is being written
  set(REGBENCH_SCENARIO_SOURCES ${CMAKE_CURRENT_BINARY_DIR}/empty.cpp)
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/empty.cpp "")
endif()
add_library(regbench_scenarios STATIC ${REGBENCH_SCENARIO_SOURCES})
add_library(regbench::scenarios ALIAS regbench_scenarios)
# GeographicLib: the simulator converts every target position with one LocalCartesian.
target_link_libraries(regbench_scenarios PUBLIC regbench::core PRIVATE ${GeographicLib_LIBRARIES} regbench_warnings)
target_include_directories(regbench_scenarios PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
