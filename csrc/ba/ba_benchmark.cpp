#include "fslam/ba/ba_benchmark.h"

#include <ATen/ATen.h>
#include <ATen/Context.h>
#include <ATen/Parallel.h>

#include <algorithm>
#include <chrono>
#include <iomanip>
#include <map>
#include <sstream>

#include "fslam/ba/bundle_adjustment.h"
#include "fslam/geom/projective.h"
#include "fslam/geom/se3.h"
#include "fslam/util/check.h"

namespace fslam::ba {
namespace {

struct BenchProblem {
  BaProblem problem;
  int64_t edges = 0;
};

// Keyframes along x looking at the plane Z_w = 3 + 0.1·X_w; inverse depths ray-cast in closed form, targets
// induced by the true state plus 0.1 px noise, the state perturbed by 1 cm / 0.5° / 5 %; a `weighted_fraction` of the
// (edge, pixel)s keeps its flow weight.
BenchProblem make_problem(int64_t n, int64_t h, int64_t w, uint64_t seed, double weighted_fraction) {
  at::manual_seed(static_cast<uint64_t>(seed * 1000 + n));
  const auto opts = at::TensorOptions().dtype(at::kFloat);
  const double f = 0.9 * w, cx = (w - 1) / 2.0, cy = (h - 1) / 2.0;
  at::Tensor xi = at::zeros({1, n, 6}, opts);
  xi.select(-1, 0).copy_(-0.05 * at::arange(n, opts));
  xi.narrow(-1, 3, 3).normal_(0.0, 0.01);
  const at::Tensor poses = geom::se3::exp(xi);
  const at::Tensor intrinsics = at::tensor({f, f, cx, cy}, opts).repeat({1, n, 1});
  // Ray p = c + t·dir, dir = Rᵀ(x_n, y_n, 1): c_z + t·dir_z = 3 + 0.1·(c_x + t·dir_x); camera depth = t.
  const at::Tensor grid = geom::pixel_grid(h, w, opts);
  const at::Tensor ray =
      at::stack({(grid.select(-1, 0) - cx) / f, (grid.select(-1, 1) - cy) / f, at::ones({h, w}, opts)}, -1);
  const at::Tensor world_from_cam = geom::se3::inv(poses[0]);  // [n, 7]
  const at::Tensor centre = world_from_cam.narrow(-1, 0, 3).view({n, 1, 1, 3});
  const at::Tensor rot = at::cat({at::zeros({n, 3}, opts), world_from_cam.narrow(-1, 3, 4)}, -1).view({n, 1, 1, 7});
  const at::Tensor dir = geom::se3::act(rot, ray.unsqueeze(0));
  const at::Tensor t =
      (3.0 + 0.1 * centre.select(-1, 0) - centre.select(-1, 2)) / (dir.select(-1, 2) - 0.1 * dir.select(-1, 0));
  const at::Tensor disps = (1.0 / t).unsqueeze(0);
  std::vector<int64_t> ii, jj;
  for (int64_t k = 1; k < n; ++k) {
    for (int64_t back = 1; back <= 3 && k - back >= 0; ++back) {
      ii.insert(ii.end(), {k, k - back});
      jj.insert(jj.end(), {k - back, k});
    }
    if (k >= 8 && k % 4 == 0) {
      ii.insert(ii.end(), {k, k - 8});
      jj.insert(jj.end(), {k - 8, k});
    }
  }
  BenchProblem out;
  out.edges = static_cast<int64_t>(ii.size());
  BaProblem& p = out.problem;
  p.ii = at::tensor(ii, at::kLong);
  p.jj = at::tensor(jj, at::kLong);
  p.intrinsics = intrinsics;
  const geom::EdgeProjection truth = geom::project_edges(poses, disps, intrinsics, p.ii, p.jj, false);
  p.target = truth.coords + 0.1 * at::randn(truth.coords.sizes(), opts);
  p.weight = 0.5 + 0.5 * at::rand(truth.coords.sizes(), opts);
  if (weighted_fraction < 1.0) {
    const at::Tensor weighted = at::rand({1, out.edges, h, w, 1}, opts).lt(weighted_fraction);
    p.weight = p.weight * weighted.to(at::kFloat);
  }
  p.eta = at::full(disps.sizes(), 0.01, opts);
  at::Tensor noise = at::zeros({1, n, 6}, opts);
  noise.narrow(-1, 0, 3).normal_(0.0, 0.01);
  noise.narrow(-1, 3, 3).normal_(0.0, 0.009);
  noise.narrow(1, 0, 1).zero_();
  p.poses = geom::se3::retr(poses, noise);
  p.disps = disps * (1.0 + 0.05 * at::randn(disps.sizes(), opts));
  return out;
}

BaProblem on_device(const BaProblem& p, const at::Device& device) {
  BaProblem out = p;
  for (at::Tensor* t :
       {&out.poses, &out.disps, &out.intrinsics, &out.ii, &out.jj, &out.target, &out.weight, &out.eta}) {
    *t = t->to(device);
  }
  return out;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

void BaBenchOptions::check() const {
  FSLAM_CHECK(!keyframes.empty(), "bench ba: --keyframes is empty");
  for (int64_t k : keyframes) FSLAM_CHECK(k >= 2, "bench ba: every keyframe count must be ≥ 2, got ", k);
  FSLAM_CHECK(height >= 4 && width >= 4, "bench ba: the grid must be at least 4×4, got ", height, "×", width);
  FSLAM_CHECK(repeats >= 1, "bench ba: --repeats must be ≥ 1, got ", repeats);
  FSLAM_CHECK(weighted_fraction > 0.0 && weighted_fraction <= 1.0,
              "bench ba: --weighted-fraction must be in (0, 1], got ", weighted_fraction);
  FSLAM_CHECK(!implementations.empty(), "bench ba: no implementation selected");
  for (const std::string& name : implementations) parse_implementation(name);
  FSLAM_CHECK(device == "cpu" || device == "cuda", "bench ba: --device must be cpu or cuda, got '", device, "'");
  if (device == "cuda") {
    FSLAM_CHECK(at::hasCUDA(), "bench ba: --device cuda, but no CUDA device is available");
    for (const std::string& name : implementations) {
      FSLAM_CHECK(parse_implementation(name) != Implementation::kFused || fused_supports(at::Device(at::kCUDA)),
                  "bench ba: this build has no CUDA kernels for the fused implementation");
    }
  }
}

std::vector<BaBenchRow> run_ba_benchmark(const BaBenchOptions& options) {
  options.check();
  at::NoGradGuard no_grad;
  std::vector<BaBenchRow> rows;
  for (int64_t n : options.keyframes) {
    BenchProblem bench = make_problem(n, options.height, options.width, options.seed, options.weighted_fraction);
    bench.problem = on_device(bench.problem, at::Device(options.device));
    for (const std::string& name : options.implementations) {
      BaOptions ba;
      ba.steps = 1;
      ba.fixed_poses = 1;
      ba.use_geometry = options.geometry;
      ba.implementation = parse_implementation(name);
      bundle_adjust(bench.problem, ba);  // warm-up
      std::vector<double> times;
      for (int64_t r = 0; r < options.repeats; ++r) {
        const auto start = std::chrono::steady_clock::now();
        // Reading a value back waits for the device.
        bundle_adjust(bench.problem, ba).disps.sum().item<double>();
        times.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
      }
      rows.push_back({n, bench.edges, name, median(times)});
    }
  }
  return rows;
}

std::string ba_benchmark_markdown(const std::vector<BaBenchRow>& rows, const BaBenchOptions& options) {
  std::ostringstream out;
  out << "BA step (1 Gauss–Newton step: linearise, assemble, Schur, solve, update), grid " << options.height << "×"
      << options.width << ", geometry " << (options.geometry ? "on" : "off") << ", "
      << (options.device == "cuda" ? std::string("CUDA") : std::to_string(at::get_num_threads()) + " CPU threads")
      << ", median of " << options.repeats;
  if (options.weighted_fraction < 1.0) out << ", " << 100 * options.weighted_fraction << " % of the pixels weighted";
  out << "\n\n";
  out << "| keyframes | edges | pixel-edges |";
  for (const std::string& name : options.implementations) out << " " << name << " ms/step |";
  const bool ratio = options.implementations.size() == 2;
  if (ratio) out << " " << options.implementations[0] << " / " << options.implementations[1] << " |";
  out << "\n|---|---|---|";
  for (size_t k = 0; k < options.implementations.size() + (ratio ? 1 : 0); ++k) out << "---|";
  out << "\n";
  std::map<int64_t, std::vector<const BaBenchRow*>> by_size;
  for (const BaBenchRow& row : rows) by_size[row.keyframes].push_back(&row);
  for (const auto& [n, group] : by_size) {
    out << "| " << n << " | " << group.front()->edges << " | " << group.front()->edges * options.height * options.width
        << " |";
    for (const BaBenchRow* row : group) out << " " << std::fixed << std::setprecision(1) << row->ms_per_step << " |";
    if (ratio && group.size() == 2) {
      out << " " << std::fixed << std::setprecision(2) << group[0]->ms_per_step / group[1]->ms_per_step << " |";
    }
    out << "\n";
  }
  return out.str();
}

}  // namespace fslam::ba
