// Fuzz target: the 7-Scenes reader (data/readers.h open_7scenes). The input holds the pose files of two frames,
// separated by kFileSeparator; both frames have a colour image.
#include "fslam/data/readers.h"
#include "sequence_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace fslam;
  const std::vector<std::string> names = {"frame-000000.pose.txt", "frame-000001.pose.txt"};
  const std::filesystem::path root = fuzz::fresh_dir("seq-01");
  fuzz::write_parts(root, fuzz::split_files(data, size, names.size()), names);
  fuzz::write_image(root / "frame-000000.color.png");
  fuzz::write_image(root / "frame-000001.color.png");
  fuzz::expect_clean([&] { fuzz::inspect(*data::open_7scenes(root)); });
  return 0;
}
