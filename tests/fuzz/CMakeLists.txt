# Fuzz targets of the readers of outside data (docs/fuzzing.md). Each <target>_fuzz.cpp defines
# LLVMFuzzerTestOneInput; FSLAM_FUZZ=ON (clang) links each into a libFuzzer executable, and the default suite
# replays the seed corpus and the regression inputs through the same functions, compiled into one executable.

# The readers are application layers.
if(FSLAM_CORE_ONLY)
  return()
endif()

# Targets that need only fslam_eval (no LibTorch), and those that need the LibTorch layers.
set(FSLAM_FUZZ_EVAL_TARGETS ply tum_trajectory euroc_trajectory kitti_trajectory tartanair_trajectory pose_matrix)
set(FSLAM_FUZZ_TORCH_TARGETS npy calibration tum_sequence euroc_sequence seven_scenes_sequence config model_file
                             prior_weights)
set(FSLAM_FUZZ_TARGETS ${FSLAM_FUZZ_EVAL_TARGETS} ${FSLAM_FUZZ_TORCH_TARGETS})
set(FSLAM_FUZZ_TORCH_DEPS fslam_data fslam_model_io fslam::opencv)

if(FSLAM_FUZZ)
  foreach(target ${FSLAM_FUZZ_TARGETS})
    add_executable(${target}_fuzz ${target}_fuzz.cpp)
    target_link_options(${target}_fuzz PRIVATE -fsanitize=fuzzer)
    if(target IN_LIST FSLAM_FUZZ_EVAL_TARGETS)
      target_link_libraries(${target}_fuzz PRIVATE fslam_eval)
      target_include_directories(${target}_fuzz PRIVATE ${PROJECT_SOURCE_DIR}/include)
      target_compile_options(${target}_fuzz PRIVATE ${FSLAM_WARNINGS})
    else()
      target_link_libraries(${target}_fuzz PRIVATE ${FSLAM_FUZZ_TORCH_DEPS})
      fslam_setup_target(${target}_fuzz)
    endif()
  endforeach()
  add_custom_target(fslam_fuzz_targets)
  foreach(target ${FSLAM_FUZZ_TARGETS})
    add_dependencies(fslam_fuzz_targets ${target}_fuzz)
  endforeach()
endif()

# The replay: every target's entry point renamed fslam_fuzz_<target> (a property of the sources, hence not in a
# fuzz tree, whose executables replay by themselves: `<target>_fuzz DIR -runs=0`), and a main that looks them up.
if(FSLAM_BUILD_TESTS AND NOT FSLAM_FUZZ)
  set(replay_sources replay_main.cpp)
  set(replay_table "")
  foreach(target ${FSLAM_FUZZ_TARGETS})
    list(APPEND replay_sources ${target}_fuzz.cpp)
    set_source_files_properties(${target}_fuzz.cpp PROPERTIES
                                COMPILE_DEFINITIONS LLVMFuzzerTestOneInput=fslam_fuzz_${target})
    string(APPEND replay_table "FSLAM_FUZZ_TARGET(${target})\n")
  endforeach()
  file(CONFIGURE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/fuzz_targets.inc CONTENT "${replay_table}")
  add_executable(fslam_fuzz_replay ${replay_sources})
  target_link_libraries(fslam_fuzz_replay PRIVATE fslam_eval ${FSLAM_FUZZ_TORCH_DEPS})
  target_include_directories(fslam_fuzz_replay PRIVATE ${CMAKE_CURRENT_BINARY_DIR})
  fslam_setup_target(fslam_fuzz_replay)
  foreach(target ${FSLAM_FUZZ_TARGETS})
    add_test(NAME fuzz.replay.${target}
             COMMAND fslam_fuzz_replay ${target} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${target}
                     ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${target})
    set_tests_properties(fuzz.replay.${target} PROPERTIES LABELS unit TIMEOUT 120)
  endforeach()
endif()
