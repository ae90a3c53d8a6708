// Fuzz target: `model.fslam` files and training checkpoints (io/model_file.h load_inference_model): torch archives
// (zip) read by LibTorch, then checked entry by entry.
#include "fslam/io/model_file.h"
#include "fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::filesystem::path path = fslam::fuzz::scratch_dir() / "model.fslam";
  fslam::fuzz::write_file(path, {reinterpret_cast<const char*>(data), size});
  fslam::fuzz::expect_clean([&] { fslam::io::load_inference_model(path); });
  return 0;
}
