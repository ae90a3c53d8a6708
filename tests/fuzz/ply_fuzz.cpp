// Fuzz target: PLY point clouds (eval/point_cloud_io.h read_ply_points), ASCII and binary.
#include "fslam/eval/point_cloud_io.h"
#include "fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::filesystem::path path = fslam::fuzz::scratch_dir() / "cloud.ply";
  fslam::fuzz::write_file(path, {reinterpret_cast<const char*>(data), size});
  fslam::fuzz::expect_clean([&] { fslam::eval::read_ply_points(path); });
  return 0;
}
