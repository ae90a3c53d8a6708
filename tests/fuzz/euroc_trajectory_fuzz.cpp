// Fuzz target: EuRoC csv trajectories (base/trajectory_io.h read_euroc_trajectory, and detection by extension).
#include "fslam/base/trajectory_io.h"
#include "fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace fslam;
  const std::filesystem::path path = fslam::fuzz::scratch_dir() / "data.csv";
  fslam::fuzz::write_file(path, {reinterpret_cast<const char*>(data), size});
  fslam::fuzz::expect_clean([&] { base::read_euroc_trajectory(path); });
  fslam::fuzz::expect_clean([&] { base::read_trajectory(path); });
  return 0;
}
