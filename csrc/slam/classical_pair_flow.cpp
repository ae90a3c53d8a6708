#include "fslam/slam/classical_pair_flow.h"

#include <ATen/ATen.h>
#include <ATen/Parallel.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>
#include <vector>

#include "fslam/geom/projective.h"
#include "fslam/util/check.h"

namespace fslam::slam {
namespace {

// The window of a grid pixel: working pixels 8·u − 4 … 8·u + 4 per axis, the outer two at half weight.
constexpr int kHalfWindow = 4;
constexpr int kCell = 8;

double window_weight(int offset) {
  return offset == -kHalfWindow || offset == kHalfWindow ? 0.5 : 1.0;
}

void check_grey(const at::Tensor& grey, const char* name) {
  FSLAM_CHECK(grey.defined() && grey.dim() == 2 && grey.scalar_type() == at::kByte && grey.device().is_cpu(),
              "classical flow: ", name, " must be a [H, W] uint8 grey image on the CPU, got ",
              grey.defined() ? grey.sizes() : at::IntArrayRef{});
  FSLAM_CHECK(grey.size(0) >= kCell && grey.size(1) >= kCell, "classical flow: ", name, " is ", grey.size(0), "x",
              grey.size(1), ", smaller than one grid pixel (8x8)");
}

cv::Mat grey_mat(const at::Tensor& contiguous_grey) {
  return cv::Mat(static_cast<int>(contiguous_grey.size(0)), static_cast<int>(contiguous_grey.size(1)), CV_8UC1,
                 const_cast<uint8_t*>(contiguous_grey.data_ptr<uint8_t>()));
}

// Bilinear sample of a `channels`-channel float image (row-major, interleaved) at (x, y) inside [0, W−1]×[0, H−1].
template <typename T>
void sample(const T* image, int height, int width, int channels, float x, float y, float* out) {
  const int x0 = std::min(static_cast<int>(x), std::max(width - 2, 0));
  const int y0 = std::min(static_cast<int>(y), std::max(height - 2, 0));
  const int x1 = std::min(x0 + 1, width - 1), y1 = std::min(y0 + 1, height - 1);
  const float ax = x - x0, ay = y - y0;
  for (int c = 0; c < channels; ++c) {
    const float top = (1 - ax) * image[(y0 * width + x0) * channels + c] + ax * image[(y0 * width + x1) * channels + c];
    const float bottom =
        (1 - ax) * image[(y1 * width + x0) * channels + c] + ax * image[(y1 * width + x1) * channels + c];
    out[c] = (1 - ay) * top + ay * bottom;
  }
}

// Per pixel of i (row-major): 1 where its flow is trusted (in view, forward–backward consistent, photometrically
// consistent after gain compensation; classical_pair_flow.h).
std::vector<uint8_t> trusted_pixels(const float* forward, const float* backward, const uint8_t* grey_i,
                                    const uint8_t* grey_j, int height, int width, const ClassicalFlowOptions& options) {
  const size_t n = static_cast<size_t>(height) * width;
  std::vector<uint8_t> trusted(n, 0);
  std::vector<float> warped(n, 0.f);  // I_j at x + F(x)
  double sum_i = 0, sum_j = 0;
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const size_t p = static_cast<size_t>(y) * width + x;
      const float fx = forward[2 * p], fy = forward[2 * p + 1];
      const float tx = x + fx, ty = y + fy;
      if (!(tx >= 0 && ty >= 0 && tx <= width - 1 && ty <= height - 1)) continue;  // also NaN
      float back[2];
      sample(backward, height, width, 2, tx, ty, back);
      // Squared lengths: libm's hypot (overflow-safe) costs several times a square root, and flows cannot overflow.
      const float ex = fx + back[0], ey = fy + back[1];
      const double allowed = options.consistency_thresh + options.consistency_relative * std::sqrt(fx * fx + fy * fy);
      if (!(ex * ex + ey * ey < allowed * allowed)) continue;
      sample(grey_j, height, width, 1, tx, ty, &warped[p]);
      trusted[p] = 1;
      sum_i += grey_i[p];
      sum_j += warped[p];
    }
  }
  // The exposure change between the frames, over the pixels whose correspondence is already believed.
  const double gain = sum_j > 0 ? sum_i / sum_j : 1.0;
  for (size_t p = 0; p < n; ++p) {
    if (trusted[p] && !(std::abs(grey_i[p] - gain * warped[p]) < options.photometric_thresh)) trusted[p] = 0;
  }
  return trusted;
}

// The trusted pixels' flow pooled onto the grid (classical_pair_flow.h).
GridFlow pool_to_grid(const float* flow, const std::vector<uint8_t>& trusted, const at::Tensor& texture, int height,
                      int width, const ClassicalFlowOptions& options) {
  const int h = height / kCell, w = width / kCell;
  FSLAM_CHECK(texture.dim() == 2 && texture.size(0) == h && texture.size(1) == w && texture.scalar_type() == at::kFloat,
              "classical flow: the texture must be [", h, ", ", w, "] float32 (grid_texture), got ", texture.sizes());
  const at::Tensor texture_c = texture.contiguous();
  const float* tex = texture_c.data_ptr<float>();
  GridFlow out;
  out.target = at::empty({h, w, 2}, at::kFloat);
  out.weight = at::empty({h, w, 2}, at::kFloat);
  float* target = out.target.data_ptr<float>();
  float* weight = out.weight.data_ptr<float>();
  for (int gy = 0; gy < h; ++gy) {
    for (int gx = 0; gx < w; ++gx) {
      double total = 0, counted = 0, sum_x = 0, sum_y = 0;
      for (int dy = -kHalfWindow; dy <= kHalfWindow; ++dy) {
        const int y = kCell * gy + dy;
        if (y < 0 || y >= height) continue;
        for (int dx = -kHalfWindow; dx <= kHalfWindow; ++dx) {
          const int x = kCell * gx + dx;
          if (x < 0 || x >= width) continue;
          const double k = window_weight(dy) * window_weight(dx);
          total += k;
          const size_t p = static_cast<size_t>(y) * width + x;
          if (!trusted[p]) continue;
          counted += k;
          sum_x += k * flow[2 * p];
          sum_y += k * flow[2 * p + 1];
        }
      }
      const size_t g = static_cast<size_t>(gy) * w + gx;
      const double fraction = counted / total;
      const bool confident = counted > 0 && fraction >= options.min_valid_fraction && tex[g] >= options.min_texture;
      target[2 * g] = static_cast<float>(gx + (confident ? sum_x / counted / kCell : 0.0));
      target[2 * g + 1] = static_cast<float>(gy + (confident ? sum_y / counted / kCell : 0.0));
      weight[2 * g] = weight[2 * g + 1] = confident ? static_cast<float>(fraction) : 0.f;
    }
  }
  return out;
}

GridFlow one_direction(const at::Tensor& forward, const at::Tensor& backward, const at::Tensor& grey_i,
                       const at::Tensor& grey_j, const at::Tensor& texture_i, const ClassicalFlowOptions& options) {
  const int height = static_cast<int>(grey_i.size(0)), width = static_cast<int>(grey_i.size(1));
  const std::vector<uint8_t> trusted =
      trusted_pixels(forward.data_ptr<float>(), backward.data_ptr<float>(), grey_i.data_ptr<uint8_t>(),
                     grey_j.data_ptr<uint8_t>(), height, width, options);
  return pool_to_grid(forward.data_ptr<float>(), trusted, texture_i, height, width, options);
}

// A grid flow guess [h, w, 2] (grid px) as a working-resolution flow [H, W, 2] px; undefined stays undefined.
at::Tensor dense_guess(const at::Tensor& grid_flow, int64_t height, int64_t width) {
  if (!grid_flow.defined()) return {};
  // Bilinear upsampling puts grid pixel u at working pixel 8u + 3.5 rather than 8u: half a grid pixel, well inside
  // what DIS corrects, for a guess.
  const at::Tensor nchw = grid_flow.permute({2, 0, 1}).unsqueeze(0).mul(kCell);
  return at::upsample_bilinear2d(nchw, {height, width}, false).squeeze(0).permute({1, 2, 0}).contiguous();
}

}  // namespace

at::Tensor filled_grid_flow(const GridFlow& flow) {
  const int64_t h = flow.target.size(0), w = flow.target.size(1);
  const at::Tensor coords0 = geom::pixel_grid(h, w, at::TensorOptions().dtype(at::kFloat));
  const at::Tensor weight = flow.weight.select(-1, 0).unsqueeze(0).unsqueeze(0);  // [1, 1, h, w]
  const at::Tensor values = (flow.target - coords0).permute({2, 0, 1}).unsqueeze(0) * weight;
  const double total = weight.sum().item<double>();
  if (total == 0) return at::zeros({h, w, 2}, at::kFloat);
  // The mean of the trusted pixels in a 7×7 neighbourhood, else over the whole frame.
  const at::Tensor near_values = at::avg_pool2d(values, 7, 1, 3), near_weight = at::avg_pool2d(weight, 7, 1, 3);
  const at::Tensor global = values.sum({2, 3}, true) / total;
  const at::Tensor near = at::where(near_weight > 0, near_values / near_weight.clamp_min(1e-12), global);
  const at::Tensor filled = at::where(weight > 0, values / weight.clamp_min(1e-12), near);
  return filled.squeeze(0).permute({1, 2, 0}).contiguous();
}

at::Tensor composed_grid_flow(const std::vector<at::Tensor>& flows) {
  FSLAM_CHECK(!flows.empty(), "classical flow: no flows to compose");
  const int64_t h = flows.front().size(0), w = flows.front().size(1);
  at::Tensor total = flows.front();
  const at::Tensor coords0 = geom::pixel_grid(h, w, at::TensorOptions().dtype(at::kFloat));
  for (size_t k = 1; k < flows.size(); ++k) {
    const at::Tensor at_point = coords0 + total;  // where the chain has got to, in the next frame
    // grid_sample's normalised coordinates with align_corners: −1 and 1 are the first and last pixel centres.
    const at::Tensor normalised = at::stack({at_point.select(-1, 0) * (2.0 / std::max<int64_t>(w - 1, 1)) - 1,
                                             at_point.select(-1, 1) * (2.0 / std::max<int64_t>(h - 1, 1)) - 1},
                                            -1)
                                      .unsqueeze(0);
    const at::Tensor next = at::grid_sampler(flows[k].permute({2, 0, 1}).unsqueeze(0), normalised, 0, 1, true);
    total = total + next.squeeze(0).permute({1, 2, 0});
  }
  return total.contiguous();
}

at::Tensor grid_texture(const at::Tensor& grey) {
  check_grey(grey, "the image");
  const at::Tensor g = grey.contiguous();
  const int height = static_cast<int>(g.size(0)), width = static_cast<int>(g.size(1));
  cv::Mat gx, gy;
  // Sobel's 3×3 kernel sums to 8× the central difference's gradient: scale 1/8 gives grey levels per px.
  cv::Sobel(grey_mat(g), gx, CV_32F, 1, 0, 3, 1.0 / 8, 0, cv::BORDER_REPLICATE);
  cv::Sobel(grey_mat(g), gy, CV_32F, 0, 1, 3, 1.0 / 8, 0, cv::BORDER_REPLICATE);
  const int h = height / kCell, w = width / kCell;
  at::Tensor texture = at::empty({h, w}, at::kFloat);
  float* out = texture.data_ptr<float>();
  for (int cy = 0; cy < h; ++cy) {
    for (int cx = 0; cx < w; ++cx) {
      double total = 0, xx = 0, yy = 0, xy = 0;
      for (int dy = -kHalfWindow; dy <= kHalfWindow; ++dy) {
        const int y = kCell * cy + dy;
        if (y < 0 || y >= height) continue;
        for (int dx = -kHalfWindow; dx <= kHalfWindow; ++dx) {
          const int x = kCell * cx + dx;
          if (x < 0 || x >= width) continue;
          const double k = window_weight(dy) * window_weight(dx);
          const double u = gx.at<float>(y, x), v = gy.at<float>(y, x);
          total += k;
          xx += k * u * u;
          yy += k * v * v;
          xy += k * u * v;
        }
      }
      xx /= total;
      yy /= total;
      xy /= total;
      // The smaller eigenvalue of [[xx, xy], [xy, yy]]: small along an edge too (the aperture problem).
      const double half_trace = (xx + yy) / 2, radius = std::hypot((xx - yy) / 2, xy);
      out[cy * w + cx] = static_cast<float>(std::sqrt(std::max(half_trace - radius, 0.0)));
    }
  }
  return texture;
}

// Two instances: OpenCV's DIS (4.6 and 5.1) sets its use-the-input-flow flag on the first call given an initial flow
// and never clears it, so a later call without one starts from whatever its output matrix holds (freshly allocated:
// uninitialised memory; measured: 34.6 px from a fresh instance's flow). Calls with and without a guess each keep
// their own instance, so every result depends on its images and guess only.
struct DisFlow::Impl {
  cv::Ptr<cv::DISOpticalFlow> from_zero, from_guess;
};

DisFlow::DisFlow(DisPreset preset, int64_t refinement_iterations) : impl_(std::make_unique<Impl>()) {
  const int id = preset == DisPreset::kUltrafast ? cv::DISOpticalFlow::PRESET_ULTRAFAST
                 : preset == DisPreset::kFast    ? cv::DISOpticalFlow::PRESET_FAST
                                                 : cv::DISOpticalFlow::PRESET_MEDIUM;
  impl_->from_zero = cv::DISOpticalFlow::create(id);
  impl_->from_guess = cv::DISOpticalFlow::create(id);
  FSLAM_CHECK(refinement_iterations >= -1,
              "classical flow: refinement_iterations must be >= -1 (-1: the preset's), got ", refinement_iterations);
  if (refinement_iterations >= 0) {
    impl_->from_zero->setVariationalRefinementIterations(static_cast<int>(refinement_iterations));
    impl_->from_guess->setVariationalRefinementIterations(static_cast<int>(refinement_iterations));
  }
}

DisFlow::~DisFlow() = default;
DisFlow::DisFlow(DisFlow&&) noexcept = default;
DisFlow& DisFlow::operator=(DisFlow&&) noexcept = default;

at::Tensor DisFlow::operator()(const at::Tensor& grey_i, const at::Tensor& grey_j, const at::Tensor& initial) {
  check_grey(grey_i, "image i");
  check_grey(grey_j, "image j");
  FSLAM_CHECK(grey_i.sizes() == grey_j.sizes(), "classical flow: the images differ in size: ", grey_i.size(0), "x",
              grey_i.size(1), " and ", grey_j.size(0), "x", grey_j.size(1));
  const at::Tensor a = grey_i.contiguous(), b = grey_j.contiguous();
  // OpenCV's DIS starts from the flow passed in when it has the images' size and type (else from zero).
  cv::Mat flow;
  if (initial.defined()) {
    FSLAM_CHECK(initial.dim() == 3 && initial.size(0) == a.size(0) && initial.size(1) == a.size(1) &&
                    initial.size(2) == 2 && initial.scalar_type() == at::kFloat,
                "classical flow: the initial flow must be [", a.size(0), ", ", a.size(1), ", 2] float32, got ",
                initial.sizes());
    const at::Tensor start = initial.contiguous();
    flow = cv::Mat(static_cast<int>(a.size(0)), static_cast<int>(a.size(1)), CV_32FC2,
                   const_cast<float*>(start.data_ptr<float>()))
               .clone();
  }
  (initial.defined() ? impl_->from_guess : impl_->from_zero)->calc(grey_mat(a), grey_mat(b), flow);
  FSLAM_CHECK(flow.type() == CV_32FC2 && flow.isContinuous() && flow.rows == a.size(0) && flow.cols == a.size(1),
              "classical flow: DIS returned an unexpected flow field");
  at::Tensor out = at::empty({a.size(0), a.size(1), 2}, at::kFloat);
  std::memcpy(out.data_ptr<float>(), flow.ptr<float>(), out.numel() * sizeof(float));
  return out;
}

PairFlow classical_pair_flow(DisFlow& forward_dis, DisFlow& backward_dis, const at::Tensor& grey_i,
                             const at::Tensor& grey_j, const at::Tensor& texture_i, const at::Tensor& texture_j,
                             const ClassicalFlowOptions& options, const PairFlowGuess& guess) {
  const at::Tensor i = grey_i.contiguous(), j = grey_j.contiguous();
  // The directions are independent until the checks, and each check only reads the other's flow, so with two
  // intra-op threads each direction runs on one. ATen's own pool, not a thread of ours: its idle workers spin and
  // would take the core from another thread (measured: 7.95 against 9.65 FPS on seed 41, docs/slam.md).
  at::Tensor flows[2];
  PairFlow out;
  at::parallel_for(0, 2, 1, [&](int64_t begin, int64_t end) {
    for (int64_t d = begin; d < end; ++d) {
      flows[d] = d == 0 ? forward_dis(i, j, dense_guess(guess.forward, i.size(0), i.size(1)))
                        : backward_dis(j, i, dense_guess(guess.backward, i.size(0), i.size(1)));
    }
  });
  at::parallel_for(0, 2, 1, [&](int64_t begin, int64_t end) {
    for (int64_t d = begin; d < end; ++d) {
      if (d == 0)
        out.forward = one_direction(flows[0], flows[1], i, j, texture_i, options);
      else
        out.backward = one_direction(flows[1], flows[0], j, i, texture_j, options);
    }
  });
  return out;
}

}  // namespace fslam::slam
