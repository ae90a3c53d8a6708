# `cmake --install build --prefix P`: the layer libraries, the public headers, configs/, tools/ and the `fslam`
# program, and a CMake package: find_package(fslam CONFIG) gives fslam::device, fslam::geom, fslam::corr, fslam::ba,
# fslam::net, fslam::slam_core (core layers; all a FSLAM_CORE_ONLY build has, with the header-only fslam::frame and
# fslam::run_stats) and fslam::base, fslam::io, fslam::model_io, fslam::data, fslam::eval, fslam::results,
# fslam::train, fslam::slam, with their dependencies found again for the consumer
# (cmake/fslamConfig.cmake.in). Libraries are static: a consumer links what it uses and LibTorch's shared libraries.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(FSLAM_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/fslam)

# target → exported name. fslam_torch (LibTorch, OpenMP and the wheel's CUDA library paths) and fslam_opencv are
# interface targets every layer links, exported as fslam::torch_deps and fslam::opencv.
set(FSLAM_EXPORTED_TARGETS
  fslam_torch=torch_deps fslam_atomic_file=atomic_file fslam_frame=frame fslam_run_stats=run_stats fslam_device=device fslam_geom=geom fslam_corr=corr fslam_ba=ba fslam_net=net fslam_slam_core=slam_core
  fslam_opencv=opencv fslam_base=base fslam_io=io fslam_model_io=model_io fslam_data=data fslam_eval=eval fslam_results=results fslam_train=train
  fslam_slam=slam)
set(FSLAM_INSTALL_TARGETS)
foreach(pair ${FSLAM_EXPORTED_TARGETS})
  string(REPLACE "=" ";" pair ${pair})
  list(GET pair 0 target)
  list(GET pair 1 name)
  if(NOT TARGET ${target})
    continue()
  endif()
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${name})
  get_target_property(type ${target} TYPE)
  if(NOT type STREQUAL "INTERFACE_LIBRARY")
    target_include_directories(${target} PUBLIC $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  endif()
  list(APPEND FSLAM_INSTALL_TARGETS ${target})
endforeach()

install(TARGETS ${FSLAM_INSTALL_TARGETS} EXPORT fslamTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT fslamTargets NAMESPACE fslam:: DESTINATION ${FSLAM_INSTALL_CMAKEDIR})
# The benchmarks' headers stay out: their libraries (fslam_<layer>_benchmark) serve `fslam bench` and are not exported.
install(DIRECTORY ${PROJECT_SOURCE_DIR}/include/fslam DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
        PATTERN "*benchmark*" EXCLUDE PATTERN "stage_profiler.h" EXCLUDE)
# The shipped model (models/synth_cpu: the exported network and its card) beside the configs it runs with.
install(DIRECTORY ${PROJECT_SOURCE_DIR}/configs ${PROJECT_SOURCE_DIR}/models ${PROJECT_SOURCE_DIR}/tools
        DESTINATION ${CMAKE_INSTALL_DATADIR}/fslam)
if(TARGET fslam)
  # The installed program finds LibTorch and the wheel's CUDA libraries where the build found them.
  set_target_properties(fslam PROPERTIES INSTALL_RPATH_USE_LINK_PATH ON)
  install(TARGETS fslam RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()

get_filename_component(FSLAM_CONFIG_TORCH_DIR "${Torch_DIR}" ABSOLUTE)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/fslamConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/fslamConfig.cmake INSTALL_DESTINATION ${FSLAM_INSTALL_CMAKEDIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/fslamConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/fslamConfig.cmake ${PROJECT_BINARY_DIR}/fslamConfigVersion.cmake
        DESTINATION ${FSLAM_INSTALL_CMAKEDIR})
