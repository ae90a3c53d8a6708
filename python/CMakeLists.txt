# The Python module `fslam` (docs/python.md): the extension fslam._fslam (pybind11 from the torch wheel, torch's
# tensor casters, linked against the same LibTorch as the layer libraries) and the package files beside it, laid out
# as an importable package in ${PROJECT_BINARY_DIR}/python/fslam. Skipped with a message when FSLAM_PYTHON (the
# venv's interpreter, scripts/build.sh passes it) or its headers are missing; the pytest entry then reports a skip.
set(FSLAM_PYTHON_PACKAGE_DIR ${CMAKE_CURRENT_BINARY_DIR}/fslam)
set(FSLAM_TORCH_PYTHON_LIBRARY ${TORCH_INSTALL_PREFIX}/lib/libtorch_python.so)

set(FSLAM_PYTHON_MISSING "")
if(NOT FSLAM_PYTHON)
  set(FSLAM_PYTHON_MISSING "FSLAM_PYTHON is not set")
else()
  set(Python3_EXECUTABLE ${FSLAM_PYTHON})
  find_package(Python3 COMPONENTS Interpreter Development.Module)
  if(NOT Python3_Development.Module_FOUND)
    set(FSLAM_PYTHON_MISSING "no Python headers for ${FSLAM_PYTHON} (apt: python3-dev)")
  elseif(NOT EXISTS ${FSLAM_TORCH_PYTHON_LIBRARY} OR NOT EXISTS ${TORCH_INSTALL_PREFIX}/include/pybind11)
    set(FSLAM_PYTHON_MISSING "LibTorch at ${TORCH_INSTALL_PREFIX} is not a torch wheel (no libtorch_python, pybind11)")
  endif()
endif()

if(FSLAM_PYTHON_MISSING)
  message(STATUS "fslam: Python module not built: ${FSLAM_PYTHON_MISSING}")
  if(FSLAM_BUILD_TESTS)
    add_test(NAME python.pytest COMMAND sh -c "echo 'skipped: the Python module was not built: $0'; exit 77"
                                            "${FSLAM_PYTHON_MISSING}")
    set_tests_properties(python.pytest PROPERTIES LABELS unit SKIP_RETURN_CODE 77)
  endif()
  return()
endif()
message(STATUS "fslam: Python module for ${Python3_EXECUTABLE} (${Python3_VERSION}) in ${FSLAM_PYTHON_PACKAGE_DIR}")

Python3_add_library(fslam_python MODULE WITH_SOABI
  src/module.cpp
  src/eval_bindings.cpp
  src/slam_bindings.cpp
  src/net_bindings.cpp
  src/ply_bindings.cpp)
set_target_properties(fslam_python PROPERTIES OUTPUT_NAME _fslam LIBRARY_OUTPUT_DIRECTORY ${FSLAM_PYTHON_PACKAGE_DIR}
                                              CXX_VISIBILITY_PRESET hidden)
target_include_directories(fslam_python PRIVATE ${PROJECT_SOURCE_DIR}/include)
target_compile_options(fslam_python PRIVATE ${FSLAM_WARNINGS})
target_link_libraries(fslam_python PRIVATE fslam_slam ${FSLAM_TORCH_PYTHON_LIBRARY})
target_compile_definitions(fslam_python PRIVATE FSLAM_VERSION="${PROJECT_VERSION}")
fslam_use_spdlog(fslam_python)
# The package's Python files next to the extension (copied again whenever they change).
foreach(file __init__.py __init__.pyi py.typed)
  configure_file(fslam/${file} ${FSLAM_PYTHON_PACKAGE_DIR}/${file} COPYONLY)
endforeach()

if(FSLAM_BUILD_TESTS)
  add_test(NAME python.pytest
           COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set(environment PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR} FSLAM_BINARY=$<TARGET_FILE:fslam>
                  FSLAM_SOURCE_DIR=${PROJECT_SOURCE_DIR})
  # COST: the longest entries start first on a clean clone (CTest has no timings of an earlier run there, and a
  # 75 s entry started last leaves one core idle at the end).
  set_tests_properties(python.pytest PROPERTIES LABELS unit TIMEOUT 300 ENVIRONMENT "${environment}" COST 100)
endif()
