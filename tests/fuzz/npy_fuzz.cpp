// Fuzz target: .npy files (io/npy.h read_npy_header, read_npy).
#include <ATen/ATen.h>

#include "fslam/io/npy.h"
#include "fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::filesystem::path path = fslam::fuzz::scratch_dir() / "array.npy";
  fslam::fuzz::write_file(path, {reinterpret_cast<const char*>(data), size});
  fslam::fuzz::expect_clean([&] { fslam::io::read_npy_header(path); });
  fslam::fuzz::expect_clean([&] {
    const at::Tensor array = fslam::io::read_npy(path);
    if (array.numel() > 0) array.sum();  // the data must be readable where the shape says
  });
  return 0;
}
