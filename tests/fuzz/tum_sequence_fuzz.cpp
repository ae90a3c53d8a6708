// Fuzz target: the TUM RGB-D and ETH3D readers (data/readers.h open_tum, open_eth3d). The input holds the sequence's
// text files, in this order, separated by kFileSeparator: rgb.txt, depth.txt, groundtruth.txt, truth_cam_poses.txt,
// calibration.txt (its presence makes it an ETH3D sequence as well), and an ORB-SLAM camera yaml. The folder is
// named like a freiburg1 sequence so that the published-calibration fallback is reached too; rgb/1.png exists.
#include "fslam/data/readers.h"
#include "sequence_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace fslam;
  const std::vector<std::string> names = {"rgb.txt",         "depth.txt",  "groundtruth.txt", "truth_cam_poses.txt",
                                          "calibration.txt", "camera.yaml"};
  const std::filesystem::path root = fuzz::fresh_dir("rgbd_dataset_freiburg1_fuzz");
  const std::vector<std::string_view> parts = fuzz::split_files(data, size, names.size());
  fuzz::write_parts(root, parts, names);
  fuzz::write_image(root / "rgb" / "1.png");
  fuzz::expect_clean([&] { fuzz::inspect(*data::open_tum(root)); });
  if (!parts[4].empty()) fuzz::expect_clean([&] { fuzz::inspect(*data::open_eth3d(root)); });
  return 0;
}
