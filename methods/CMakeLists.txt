# methods: every registration method. Each .cpp registers itself with the core's MethodRegistry at
# static-initialisation time. The archive is linked whole ($<LINK_LIBRARY:WHOLE_ARCHIVE>, through
# the interface target regbench::methods), so no registration is dropped by the linker.
#
# The pagmo methods are a loadable module (build/lib/regbench/regbench_pagmo.so): libpagmo's static
# initialisation costs more than a short command's whole run, so only a run that uses a pagmo
# method loads it. The archive carries their listing (name, description, options help), generated
# from the module itself at build time, so `regbench methods` and `help` never load it.
file(GLOB REGBENCH_METHOD_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
list(FILTER REGBENCH_METHOD_SOURCES EXCLUDE REGEX "pagmo_methods\\.cpp$")
add_library(regbench_methods_archive STATIC ${REGBENCH_METHOD_SOURCES})
set_target_properties(regbench_methods_archive PROPERTIES OUTPUT_NAME regbench_methods
  POSITION_INDEPENDENT_CODE ON ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
target_include_directories(regbench_methods_archive PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(regbench_methods_archive PUBLIC regbench::core Ceres::ceres NLopt::nlopt_cxx
  PRIVATE regbench_warnings)

add_library(regbench_methods INTERFACE)
add_library(regbench::methods ALIAS regbench_methods)
# (Export does not rename targets inside $<LINK_LIBRARY>: the installed name is spelled out.)
target_link_libraries(regbench_methods INTERFACE
  "$<BUILD_INTERFACE:$<LINK_LIBRARY:WHOLE_ARCHIVE,regbench_methods_archive>>"
  "$<INSTALL_INTERFACE:$<LINK_LIBRARY:WHOLE_ARCHIVE,regbench::methods_archive>>")

if(Pagmo_FOUND)
  add_library(regbench_pagmo MODULE ${CMAKE_CURRENT_SOURCE_DIR}/src/pagmo_methods.cpp)
  set_target_properties(regbench_pagmo PROPERTIES PREFIX "" OUTPUT_NAME regbench_pagmo
    LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib/regbench INSTALL_RPATH "$ORIGIN/..")
  target_include_directories(regbench_pagmo PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(regbench_pagmo PRIVATE regbench::core Pagmo::pagmo regbench_warnings)
  # A symbol the module needs but does not link is a build error here, not a dlopen error later.
  # Not under sanitizers or libFuzzer: their runtimes come with the executable that loads the
  # module (clang links them statically into executables only), so the module leaves them undefined.
  if(NOT REGBENCH_SANITIZE AND NOT REGBENCH_FUZZ)
    target_link_options(regbench_pagmo PRIVATE -Wl,--no-undefined)
  endif()

  # The listing: the module's own registrations, written out as placeholders.
  add_executable(regbench_list_module tools/list_module.cpp)
  target_link_libraries(regbench_list_module PRIVATE regbench::core regbench_warnings)
  set_target_properties(regbench_list_module PROPERTIES RUNTIME_OUTPUT_DIRECTORY
    ${CMAKE_CURRENT_BINARY_DIR})
  set(listing ${CMAKE_CURRENT_BINARY_DIR}/pagmo_listing.cpp)
  add_custom_command(OUTPUT ${listing}
    COMMAND regbench_list_module $<TARGET_FILE:regbench_pagmo> regbench_pagmo ${listing}
    DEPENDS regbench_list_module regbench_pagmo
    COMMENT "Listing the methods of the pagmo module")
  target_sources(regbench_methods_archive PRIVATE ${listing})
endif()
