// Fuzz target: TUM trajectory files (base/trajectory_io.h), strict (evo) and tolerant (TUM tools) parsing, and the
// format detection of read_trajectory.
#include "fslam/base/trajectory_io.h"
#include "fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace fslam;
  const std::filesystem::path path = fslam::fuzz::scratch_dir() / "trajectory.txt";
  fslam::fuzz::write_file(path, {reinterpret_cast<const char*>(data), size});
  fslam::fuzz::expect_clean([&] { base::read_tum_trajectory(path, /*strict=*/true); });
  fslam::fuzz::expect_clean([&] { base::read_tum_trajectory(path, /*strict=*/false); });
  fslam::fuzz::expect_clean([&] { base::read_tum_trajectory(path, false, base::StampUnit::kNanoseconds); });
  fslam::fuzz::expect_clean([&] { base::read_trajectory(path); });
  return 0;
}
