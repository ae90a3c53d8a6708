// Fuzz target: PLY point clouds (base/ply.h read_ply), ASCII and binary.
#include "fslam/base/ply.h"
#include "fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::filesystem::path path = fslam::fuzz::scratch_dir() / "cloud.ply";
  fslam::fuzz::write_file(path, {reinterpret_cast<const char*>(data), size});
  fslam::fuzz::expect_clean([&] { fslam::base::read_ply(path); });
  return 0;
}
