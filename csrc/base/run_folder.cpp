#include "fslam/base/run_folder.h"

#include <cstdio>
#include <fstream>
#include <sstream>
#include <system_error>

#include "fslam/base/atomic_file.h"
#include "fslam/util/check.h"

namespace fslam::base {
namespace fs = std::filesystem;
namespace {

std::string stem_of(int64_t frame_index) {
  char stem[32];
  std::snprintf(stem, sizeof(stem), "%06lld", static_cast<long long>(frame_index));
  return stem;
}

}  // namespace

fs::path RunFolder::inverse_depth(int64_t frame_index) const {
  return depth_dir() / (stem_of(frame_index) + ".npy");
}

fs::path RunFolder::depth_image(int64_t frame_index) const {
  return depth_dir() / (stem_of(frame_index) + ".png");
}

fs::path RunFolder::keyframe_image(int64_t frame_index) const {
  return keyframe_dir() / (stem_of(frame_index) + ".png");
}

void RunFolder::prepare() const {
  for (const fs::path& sub : {depth_dir(), keyframe_dir()}) {
    std::error_code error;
    fs::create_directories(sub, error);
    FSLAM_CHECK(!error, "cannot create the output directory ", sub.string(), ": ", error.message());
  }
  for (const fs::path& sub : {dir_, depth_dir(), keyframe_dir()}) remove_abandoned_temporaries(sub);
}

std::string format_keyframe_cameras(const std::vector<KeyframeCamera>& cameras) {
  std::string text;
  for (const KeyframeCamera& c : cameras) {
    char line[256];
    std::snprintf(line, sizeof(line), "%lld %.9g %.9g %.9g %.9g %lld %lld\n", static_cast<long long>(c.frame_index),
                  c.fx, c.fy, c.cx, c.cy, static_cast<long long>(c.width), static_cast<long long>(c.height));
    text += line;
  }
  return text;
}

std::vector<KeyframeCamera> read_keyframe_cameras(const fs::path& path) {
  std::ifstream in(path);
  FSLAM_CHECK(in.good(), "SLAM results: cannot read ", path.string(), " (keyframe intrinsics)");
  std::vector<KeyframeCamera> cameras;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    if (line.empty()) continue;
    std::istringstream fields(line);
    KeyframeCamera c;
    std::string rest;
    FSLAM_CHECK(fields >> c.frame_index >> c.fx >> c.fy >> c.cx >> c.cy >> c.width >> c.height && !(fields >> rest),
                path.string(), ":", number, ": expected 'frame_index fx fy cx cy width height', got '", line, "'");
    FSLAM_CHECK(c.fx > 0 && c.fy > 0 && c.width > 0 && c.height > 0, path.string(), ":", number,
                ": focal lengths and image size must be positive");
    cameras.push_back(c);
  }
  return cameras;
}

}  // namespace fslam::base
