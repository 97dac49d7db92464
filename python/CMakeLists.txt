# python: the `regbench` Python package (pybind11, Debian's /usr/bin/python3). Built into
# build/python/regbench/, importable with PYTHONPATH=build/python.
set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The Python the module is built for")
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 CONFIG REQUIRED)
pybind11_add_module(regbench_python src/module.cpp)
set_target_properties(regbench_python PROPERTIES OUTPUT_NAME _regbench
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python/regbench)
target_link_libraries(regbench_python PRIVATE regbench::methods regbench::scenarios
  regbench_warnings)
# The package's Python half, linked so that an edit needs no rebuild.
file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/python/regbench)
file(GLOB REGBENCH_PYTHON_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/regbench/*.py)
foreach(source ${REGBENCH_PYTHON_SOURCES})
  get_filename_component(name ${source} NAME)
  file(CREATE_LINK ${source} ${CMAKE_BINARY_DIR}/python/regbench/${name} SYMBOLIC)
endforeach()

# Installed as <prefix>/lib/python3.X/dist-packages/regbench (on Debian's python3 path for the
# prefixes /usr/local and /usr; elsewhere PYTHONPATH=<prefix>/lib/python3.X/dist-packages). The
# module finds regbench's libraries, presets and the pagmo module relative to itself.
set(REGBENCH_PYTHON_INSTALL_DIR
  "lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/dist-packages" CACHE STRING
  "Where `cmake --install` puts the regbench Python package, relative to the prefix")
file(RELATIVE_PATH REGBENCH_PYTHON_TO_LIB ${CMAKE_INSTALL_PREFIX}/${REGBENCH_PYTHON_INSTALL_DIR}/regbench
  ${CMAKE_INSTALL_FULL_LIBDIR})
set_target_properties(regbench_python PROPERTIES INSTALL_RPATH "$ORIGIN/${REGBENCH_PYTHON_TO_LIB}")
install(TARGETS regbench_python LIBRARY DESTINATION ${REGBENCH_PYTHON_INSTALL_DIR}/regbench)
install(FILES ${REGBENCH_PYTHON_SOURCES} DESTINATION ${REGBENCH_PYTHON_INSTALL_DIR}/regbench)

if(REGBENCH_BUILD_TESTS)
  add_test(NAME python.pytest
    COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(python.pytest PROPERTIES TIMEOUT 600
    ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;REGBENCH_TEST_CLI=$<TARGET_FILE:regbench>")
endif()
