// Fuzz target: intrinsics files "fx fy cx cy [k1 k2 p1 p2 [k3]]" (data/readers.h read_calibration_file), and the
// image-folder reader that builds its camera (and undistortion) from one.
#include "fslam/data/readers.h"
#include "sequence_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace fslam;
  const std::filesystem::path dir = fuzz::fresh_dir("images");
  const std::filesystem::path path = dir / "calibration.txt";
  fuzz::write_file(path, {reinterpret_cast<const char*>(data), size});
  fuzz::write_image(dir / "000001.png");
  fuzz::expect_clean([&] { data::read_calibration_file(path, 640, 480); });
  fuzz::expect_clean([&] { fuzz::inspect(*data::open_image_folder(dir)); });
  return 0;
}
