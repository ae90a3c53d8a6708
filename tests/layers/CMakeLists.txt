# The include graph against the CMake link lists (scripts/check_layers.py): the tree itself, and the checker on a
# small tree with one violation of each kind it must find.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME layers.include_graph COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/check_layers.py
                                           ${PROJECT_SOURCE_DIR})
add_test(NAME layers.checker_finds_violations
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_layers_test.sh ${Python3_EXECUTABLE}
                 ${PROJECT_SOURCE_DIR}/scripts/check_layers.py)
set_tests_properties(layers.include_graph layers.checker_finds_violations PROPERTIES LABELS unit TIMEOUT 60)
