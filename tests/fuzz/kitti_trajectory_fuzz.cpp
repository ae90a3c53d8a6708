// Fuzz target: KITTI pose files (base/trajectory_io.h read_kitti_trajectory: 3x4 matrices projected onto SO(3)).
#include "fslam/base/trajectory_io.h"
#include "fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::filesystem::path path = fslam::fuzz::scratch_dir() / "poses.txt";
  fslam::fuzz::write_file(path, {reinterpret_cast<const char*>(data), size});
  fslam::fuzz::expect_clean([&] { fslam::base::read_kitti_trajectory(path); });
  return 0;
}
