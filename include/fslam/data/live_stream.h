// A live image source read frame by frame as it arrives: a camera device ("camera:N", N the device index) or
// anything else cv::VideoCapture opens as a stream (an rtsp:// or http:// URL, a GStreamer pipeline, a video
// file). No random access and no known length, unlike a Sequence: `next()` returns frames until the source ends.
//
// The native size is that of the first frame; the intrinsics file (read_calibration_file) describes that size and
// the frames go through the same undistortion and working-resolution transform as the sequence readers
// (sequence.h). Timestamps: seconds since the first frame on the steady clock (a camera's wall time of arrival),
// or index / fps for a file, whose frames do not arrive in real time.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "fslam/data/frame.h"
#include "fslam/data/sequence.h"

namespace fslam::data {

// Whether `input` names a live source for LiveStream rather than a dataset path: "camera:N", or a URL
// ("scheme://...").
bool is_live_source(const std::string& input);

class LiveStream {
 public:
  // Opens the source and reads its first frame (to learn the native size). options.start, stride and max_frames
  // apply (frames skipped are read and dropped); load_depth is not available. Throws fslam::Error naming the
  // source when it cannot be opened or gives no frame, or naming the intrinsics file.
  LiveStream(const std::string& source, const std::filesystem::path& calibration, const ReaderOptions& options = {});
  ~LiveStream();
  LiveStream(const LiveStream&) = delete;
  LiveStream& operator=(const LiveStream&) = delete;

  // The next frame, or nullopt when the source has ended or max_frames were delivered.
  std::optional<Frame> next();

  std::string name() const;
  std::array<double, 4> intrinsics() const;  // at the working resolution
  int64_t height() const;
  int64_t width() const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace fslam::data
