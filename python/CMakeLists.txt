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
file(CREATE_LINK ${CMAKE_CURRENT_SOURCE_DIR}/regbench/__init__.py
  ${CMAKE_BINARY_DIR}/python/regbench/__init__.py SYMBOLIC)

if(REGBENCH_BUILD_TESTS)
  add_test(NAME python.pytest
    COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(python.pytest PROPERTIES TIMEOUT 600
    ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;REGBENCH_TEST_CLI=$<TARGET_FILE:regbench>")
endif()
