# Installs the build into a temporary prefix and builds an outside project against it.
add_test(NAME install.consumer COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run.sh ${CMAKE_BINARY_DIR})
set_tests_properties(install.consumer PROPERTIES TIMEOUT 600)
