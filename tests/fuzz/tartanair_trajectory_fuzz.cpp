// Fuzz target: TartanAir pose_left.txt (base/trajectory_io.h read_tartanair_trajectory).
#include "fslam/base/trajectory_io.h"
#include "fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::filesystem::path path = fslam::fuzz::scratch_dir() / "pose_left.txt";
  fslam::fuzz::write_file(path, {reinterpret_cast<const char*>(data), size});
  fslam::fuzz::expect_clean([&] { fslam::base::read_tartanair_trajectory(path); });
  return 0;
}
