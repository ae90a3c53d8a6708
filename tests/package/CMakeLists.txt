# The installed package: `cmake --install` into a prefix outside the source and build trees, then examples/ built
# against it with find_package(fslam) and run (package_test.sh).
add_test(NAME package.install_and_examples
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/package_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
# COST: start among the first (python/CMakeLists.txt says why).
set_tests_properties(package.install_and_examples PROPERTIES LABELS unit TIMEOUT 900 COST 90)
