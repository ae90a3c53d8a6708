// Fuzz target: 7-Scenes pose files (base/trajectory_io.h read_pose_matrix, and read_7scenes_trajectory over a
// folder holding the file).
#include "fslam/base/trajectory_io.h"
#include "fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::filesystem::path dir = fslam::fuzz::fresh_dir("seq-01");
  const std::filesystem::path path = dir / "frame-000000.pose.txt";
  fslam::fuzz::write_file(path, {reinterpret_cast<const char*>(data), size});
  fslam::fuzz::expect_clean([&] { fslam::base::read_pose_matrix(path); });
  fslam::fuzz::expect_clean([&] { fslam::base::read_7scenes_trajectory(dir); });
  return 0;
}
