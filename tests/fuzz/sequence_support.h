// Shared by the fuzz targets of the dataset readers (data/readers.h): the image files that the fuzzed lists refer
// to, and a look at what a reader accepted.
#pragma once

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "fslam/data/sequence.h"
#include "fuzz_support.h"

namespace fslam::fuzz {

// A 16x12 colour PNG: the readers decode the first image for the camera size, so the seeds list this one.
inline void write_image(const std::filesystem::path& path) {
  static const std::string png = [] {
    std::vector<uchar> bytes;
    cv::imencode(".png", cv::Mat(12, 16, CV_8UC3, cv::Scalar(40, 80, 160)), bytes);
    return std::string(bytes.begin(), bytes.end());
  }();
  write_file(path, png);
}

// What a caller reads right after opening a sequence (the frames themselves are the image decoder's business).
inline void inspect(const data::Sequence& sequence) {
  volatile double sum = static_cast<double>(sequence.size() + sequence.width() + sequence.height());
  for (const double k : sequence.intrinsics()) sum = sum + k;
  (void)sum;
}

}  // namespace fslam::fuzz
