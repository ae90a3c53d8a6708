#include "fslam/data/live_stream.h"

#include <ATen/ATen.h>

#include <chrono>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <regex>
#include <vector>

#include "fslam/data/readers.h"
#include "fslam/util/check.h"
#include "image_utils.h"

namespace fslam::data {

namespace {

const std::regex kCamera(R"(camera:(\d+))");
const std::regex kUrl(R"([A-Za-z][A-Za-z0-9+.-]*://.+)");

}  // namespace

bool is_live_source(const std::string& input) {
  return std::regex_match(input, kCamera) || std::regex_match(input, kUrl);
}

struct LiveStream::State {
  std::string source;
  ReaderOptions options;
  cv::VideoCapture capture;
  bool device = false;  // a camera: timestamps from the clock of arrival
  double fps = 30.0;
  Camera camera;
  ResizeCrop resize;
  PinholeTarget pinhole;
  std::optional<UndistortMaps> undistort;
  std::optional<cv::Mat> pending;  // the first frame, read by the constructor
  int64_t raw_index = 0;           // frames taken from the source so far
  int64_t delivered = 0;
  std::chrono::steady_clock::time_point start;

  // The next raw frame from the source (empty at the end).
  cv::Mat grab() {
    if (pending) {
      cv::Mat first = *pending;
      pending.reset();
      return first;
    }
    cv::Mat bgr;
    if (!capture.read(bgr)) return cv::Mat();
    return bgr;
  }
};

LiveStream::LiveStream(const std::string& source, const std::filesystem::path& calibration,
                       const ReaderOptions& options)
    : state_(std::make_unique<State>()) {
  options.check();
  FSLAM_CHECK(!options.load_depth, source, ": a live source has no ground-truth depth");
  State& s = *state_;
  s.source = source;
  s.options = options;
  std::smatch match;
  if (std::regex_match(source, match, kCamera)) {
    s.device = true;
    FSLAM_CHECK(s.capture.open(std::stoi(match[1].str())), source, ": cannot open camera ", match[1].str(),
                " (no such device, or it is busy)");
  } else {
    FSLAM_CHECK(s.capture.open(source), source, ": cannot open the stream");
  }
  const double fps = s.capture.get(cv::CAP_PROP_FPS);
  s.fps = fps > 0 ? fps : options.fps;
  cv::Mat first;
  FSLAM_CHECK(s.capture.read(first) && !first.empty(), source, ": the stream gave no frame");
  s.pending = first;
  s.start = std::chrono::steady_clock::now();
  s.camera = read_calibration_file(calibration, first.cols, first.rows);
  s.resize = make_resize_crop(s.camera.width, s.camera.height, options);
  s.pinhole = pinhole_target(s.camera, options);
  if (s.pinhole.remap) s.undistort = make_undistort_maps(s.camera, s.pinhole);
}

LiveStream::~LiveStream() = default;

std::optional<Frame> LiveStream::next() {
  State& s = *state_;
  if (s.options.max_frames > 0 && s.delivered >= s.options.max_frames) return std::nullopt;
  cv::Mat bgr;
  // Skip to the next selected raw frame: start, start + stride, ...
  while (true) {
    bgr = s.grab();
    if (bgr.empty()) return std::nullopt;
    const int64_t raw = s.raw_index++;
    if (raw >= s.options.start && (raw - s.options.start) % s.options.stride == 0) break;
  }
  const auto arrival = std::chrono::steady_clock::now();
  FSLAM_CHECK(bgr.cols == s.camera.width && bgr.rows == s.camera.height, s.source, ": frame ", s.raw_index - 1, " is ",
              bgr.cols, "x", bgr.rows, ", the stream started at ", s.camera.width, "x", s.camera.height);
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, bgr.channels() == 1 ? cv::COLOR_GRAY2RGB : cv::COLOR_BGR2RGB);
  if (s.undistort) rgb = s.undistort->apply(rgb, cv::INTER_LINEAR);
  Frame frame;
  frame.index = s.delivered++;
  frame.source_index = s.raw_index - 1;
  frame.timestamp = s.device ? std::chrono::duration<double>(arrival - s.start).count()
                             : static_cast<double>(frame.source_index) / s.fps;
  frame.image = rgb_to_tensor(apply_resize_crop(rgb, s.resize, cv::INTER_AREA));
  const auto k = intrinsics();
  frame.intrinsics = at::tensor(std::vector<double>(k.begin(), k.end()), at::kDouble);
  return frame;
}

std::string LiveStream::name() const {
  return "live/" + state_->source;
}
std::array<double, 4> LiveStream::intrinsics() const {
  return state_->resize.apply(state_->pinhole.intrinsics);
}
int64_t LiveStream::height() const {
  return state_->resize.height;
}
int64_t LiveStream::width() const {
  return state_->resize.width;
}

}  // namespace fslam::data
