// Fuzz target: the EuRoC MAV reader (data/readers.h open_euroc). The input holds, separated by kFileSeparator,
// mav0/cam0/data.csv, mav0/cam0/sensor.yaml and mav0/state_groundtruth_estimate0/data.csv.
#include "fslam/data/readers.h"
#include "sequence_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace fslam;
  const std::vector<std::string> names = {"mav0/cam0/data.csv", "mav0/cam0/sensor.yaml",
                                          "mav0/state_groundtruth_estimate0/data.csv"};
  const std::filesystem::path root = fuzz::fresh_dir("V1_01_fuzz");
  fuzz::write_parts(root, fuzz::split_files(data, size, names.size()), names);
  fuzz::expect_clean([&] { fuzz::inspect(*data::open_euroc(root)); });
  return 0;
}
