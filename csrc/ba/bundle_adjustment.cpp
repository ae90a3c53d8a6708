#include "fslam/ba/bundle_adjustment.h"

#include <ATen/ATen.h>
#include <ATen/Dispatch.h>
#include <ATen/Parallel.h>
#include <c10/core/GradMode.h>

#include <algorithm>
#include <sstream>
#include <vector>

#include "ba_dispatch.h"
#include "fslam/device/host_read.h"
#include "fslam/device/value_check.h"
#include "fslam/geom/se3.h"
#include "fslam/util/check.h"
#include "fused_direct.h"
#include "residuals.h"
#include "step_solve.h"
#include "system_assembly.h"
#include "system_layout.h"

namespace fslam::ba {
namespace {

void check_tensor(const at::Tensor& t, const char* name, const at::Tensor& like) {
  FSLAM_CHECK(t.defined(), "BA input ", name, " is undefined");
  FSLAM_CHECK(t.scalar_type() == like.scalar_type(), "BA input ", name, " must have the dtype of poses (",
              like.scalar_type(), "), got ", t.scalar_type());
  FSLAM_CHECK(t.device() == like.device(), "BA input ", name, " must be on the device of poses (", like.device(),
              "), got ", t.device());
}

void check_problem(const BaProblem& problem) {
  const at::Tensor& poses = problem.poses;
  FSLAM_CHECK(poses.defined() && poses.dim() == 3 && poses.size(2) == 7, "BA input poses must be [B, N, 7], got ",
              poses.defined() ? poses.sizes() : at::IntArrayRef{});
  FSLAM_CHECK(poses.scalar_type() == at::kFloat || poses.scalar_type() == at::kDouble,
              "BA input poses must be float32 or float64, got ", poses.scalar_type());
  const int64_t b = poses.size(0), n = poses.size(1);
  check_tensor(problem.disps, "disps", poses);
  FSLAM_CHECK(problem.disps.dim() == 4 && problem.disps.size(0) == b && problem.disps.size(1) == n,
              "BA input disps must be [B, N, h, w] with B = ", b, ", N = ", n, ", got ", problem.disps.sizes());
  check_tensor(problem.intrinsics, "intrinsics", poses);
  FSLAM_CHECK(problem.intrinsics.dim() == 3 && problem.intrinsics.size(0) == b && problem.intrinsics.size(1) == n &&
                  problem.intrinsics.size(2) == 4,
              "BA input intrinsics must be [B, N, 4], got ", problem.intrinsics.sizes());
  FSLAM_CHECK(problem.ii.defined() && problem.jj.defined() && problem.ii.dim() == 1 && problem.jj.dim() == 1 &&
                  problem.ii.size(0) == problem.jj.size(0),
              "BA inputs ii and jj must be [E] of the same length");
  FSLAM_CHECK(problem.ii.scalar_type() == at::kLong && problem.jj.scalar_type() == at::kLong,
              "BA inputs ii and jj must be int64");
  const int64_t e = problem.ii.size(0), h = problem.disps.size(2), w = problem.disps.size(3);
  for (const auto& [t, name] : {std::pair{problem.target, "target"}, std::pair{problem.weight, "weight"}}) {
    check_tensor(t, name, poses);
    FSLAM_CHECK(t.dim() == 5 && t.size(0) == b && t.size(1) == e && t.size(2) == h && t.size(3) == w && t.size(4) == 2,
                "BA input ", name, " must be [B, E, h, w, 2] = [", b, ", ", e, ", ", h, ", ", w, ", 2], got ",
                t.sizes());
  }
  if (problem.eta.defined()) {
    check_tensor(problem.eta, "eta", poses);
    FSLAM_CHECK(problem.eta.sizes() == problem.disps.sizes(),
                "BA input eta must be [B, N, h, w] = ", problem.disps.sizes(), ", got ", problem.eta.sizes());
    device::check_values((at::isfinite(problem.eta) & (problem.eta >= 0)).all(), "BA input eta must be finite and ≥ 0");
  }
  device::check_values(at::isfinite(poses).all(), "BA input poses contain NaN or Inf");
  device::check_values(at::isfinite(problem.disps).all(), "BA input disps contain NaN or Inf");
  device::check_values(at::isfinite(problem.intrinsics).all() & (problem.intrinsics.narrow(-1, 0, 2) > 0).all(),
                       "BA input intrinsics must be finite with fx, fy > 0");
}

// A step's [cost Σ ω·r², valid flow pixels, active geometry pixels] (float64). On the CPU one pass per edge, summed
// in edge order in float64 (the same for every thread count), instead of three full-size ATen temporaries per step;
// elsewhere, or under autograd, ATen's reductions.
at::Tensor step_summary(const Linearization& lin) {
  at::NoGradGuard no_grad;
  const at::Tensor &residual = lin.residual, &weight = lin.weight;
  const bool plain_cpu = residual.device().is_cpu() && residual.is_contiguous() && weight.is_contiguous() &&
                         residual.scalar_type() == weight.scalar_type() && lin.flow_valid.is_contiguous() &&
                         (!lin.geometry_active.defined() || lin.geometry_active.is_contiguous());
  if (!plain_cpu) {
    const at::Tensor cost = (weight * residual * residual).sum().to(at::kDouble);
    return at::stack(
        {cost, lin.flow_valid.sum().to(at::kDouble),
         lin.geometry_active.defined() ? lin.geometry_active.sum().to(at::kDouble) : at::zeros_like(cost)});
  }
  const int64_t edges = residual.size(0) * residual.size(1), rows = residual.numel() / std::max<int64_t>(edges, 1);
  const int64_t pixels = lin.flow_valid.numel() / std::max<int64_t>(edges, 1);
  std::vector<double> cost(static_cast<size_t>(edges), 0.0);
  std::vector<int64_t> valid(static_cast<size_t>(edges), 0), active(static_cast<size_t>(edges), 0);
  const bool* flow_valid = lin.flow_valid.data_ptr<bool>();
  const bool* geometry_active = lin.geometry_active.defined() ? lin.geometry_active.data_ptr<bool>() : nullptr;
  AT_DISPATCH_FLOATING_TYPES(residual.scalar_type(), "ba_step_summary", [&] {
    const scalar_t* r = residual.data_ptr<scalar_t>();
    const scalar_t* w = weight.data_ptr<scalar_t>();
    at::parallel_for(0, edges, 1, [&](int64_t begin, int64_t end) {
      for (int64_t e = begin; e < end; ++e) {
        double sum = 0.0;
        for (int64_t k = e * rows; k < (e + 1) * rows; ++k) sum += static_cast<double>(w[k]) * r[k] * r[k];
        cost[e] = sum;
        for (int64_t p = e * pixels; p < (e + 1) * pixels; ++p) {
          valid[e] += flow_valid[p];
          if (geometry_active != nullptr) active[e] += geometry_active[p];
        }
      }
    });
  });
  return step_summary_of_edges(cost, valid, active);
}

bool any_requires_grad(const BaProblem& p) {
  for (const at::Tensor* t : {&p.poses, &p.disps, &p.intrinsics, &p.target, &p.weight, &p.eta}) {
    if (t->defined() && t->requires_grad()) return true;
  }
  return false;
}

}  // namespace

std::string BaSummary::BriefReport() const {
  std::ostringstream out;
  out << "BA: " << steps << " steps, " << failed_steps << " failed factorisations";
  if (!cost.empty()) out << ", cost " << cost.front() << " -> " << cost.back() << " (at the last linearisation)";
  return out.str();
}

BaResult bundle_adjust(const BaProblem& problem, const BaOptions& options) {
  options.check();
  check_problem(problem);
  const bool fused = options.implementation == Implementation::kFused;
  if (fused) {
    FSLAM_CHECK(!(c10::GradMode::is_enabled() && any_requires_grad(problem)),
                "the fused BA implementation is not differentiable: use implementation=torch for autograd, or "
                "call it under no-grad");
    FSLAM_CHECK(fused_supports(problem.poses.device()), "the fused BA implementation runs on CPU",
                fused_cuda_compiled() ? " or CUDA" : "", " tensors (got ", problem.poses.device(),
                "); use implementation=torch on other devices");
  }
  const int64_t n = problem.poses.size(1);
  const int64_t fixed = std::min(options.fixed_poses, n);
  const SystemLayout layout =
      make_layout(problem.ii, problem.jj, n, options.fixed_poses, options.use_geometry, options.motion_only);

  at::Tensor poses = problem.poses, disps = problem.disps;
  const at::Tensor fixed_part = problem.poses.narrow(1, 0, fixed);
  BaResult result;
  // Each step's summary [cost, valid flow pixels, active geometry pixels, failed] stays on the device until the
  // steps are done: one host read per call instead of four per step (a synchronisation each on a GPU).
  std::vector<at::Tensor> step_summaries;
  for (int64_t step = 0; step < options.steps; ++step) {
    at::Tensor summary;
    StepSolution solution;
    if (fused && poses.device().is_cpu()) {
      at::NoGradGuard no_grad;
      const DirectStep direct = assemble_fused_direct_cpu(poses, disps, problem.intrinsics, problem.ii, problem.jj,
                                                          problem.target, problem.weight, problem.eta, layout, options);
      summary = direct.summary;
      solution = solve_sparse(direct.system, layout, options);
    } else if (fused) {
      at::NoGradGuard no_grad;
      const Linearization lin = linearize_fused(poses, disps, problem.intrinsics, problem.ii, problem.jj,
                                                problem.target, problem.weight, options);
      summary = step_summary(lin);
      solution = solve_sparse(assemble_fused(lin, problem.eta, layout, options), layout, options);
    } else {
      const Linearization lin =
          linearize(poses, disps, problem.intrinsics, problem.ii, problem.jj, problem.target, problem.weight, options);
      summary = step_summary(lin);
      solution = solve_dense(assemble_torch(lin, problem.eta, layout, options), layout, options);
    }
    step_summaries.push_back(at::cat({summary, solution.failed.any().to(at::kDouble).view({1})}));
    if (layout.num_poses > 0) {
      const at::Tensor moved = geom::se3::retr(poses.narrow(1, fixed, n - fixed), solution.dx.to(poses.scalar_type()));
      poses = at::cat({fixed_part, moved}, 1);
    }
    if (!options.motion_only) {
      disps = disps + solution.dz.to(disps.scalar_type()).view(disps.sizes());
      if (options.reset_disp_above > 0) {
        disps = at::where(disps > options.reset_disp_above, at::zeros_like(disps), disps);
      }
      disps = disps.clamp_min(options.min_disp);
    }
    ++result.summary.steps;
  }
  if (!step_summaries.empty()) {
    // Exact: float32 costs and pixel counts below 2^53 are float64 values.
    const at::Tensor host = device::read_to_host(at::stack(step_summaries), at::kDouble);
    const auto rows = host.accessor<double, 2>();
    for (int64_t step = 0; step < host.size(0); ++step) {
      result.summary.cost.push_back(rows[step][0]);
      result.summary.valid_flow_pixels.push_back(static_cast<int64_t>(rows[step][1]));
      result.summary.active_geometry_pixels.push_back(static_cast<int64_t>(rows[step][2]));
      if (rows[step][3] != 0.0) ++result.summary.failed_steps;
    }
  }
  result.poses = poses;
  result.disps = disps;
  return result;
}

}  // namespace fslam::ba
