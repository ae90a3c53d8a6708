// `fslam prior-features` end to end, through the program: with the parity weights on the reference input its
// `.npy` files equal the reference FoundationStereo outputs (../shared/reference/parity/) within the parity
// tolerances, in float32 and with --double; other valid sizes work (PNG and .npy input agree, RGB order included);
// bad inputs fail with messages that name the problem.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <torch/csrc/jit/serialization/pickle.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <iostream>
#include <opencv2/imgcodecs.hpp>
#include <set>
#include <tuple>

#include "fslam/io/npy.h"
#include "fslam/net/prior/prior_branch.h"
#include "fslam/net/prior/prior_weights.h"
#include "prior_test_support.h"
#include "test_support.h"

namespace fslam {
namespace {

namespace fs = std::filesystem;

struct RunResult {
  int status = -1;
  std::string output;  // stdout and stderr
};

RunResult run_fslam(const std::string& args) {
  const std::string command = std::string("'") + FSLAM_BINARY + "' " + args + " 2>&1";
  RunResult result;
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return result;
  char buffer[4096];
  while (std::fgets(buffer, sizeof(buffer), pipe) != nullptr) result.output += buffer;
  const int status = pclose(pipe);
  result.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return result;
}

// The parity weights (the reference's deterministic rule) in the converter's file format, aliases written once.
void write_rule_weights(const fs::path& path) {
  net::prior::PriorBranch branch;
  testing::fill_by_weight_rule(branch);
  c10::impl::GenericDict dict(c10::StringType::get(), c10::AnyType::get());
  std::set<const void*> written;
  auto add = [&](const std::string& name, const at::Tensor& t) {
    if (written.insert(t.unsafeGetTensorImpl()).second) dict.insert(name, t);
  };
  for (const auto& p : branch.named_parameters()) add(p.key(), p.value());
  for (const auto& b : branch.named_buffers()) add(b.key(), b.value());
  dict.insert("__format__", std::string(net::prior::kPriorWeightFormat));
  const std::vector<char> bytes = torch::jit::pickle_save(dict);
  std::ofstream(path, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

// [1, 3, H, W] → H×W×3.
at::Tensor to_hwc(const at::Tensor& image) {
  return image.squeeze(0).permute({1, 2, 0}).contiguous();
}

// A smooth RGB image in 0..255 rounded to integers, H×W×3 float32.
at::Tensor integer_image(int64_t H, int64_t W) {
  at::Tensor y = at::arange(H, at::kFloat).view({H, 1, 1});
  at::Tensor x = at::arange(W, at::kFloat).view({1, W, 1});
  at::Tensor c = at::arange(3, at::kFloat).view({1, 1, 3});
  return at::round(127.5 + 127.5 * at::sin(0.11 * x - 0.05 * y + 2.1 * c) * at::cos(0.04 * x + 0.03 * y));
}

class PriorFeaturesCommand : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(fs::temp_directory_path() / ("fslam_prior_features_" + std::to_string(::getpid())));
    fs::create_directories(*dir_);
    write_rule_weights(weights());
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
  }
  static fs::path weights() { return *dir_ / "prior_rule.pt"; }
  static fs::path dir() { return *dir_; }
  static RunResult run(const fs::path& image, const fs::path& output, const std::string& extra = "") {
    return run_fslam("prior-features --weights '" + weights().string() + "' --image '" + image.string() +
                     "' --output '" + output.string() + "' " + extra);
  }

 private:
  static fs::path* dir_;
};
fs::path* PriorFeaturesCommand::dir_ = nullptr;

// Output file → (golden name, tolerance): the parity README's 1e-4 of max|ref|, 2e-3 for the decoder's x4/x8/x16.
const std::vector<std::tuple<std::string, std::string, double>>& parity_outputs() {
  static const std::vector<std::tuple<std::string, std::string, double>> outputs = {
      {"feature_x4", "feature.x4", 2e-3},           {"feature_x8", "feature.x8", 2e-3},
      {"feature_x16", "feature.x16", 2e-3},         {"feature_x32", "feature.x32", 1e-4},
      {"vit_feat", "feature.vit_feat", 1e-4},       {"cnet_hidden04", "cnet.outputs04.0", 1e-4},
      {"cnet_context04", "cnet.outputs04.1", 1e-4}, {"cnet_hidden08", "cnet.outputs08.0", 1e-4},
      {"cnet_context08", "cnet.outputs08.1", 1e-4}, {"cnet_hidden16", "cnet.outputs16.0", 1e-4},
      {"cnet_context16", "cnet.outputs16.1", 1e-4}};
  return outputs;
}

TEST_F(PriorFeaturesCommand, OutputsMatchTheReferenceAt192x256InFloat32AndFloat64) {
  FSLAM_SKIP_WITHOUT_PRIOR_REFERENCE();
  const auto golden = testing::load_tensor_dict(testing::prior_reference_dir() / "parity" / "golden_vits_192x256.pt");
  const fs::path input = dir() / "golden_input.npy";
  io::write_npy(input, to_hwc(golden.at("image_raw")));  // float32, not rounded
  for (const bool double_precision : {false, true}) {
    const fs::path out = dir() / (double_precision ? "parity64" : "parity32");
    const RunResult r = run(input, out, double_precision ? "--double" : "");
    ASSERT_EQ(r.status, 0) << r.output;
    for (const auto& [file, name, tolerance] : parity_outputs()) {
      const at::Tensor ours = io::read_npy(out / (file + ".npy"));
      const at::Tensor ref = golden.at(name).squeeze(0);
      ASSERT_EQ(ours.sizes(), ref.sizes()) << file;
      EXPECT_EQ(ours.scalar_type(), double_precision ? at::kDouble : at::kFloat) << file;
      const double error = testing::relative_error(ours, ref);
      std::cout << (double_precision ? "float64 " : "float32 ") << file << " " << error << "\n";
      EXPECT_LT(error, tolerance) << file << (double_precision ? " (--double)" : "");
    }
    for (const std::string png :
         {"feature_x4_pca.png", "vit_feat_pca.png", "cnet_hidden04_pca.png", "cnet_context04_pca.png"}) {
      const cv::Mat image = cv::imread((out / png).string(), cv::IMREAD_UNCHANGED);
      ASSERT_FALSE(image.empty()) << png;
      EXPECT_EQ(image.rows, 48) << png;
      EXPECT_EQ(image.cols, 64) << png;
      EXPECT_EQ(image.channels(), 3) << png;
    }
  }
}

// 96×160 (ViT input 112×168, a 8×12 patch grid; not the goldens' size): every scale has the right shape, and a PNG
// gives what the .npy of its RGB values gives (to float32 rounding).
TEST_F(PriorFeaturesCommand, OtherSizesWorkAndPngEqualsNpyInput) {
  const int64_t H = 96, W = 160;
  const at::Tensor rgb = integer_image(H, W);
  const fs::path npy = dir() / "small.npy", png = dir() / "small.png";
  io::write_npy(npy, rgb);
  const at::Tensor bgr = rgb.flip({2}).to(at::kByte).contiguous();
  ASSERT_TRUE(cv::imwrite(png.string(), cv::Mat(H, W, CV_8UC3, bgr.data_ptr())));
  const RunResult from_npy = run(npy, dir() / "small_npy");
  ASSERT_EQ(from_npy.status, 0) << from_npy.output;
  const RunResult from_png = run(png, dir() / "small_png");
  ASSERT_EQ(from_png.status, 0) << from_png.output;
  const std::vector<std::pair<std::string, std::vector<int64_t>>> shapes = {
      {"feature_x4", {128, 24, 40}},     {"feature_x8", {192, 12, 20}},  {"feature_x16", {320, 6, 10}},
      {"feature_x32", {304, 3, 5}},      {"vit_feat", {32, 24, 40}},     {"cnet_hidden04", {128, 24, 40}},
      {"cnet_context08", {128, 12, 20}}, {"cnet_hidden16", {128, 6, 10}}};
  for (const auto& [file, shape] : shapes) {
    const at::Tensor a = io::read_npy(dir() / "small_npy" / (file + ".npy"));
    const at::Tensor b = io::read_npy(dir() / "small_png" / (file + ".npy"));
    EXPECT_EQ(a.sizes(), at::IntArrayRef(shape)) << file;
    EXPECT_TRUE(at::isfinite(a).all().item<bool>()) << file;
    // Float32 rounding, not bit equality: on 2026-12-21, on a loaded machine, the FeatureNet maps of the two runs
    // differed in their last bits while ViT and ContextNet agreed exactly, and a rerun agreed bit for bit. Threads
    // are fixed (docs/reproducibility.md); the cause is not known (suspect: MKL's GEMM rounding with the alignment of
    // buffers, which differs between the two processes). A PNG read wrongly (channel order, crop) differs by far more.
    const double scale = a.abs().max().item<double>();
    EXPECT_LE((a - b).abs().max().item<double>(), 1e-5 * scale) << file << ": PNG and .npy input differ";
  }
}

TEST_F(PriorFeaturesCommand, BadInputsFailWithClearMessages) {
  auto expect_failure = [&](const fs::path& image, const std::string& needle, const fs::path& weights_file) {
    const RunResult r = run_fslam("prior-features --weights '" + weights_file.string() + "' --image '" +
                                  image.string() + "' --output '" + (dir() / "bad").string() + "'");
    EXPECT_NE(r.status, 0) << image;
    EXPECT_NE(r.output.find(needle), std::string::npos) << "expected '" << needle << "' in: " << r.output;
  };
  expect_failure(dir() / "none.png", "does not exist", weights());
  const fs::path chw = dir() / "chw.npy";
  io::write_npy(chw, at::zeros({3, 64, 64}));
  expect_failure(chw, "H×W×3", weights());
  const fs::path odd = dir() / "odd.npy";
  io::write_npy(odd, at::zeros({100, 128, 3}));
  expect_failure(odd, "multiples of 32", weights());
  const fs::path bright = dir() / "bright.npy";
  io::write_npy(bright, at::full({64, 64, 3}, 300.0));
  expect_failure(bright, "0..255", weights());
  const fs::path ints = dir() / "ints.npy";
  io::write_npy(ints, at::zeros({64, 64, 3}, at::kInt));
  expect_failure(ints, "float32 or float64", weights());
  const fs::path garbage = dir() / "garbage.png";
  std::ofstream(garbage) << "not an image";
  expect_failure(garbage, "cannot decode", weights());
  const fs::path good = dir() / "good.npy";
  io::write_npy(good, at::zeros({64, 64, 3}));
  expect_failure(good, "missing_weights.pt", dir() / "missing_weights.pt");
}

}  // namespace
}  // namespace fslam
