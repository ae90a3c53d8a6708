// `fslam prior-features --weights P --image IMG --output DIR [--double]`: runs the frozen FoundationStereo prior
// branch (fslam/net/prior/prior_branch.h) on one image at the image's own resolution and writes what it computes:
// FeatureNet's four scales, the DPT map `vit_feat` and ContextNet's raw hidden/context heads at 1/4, 1/8, 1/16 as
// `.npy` ([C, h, w]; float32, or float64 with --double), plus PCA colour images of the 1/4-scale maps.
//
// IMG is a PNG/JPEG (8-bit RGB after decoding) or a `.npy` of H×W×3 float32/float64 RGB values in 0..255 (so inputs
// need not be rounded to integers). H and W must be multiples of 32 (the prior's EdgeNeXt stages go down to 1/32).
// To see what SLAM's prior sees at a working resolution H×W, pass the image at H/2 × W/2.
#include <ATen/ATen.h>
#include <ATen/Parallel.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <iostream>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "command.h"
#include "fslam/base/atomic_file.h"
#include "fslam/io/npy.h"
#include "fslam/io/runtime.h"
#include "fslam/net/feature_pca.h"
#include "fslam/net/prior/prior_branch.h"
#include "fslam/net/prior/prior_weights.h"
#include "fslam/util/check.h"

namespace fslam::cli {
namespace {

namespace fs = std::filesystem;

struct PriorFeaturesOptions {
  std::string weights, image, output;
  bool double_precision = false;
  int threads = 0;
};

std::string lowercase_extension(const fs::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext;
}

// [1, 3, H, W] float64 RGB in 0..255.
at::Tensor read_rgb_image(const fs::path& path) {
  FSLAM_CHECK(fs::is_regular_file(path), "prior-features: image '", path.string(), "' does not exist");
  at::Tensor hwc;
  if (lowercase_extension(path) == ".npy") {
    const at::Tensor array = io::read_npy(path);
    FSLAM_CHECK(array.dim() == 3 && array.size(2) == 3, "prior-features: '", path.string(),
                "' must hold an H×W×3 array of RGB values, got shape ", array.sizes());
    FSLAM_CHECK(array.scalar_type() == at::kFloat || array.scalar_type() == at::kDouble, "prior-features: '",
                path.string(), "' must be float32 or float64, got ", array.scalar_type());
    hwc = array.to(at::kDouble);
    FSLAM_CHECK(at::isfinite(hwc).all().item<bool>(), "prior-features: '", path.string(), "' contains NaN or infinity");
    const double lo = hwc.min().item<double>(), hi = hwc.max().item<double>();
    FSLAM_CHECK(lo >= 0.0 && hi <= 255.0, "prior-features: '", path.string(),
                "' must hold RGB values in 0..255, got the range [", lo, ", ", hi, "]");
  } else {
    const cv::Mat bgr = cv::imread(path.string(), cv::IMREAD_COLOR);
    FSLAM_CHECK(!bgr.empty(), "prior-features: cannot decode '", path.string(),
                "' as an image (PNG/JPEG, or a .npy array)");
    cv::Mat rgb;
    cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
    hwc = at::from_blob(rgb.data, {rgb.rows, rgb.cols, 3}, {static_cast<int64_t>(rgb.step[0]), 3, 1}, at::kByte)
              .to(at::kDouble);
  }
  const int64_t H = hwc.size(0), W = hwc.size(1);
  FSLAM_CHECK(H >= 32 && W >= 32 && H % 32 == 0 && W % 32 == 0, "prior-features: '", path.string(), "' is ", H, "x", W,
              " (HxW); the prior branch needs height and width that are positive multiples of 32 (crop to ",
              std::max<int64_t>(32, H / 32 * 32), "x", std::max<int64_t>(32, W / 32 * 32), ", for example)");
  return hwc.permute({2, 0, 1}).unsqueeze(0).contiguous();
}

void write_png(const fs::path& path, const at::Tensor& rgb_hwc) {
  const at::Tensor bgr = rgb_hwc.flip({2}).contiguous();
  const cv::Mat image(static_cast<int>(bgr.size(0)), static_cast<int>(bgr.size(1)), CV_8UC3, bgr.data_ptr());
  std::vector<unsigned char> bytes;
  FSLAM_CHECK(cv::imencode(".png", image, bytes), "prior-features: cannot encode ", path.string());
  base::write_file_atomic(path, std::string(bytes.begin(), bytes.end()));
}

void run_prior_features(const PriorFeaturesOptions& o) {
  FSLAM_CHECK(o.threads >= 0, "prior-features: --threads must be >= 0, got ", o.threads);
  io::configure_threads(o.threads);
  const at::ScalarType dtype = o.double_precision ? at::kDouble : at::kFloat;
  const at::Tensor image = read_rgb_image(o.image).to(dtype);
  net::prior::PriorBranch branch;
  branch.to(dtype);
  net::prior::load_prior_weights(branch, fs::path(o.weights));
  const net::prior::PriorFeatures features = branch.features(image);

  const fs::path dir(o.output);
  fs::create_directories(dir);
  const std::vector<std::pair<std::string, at::Tensor>> maps = {
      {"feature_x4", features.feature.x4},          {"feature_x8", features.feature.x8},
      {"feature_x16", features.feature.x16},        {"feature_x32", features.feature.x32},
      {"vit_feat", features.feature.vit_feat},      {"cnet_hidden04", features.cnet.hidden[0]},
      {"cnet_context04", features.cnet.context[0]}, {"cnet_hidden08", features.cnet.hidden[1]},
      {"cnet_context08", features.cnet.context[1]}, {"cnet_hidden16", features.cnet.hidden[2]},
      {"cnet_context16", features.cnet.context[2]}};
  for (const auto& [name, tensor] : maps) {
    const at::Tensor map = tensor.squeeze(0);
    io::write_npy(dir / (name + ".npy"), map);
    std::cout << (dir / (name + ".npy")).string() << "  " << map.sizes() << "  range [" << map.min().item<double>()
              << ", " << map.max().item<double>() << "]\n";
  }
  for (const std::string name : {"feature_x4", "vit_feat", "cnet_hidden04", "cnet_context04"}) {
    const auto it = std::find_if(maps.begin(), maps.end(), [&](const auto& m) { return m.first == name; });
    write_png(dir / (name + "_pca.png"), net::pca_rgb(it->second.squeeze(0)));
    std::cout << (dir / (name + "_pca.png")).string() << "\n";
  }
}

}  // namespace

void add_prior_features_command(CLI::App& app) {
  auto options = std::make_shared<PriorFeaturesOptions>();
  CLI::App* command = app.add_subcommand(
      "prior-features", "run the frozen FoundationStereo prior on one image; write its feature maps (.npy, PCA PNGs)");
  command->add_option("--weights", options->weights, "prior weight file (tools/convert_foundationstereo.py)")
      ->required();
  command->add_option("--image", options->image, "PNG/JPEG, or .npy H×W×3 float RGB in 0..255; H, W multiples of 32")
      ->required();
  command->add_option("--output", options->output, "output directory")->required();
  command->add_flag("--double", options->double_precision, "run in float64 (numerical checks)");
  command->add_option("--threads", options->threads, "intra-op threads (0: all cores)")->capture_default_str();
  command->callback([options] { run_prior_features(*options); });
}

}  // namespace fslam::cli
