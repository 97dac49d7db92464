# methods: every registration method. Each .cpp registers itself with the core's MethodRegistry at
# static-initialisation time; an OBJECT library keeps every object file in every executable that
# links it, so no registration is dropped by the linker.
file(GLOB REGBENCH_METHOD_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
if(NOT Pagmo_FOUND)
  list(FILTER REGBENCH_METHOD_SOURCES EXCLUDE REGEX "pagmo_.*\\.cpp$")
endif()
add_library(regbench_methods OBJECT ${REGBENCH_METHOD_SOURCES})
add_library(regbench::methods ALIAS regbench_methods)
target_include_directories(regbench_methods PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(regbench_methods PUBLIC regbench::core Ceres::ceres NLopt::nlopt_cxx
  PRIVATE regbench_warnings)
if(Pagmo_FOUND)
  target_link_libraries(regbench_methods PUBLIC Pagmo::pagmo)
endif()
