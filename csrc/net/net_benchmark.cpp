#include "fslam/net/net_benchmark.h"

#include <ATen/ATen.h>
#include <ATen/CPUGeneratorImpl.h>
#include <ATen/Parallel.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "fslam/corr/corr_block.h"
#include "fslam/geom/se3.h"
#include "fslam/net/autocast.h"
#include "fslam/net/benchmark_support.h"
#include "fslam/net/hybrid_flow_net.h"
#include "fslam/net/prior/prior_branch.h"
#include "fslam/net/residual_encoder.h"
#include "fslam/util/check.h"

namespace fslam::net {
namespace {

const std::vector<std::string>& known_parts() {
  static const std::vector<std::string> parts = {"FeatureNet", "ContextNet", "adaptation", "step", "encode+step"};
  return parts;
}

// |i − j| <= 2, both directions (the training graph: 18 edges for 6 frames).
std::pair<at::Tensor, at::Tensor> band_graph(int64_t frames, const at::Device& device) {
  std::vector<int64_t> ii, jj;
  for (int64_t i = 0; i < frames; ++i) {
    for (int64_t j = 0; j < frames; ++j) {
      if (i != j && std::abs(i - j) <= 2) {
        ii.push_back(i);
        jj.push_back(j);
      }
    }
  }
  return {at::tensor(ii, at::kLong).to(device), at::tensor(jj, at::kLong).to(device)};
}

// A camera moving sideways in front of a fronto-parallel plane at depth 1; intrinsics on the 1/8 grid.
GraphState initial_state(int64_t frames, int64_t height, int64_t width, const at::Tensor& ii, const at::Tensor& jj) {
  const at::Device device = ii.device();
  GraphState state;
  at::Tensor xi = at::zeros({1, frames, 6});
  xi.select(2, 0).copy_(0.05 * at::arange(frames, at::kFloat));
  state.poses = geom::se3::exp(xi).to(device);
  state.disps = at::ones({1, frames, height / 8, width / 8}, at::TensorOptions().device(device));
  const double f = width / 2.0;
  state.intrinsics =
      at::tensor({f, f, (width - 1) / 2.0, (height - 1) / 2.0}, at::kFloat).div(8).repeat({1, frames, 1}).to(device);
  state.ii = ii;
  state.jj = jj;
  return state;
}

at::Tensor step_loss(const GraphState& state, const StepOutput& out) {
  return state.disps.mean() + (out.target - out.coords).abs().mean();
}

std::string shape_string(at::IntArrayRef sizes) {
  std::string s;
  for (size_t k = 0; k < sizes.size(); ++k) s += (k ? "×" : "") + std::to_string(sizes[k]);
  return s;
}

}  // namespace

void NetBenchOptions::check() const {
  FSLAM_CHECK(height >= 64 && width >= 64 && height % 64 == 0 && width % 64 == 0,
              "net benchmark: height and width must be positive multiples of 64, got ", height, "x", width);
  FSLAM_CHECK(frames >= 3, "net benchmark: frames must be >= 3, got ", frames);
  FSLAM_CHECK(repeats >= 1, "net benchmark: repeats must be >= 1, got ", repeats);
  FSLAM_CHECK(device == "cpu" || device == "cuda", "net benchmark: device must be cpu or cuda, got '", device, "'");
  if (device == "cuda") {
    FSLAM_CHECK(at::hasCUDA(), "net benchmark: device cuda asked for, but no CUDA device is present");
  }
  FSLAM_CHECK(!dtypes.empty(), "net benchmark: dtypes is empty");
  for (const std::string& name : dtypes) {
    const at::ScalarType dtype = parse_inference_dtype(name);
    FSLAM_CHECK(dtype == at::kFloat || device == "cuda", "net benchmark: dtype ", name,
                " needs device cuda (reduced precision is CUDA autocast)");
  }
  FSLAM_CHECK(!parts.empty(), "net benchmark: parts is empty");
  for (const std::string& part : parts) {
    FSLAM_CHECK(std::find(known_parts().begin(), known_parts().end(), part) != known_parts().end(),
                "net benchmark: unknown part '", part, "' (FeatureNet, ContextNet, adaptation, step, encode+step)");
  }
}

NetBenchResult run_net_benchmark(const NetBenchOptions& options) {
  options.check();
  const at::Device device = options.device == "cuda" ? at::Device(at::kCUDA, 0) : at::Device(at::kCPU);
  const int64_t H = options.height, W = options.width, N = options.frames;
  auto wants = [&](const std::string& part) {
    return std::find(options.parts.begin(), options.parts.end(), part) != options.parts.end();
  };
  NetBenchResult result;
  result.device_name = options.device;
  result.threads = at::get_num_threads();
  // Not a structured binding: the lambdas below capture ii and jj, which clang before 16 (the fuzz tree's
  // clang-14, docs/fuzzing.md) does not allow for bindings.
  const std::pair<at::Tensor, at::Tensor> band = band_graph(N, device);
  const at::Tensor& ii = band.first;
  const at::Tensor& jj = band.second;
  result.edges = ii.size(0);
  const std::string graph = std::to_string(N) + " frames, " + std::to_string(result.edges) + " edges, " +
                            std::to_string(H / 8) + "×" + std::to_string(W / 8) + " grid";

  auto add = [&](const std::string& part, const std::string& pass, const std::string& dtype, const std::string& input,
                 Sample s) {
    result.rows.push_back({part, pass, dtype, input, s.ms, s.cpu_ms, s.peak_mib});
    std::fprintf(stderr, "  %-12s %-8s %-9s %-44s %10.1f ms %10.1f ms CPU %10.1f MiB\n", part.c_str(), pass.c_str(),
                 dtype.c_str(), input.c_str(), s.ms, s.cpu_ms, s.peak_mib);
  };

  at::Generator gen = at::detail::createCPUGenerator(options.seed);
  const at::Tensor images = at::randint(0, 256, {1, N, 3, H, W}, gen, at::TensorOptions().dtype(at::kByte)).to(device);

  if (wants("FeatureNet") || wants("ContextNet")) {
    prior::PriorBranch branch;
    randomize_weights(branch, options.seed + 1);
    branch.to(device);
    const at::Tensor half = at::avg_pool2d(images.select(1, 0).to(at::kFloat), {2, 2}, {2, 2});
    const at::Tensor norm = prior::PriorBranch::normalize_image(half);
    at::Tensor vit_feat;
    {
      const at::NoGradGuard no_grad;
      vit_feat = branch.feature_net().forward(norm).vit_feat;
    }
    const std::string input = shape_string(norm.sizes());
    for (const std::string& name : options.dtypes) {
      const at::ScalarType dtype = parse_inference_dtype(name);
      if (wants("FeatureNet")) {
        add("FeatureNet", "fwd", name, input,
            measure(
                [&] {
                  const at::NoGradGuard no_grad;
                  const CudaAutocastScope autocast(dtype);
                  branch.feature_net().forward(norm);
                },
                device, options.repeats));
      }
      if (wants("ContextNet")) {
        add("ContextNet", "fwd", name, input + " (+ vit_feat)",
            measure(
                [&] {
                  const at::NoGradGuard no_grad;
                  const CudaAutocastScope autocast(dtype);
                  branch.context_net().forward(norm, vit_feat, /*levels=*/1);
                },
                device, options.repeats));
      }
    }
  }

  if (wants("adaptation")) {
    ResidualEncoder adaptation(128, EncoderNorm::kInstance);
    adaptation->to(device);
    const at::Tensor input = normalize_images(images.narrow(1, 0, 1));
    const std::string shape = shape_string(input.sizes().slice(1));
    add("adaptation", "fwd", "float32", shape,
        measure(
            [&] {
              const at::NoGradGuard no_grad;
              adaptation->forward(input);
            },
            device, options.repeats));
    add("adaptation", "fwd+bwd", "float32", shape,
        measure(
            [&] {
              adaptation->forward(input).square().mean().backward();
              adaptation->zero_grad();
            },
            device, options.repeats));
  }

  if (wants("step")) {
    HybridFlowNet net(HybridFlowNetOptions{});  // the update operator is the same for every prior kind
    net->to(device);
    FrameFeatures features;
    {
      const at::NoGradGuard no_grad;
      features = net->encode(images);
    }
    {
      const at::NoGradGuard no_grad;
      const corr::CorrBlock correlation(features.descriptor, ii, jj);
      add("step", "fwd", "float32", graph + ", volume given",
          measure(
              [&] {
                const at::NoGradGuard no_grad;
                GraphState state = initial_state(N, H, W, ii, jj);
                net->step(state, correlation, features);
              },
              device, options.repeats));
    }
    FrameFeatures leaves;
    leaves.descriptor = features.descriptor.detach().requires_grad_(true);
    leaves.hidden = features.hidden.detach().requires_grad_(true);
    leaves.input = features.input.detach().requires_grad_(true);
    add("step", "fwd+bwd", "float32", graph + ", volume built",
        measure(
            [&] {
              GraphState state = initial_state(N, H, W, ii, jj);
              const corr::CorrBlock correlation(leaves.descriptor, ii, jj);
              step_loss(state, net->step(state, correlation, leaves)).backward();
              net->zero_grad();
              for (at::Tensor* t : {&leaves.descriptor, &leaves.hidden, &leaves.input})
                t->mutable_grad() = at::Tensor();
            },
            device, options.repeats));
  }

  if (wants("encode+step")) {
    HybridFlowNetOptions net_options;
    net_options.prior = PriorKind::kFoundationStereo;
    HybridFlowNet net(net_options);
    randomize_weights(*net->prior_branch(), options.seed + 1);
    net->to(device);
    for (const std::string& name : options.dtypes) {
      net->prior_branch()->set_inference_dtype(parse_inference_dtype(name));
      add("encode+step", "fwd+bwd", name, graph,
          measure(
              [&] {
                const FrameFeatures features = net->encode(images);
                const corr::CorrBlock correlation(features.descriptor, ii, jj);
                GraphState state = initial_state(N, H, W, ii, jj);
                step_loss(state, net->step(state, correlation, features)).backward();
                net->zero_grad();
              },
              device, options.repeats));
    }
  }
  return result;
}

std::string net_benchmark_markdown(const NetBenchResult& result, const NetBenchOptions& options) {
  std::ostringstream out;
  out << "Device " << result.device_name << ", " << result.threads << " intra-op threads, working resolution "
      << options.height << "x" << options.width << " (prior " << options.height / 2 << "x" << options.width / 2
      << ", grid " << options.height / 8 << "x" << options.width / 8 << "), " << options.frames << " frames, "
      << result.edges << " edges, median of " << options.repeats
      << " after one warm-up; CPU: the process's user + system time (all threads); peak: "
      << (result.device_name == "cuda" ? "CUDA peak allocated bytes above those before the call"
                                       : "resident-set high-water mark above the resident set before the call")
      << ".\n\n";
  out << "| part | pass | prior dtype | input | time [ms] | CPU [ms] | peak [MiB] "
         "|\n|---|---|---|---|---:|---:|---:|\n";
  char line[512];
  for (const NetBenchRow& r : result.rows) {
    std::snprintf(line, sizeof(line), "| %s | %s | %s | %s | %.1f | %.1f | %s |\n", r.part.c_str(), r.pass.c_str(),
                  r.dtype.c_str(), r.input.c_str(), r.ms, r.cpu_ms, format_peak_mib(r.peak_mib).c_str());
    out << line;
  }
  return out.str();
}

}  // namespace fslam::net
