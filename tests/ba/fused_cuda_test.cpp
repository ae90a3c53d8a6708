// The fused BA implementation on CUDA tensors against its CPU kernels and the torch implementation on the same
// inputs. Skipped, visibly, when no CUDA device is present (scripts/device_check.sh runs them on a GPU machine).
#include <ATen/Parallel.h>
#include <gtest/gtest.h>
#include <torch/cuda.h>

#include <limits>
#include <string>
#include <vector>

#include "ba_scene.h"
#include "edge_terms.h"
#include "edge_terms_cpu.h"
#include "fslam/ba/bundle_adjustment.h"
#include "fslam/util/check.h"
#include "fused_direct.h"
#include "fused_pixel.h"
#include "parallel_for_each.h"
#include "residuals.h"
#include "row_dots.h"
#include "step_solve.h"
#include "system_assembly.h"
#include "system_layout.h"
#include "test_support.h"

namespace fslam::ba {
namespace {

using fslam::testing::relative_error;
using testing::GraphKind;
using testing::Scene;
using testing::SceneOptions;

const at::Device kCuda(at::kCUDA, 0);

Scene scene(at::ScalarType dtype, uint64_t seed) {
  SceneOptions o;
  o.frames = 7;
  o.h = 16;
  o.w = 24;
  o.graph = GraphKind::kRandom;
  o.seed = seed;
  o.dtype = dtype;
  return testing::make_scene(o);
}

BaProblem problem_on(const Scene& s, const at::Tensor& poses, const at::Tensor& disps, const at::Device& device) {
  BaProblem p;
  p.poses = poses.to(device);
  p.disps = disps.to(device);
  p.intrinsics = s.intrinsics.to(device);
  p.ii = s.ii.to(device);
  p.jj = s.jj.to(device);
  p.target = s.target.to(device);
  p.weight = s.weight.to(device);
  p.eta = at::full(disps.sizes(), 1e-3, disps.options()).to(device);
  return p;
}

double mismatch_fraction(const at::Tensor& a, const at::Tensor& b) {
  return (a.cpu() != b.cpu()).to(at::kDouble).mean().item<double>();
}

TEST(BaFused, ReportsTheDevicesItRunsOn) {
  EXPECT_TRUE(fused_supports(at::Device(at::kCPU)));
  EXPECT_FALSE(fused_supports(at::Device(at::kMeta)));
}

// The CPU sums an edge's pose blocks as dot products over chunks of its weighted rows (edge_terms_cpu.h); the CUDA
// kernel per pixel in four groups of 36 accumulators (fused_pixel.h). Both against ATen's einsum, on an edge of
// several chunks whose rows of weight 0 hold NaN Jacobians (left out, so the sums stay finite).
TEST(BaFused, CpuEdgeTermsMatchTheCudaGroupsAndAten) {
  const int64_t edges = 2, hw = 301, rows = 4;
  at::manual_seed(3);
  const at::Tensor r = at::randn({edges, hw, rows}, at::kDouble);
  const at::Tensor w = at::rand({edges, hw, rows}, at::kDouble) * at::rand({edges, hw, rows}, at::kDouble).gt(0.4);
  const at::Tensor ji = at::randn({edges, hw, rows, 6}, at::kDouble), jj = at::randn({edges, hw, rows, 6}, at::kDouble);
  const at::Tensor jd = at::randn({edges, hw, rows}, at::kDouble), js = at::randn({edges, hw, 2}, at::kDouble);
  const at::Tensor unused = w.eq(0).unsqueeze(-1).expand_as(ji);
  ji.masked_fill_(unused, std::numeric_limits<double>::quiet_NaN());
  jj.masked_fill_(unused, std::numeric_limits<double>::quiet_NaN());
  jd.masked_fill_(w.eq(0), std::numeric_limits<double>::quiet_NaN());
  const at::TensorOptions d = at::TensorOptions().dtype(at::kDouble);
  const at::Tensor e_blocks = at::empty({edges, 2, 6, hw}, d), c = at::empty({edges, hw}, d);
  const at::Tensor wz = at::empty({edges, hw}, d), e_sample = at::empty({edges, 2, hw, 6}, d);
  const at::Tensor c_sample = at::empty({edges, hw}, d), w_sample = at::empty({edges, hw}, d);
  fused::PixelTermData<double> data{};
  data.residual = r.data_ptr<double>();
  data.weight = w.data_ptr<double>();
  data.jac_pose_i = ji.data_ptr<double>();
  data.jac_pose_j = jj.data_ptr<double>();
  data.jac_disp = jd.data_ptr<double>();
  data.jac_sample = js.data_ptr<double>();
  data.e_blocks = e_blocks.data_ptr<double>();
  data.c = c.data_ptr<double>();
  data.w = wz.data_ptr<double>();
  data.e_sample = e_sample.data_ptr<double>();
  data.c_sample = c_sample.data_ptr<double>();
  data.w_sample = w_sample.data_ptr<double>();
  for (int64_t e = 0; e < edges; ++e) {
    double h[108], v[12], groups[4][36] = {{0}};
    edge_terms_cpu(data, e, hw, rows, h, v);
    for (int64_t p = 0; p < hw; ++p) {
      for (int g = 0; g < 4; ++g) fused::accumulate_hessian_group(g, e, p, hw, rows, data, groups[g]);
    }
    for (int k = 0; k < 108; ++k) EXPECT_NEAR(groups[k / 36][k % 36], h[k], 1e-10) << "edge " << e << " entry " << k;
    for (int k = 0; k < 12; ++k) EXPECT_NEAR(groups[3][k], v[k], 1e-10);
    const at::Tensor wt = w[e].unsqueeze(-1);
    const at::Tensor a = at::nan_to_num(ji[e]), b = at::nan_to_num(jj[e]);
    const std::vector<at::Tensor> expected = {at::einsum("pri,prj->ij", {a * wt, a}),
                                              at::einsum("pri,prj->ij", {a * wt, b}),
                                              at::einsum("pri,prj->ij", {b * wt, b})};
    for (int k = 0; k < 108; ++k) {
      EXPECT_NEAR(h[k], expected[k / 36].view(-1)[k % 36].item<double>(), 1e-10) << "edge " << e << " entry " << k;
    }
    const at::Tensor v_i = (a * (w[e] * r[e]).unsqueeze(-1)).sum({0, 1}),
                     v_j = (b * (w[e] * r[e]).unsqueeze(-1)).sum({0, 1});
    for (int k = 0; k < 6; ++k) {
      EXPECT_NEAR(v[k], v_i[k].item<double>(), 1e-10);
      EXPECT_NEAR(v[6 + k], v_j[k].item<double>(), 1e-10);
    }
  }
  // The per-pixel terms are fused::pixel_terms' (one sample: E_i of pixel 7 of edge 1 against its rows).
  const at::Tensor rows7 =
      (w[1][7].unsqueeze(-1) * at::nan_to_num(ji[1][7]) * at::nan_to_num(jd[1][7]).unsqueeze(-1)).sum(0);
  for (int k = 0; k < 6; ++k) EXPECT_NEAR(e_blocks[1][0][k][7].item<double>(), rows7[k].item<double>(), 1e-12);
}

// The Schur fill's dot products (row_dots.h), with a length that leaves a tail past the last whole group of lanes.
TEST(BaFused, RowDotsMatchAten) {
  at::manual_seed(5);
  const at::Tensor a = at::randn({6, 37}, at::kDouble), b = at::randn({5, 37}, at::kDouble);
  at::Tensor out = at::empty({6, 5}, at::kDouble);
  row_dots(a.data_ptr<double>(), b.data_ptr<double>(), 6, 5, 37, out.data_ptr<double>());
  EXPECT_LT(relative_error(out, a.mm(b.t())), 1e-14);
}

// The CPU loops' dynamic schedule: every item exactly once, with any thread count and inside a parallel region
// (where ATen runs the loop on the calling thread).
TEST(BaFused, ParallelForEachVisitsEveryItemOnce) {
  const int threads = at::get_num_threads();
  for (const int t : {1, 2, 3}) {
    at::set_num_threads(t);
    for (const int64_t n : {0, 1, 5, 97}) {
      std::vector<int> visits(static_cast<size_t>(n), 0);
      parallel_for_each(n, [&](int64_t k) { ++visits[static_cast<size_t>(k)]; });
      for (int64_t k = 0; k < n; ++k) EXPECT_EQ(visits[static_cast<size_t>(k)], 1) << t << " threads, item " << k;
    }
    std::vector<int> nested(40, 0);
    at::parallel_for(0, 4, 1, [&](int64_t begin, int64_t end) {
      for (int64_t part = begin; part < end; ++part) {
        parallel_for_each(10, [&](int64_t k) { ++nested[static_cast<size_t>(part * 10 + k)]; });
      }
    });
    for (size_t k = 0; k < nested.size(); ++k) EXPECT_EQ(nested[k], 1) << t << " threads, nested item " << k;
  }
  at::set_num_threads(threads);
}

// The CPU's direct assembly (fused_direct.h) against the stored path it replaces in bundle_adjust: linearize_fused,
// then assemble_fused, with the step's summary taken from the stored rows. Bit for bit, as both round every row to
// the problem's dtype and sum in the same order: float and double, with and without the geometry rows, a batch of
// two, pixels without flow weight, NaN targets and weights, with and without η.
TEST(BaFused, TheDirectCpuStepEqualsTheStoredLinearisationsAssembly) {
  for (const at::ScalarType dtype : {at::kFloat, at::kDouble}) {
    for (const bool geometry : {false, true}) {
      const Scene s = scene(dtype, 111);
      const auto [poses_a, disps_a] = testing::perturb(s, 2, 112, 0.02, 0.02, 0.1, 0.2);
      const auto [poses_b, disps_b] = testing::perturb(s, 2, 113, 0.03, 0.02, 0.1, 0.2);
      const at::Tensor poses = at::cat({poses_a, poses_b}), disps = at::cat({disps_a, disps_b});
      const at::Tensor intrinsics = at::cat({s.intrinsics, s.intrinsics});
      at::Tensor target = at::cat({s.target, s.target}), weight = at::cat({s.weight, s.weight});
      const int64_t h = s.disps.size(2), w = s.disps.size(3);
      weight.masked_fill_((at::arange(h * w).reshape({h, w}) % 3 == 0).view({1, 1, h, w, 1}), 0.0);
      target[1][2][3][4][0] = std::numeric_limits<double>::quiet_NaN();
      weight[0][1][5][6][1] = std::numeric_limits<double>::quiet_NaN();
      BaOptions options;
      options.use_geometry = geometry;
      const SystemLayout layout = make_layout(s.ii, s.jj, 7, 2, geometry);
      at::NoGradGuard no_grad;
      const Linearization lin = linearize_fused(poses, disps, intrinsics, s.ii, s.jj, target, weight, options);
      ASSERT_GT(lin.flow_valid.sum().item<int64_t>(), 0);
      if (geometry) {
        ASSERT_GT(lin.geometry_active.sum().item<int64_t>(), 100);
      }
      for (const bool with_eta : {false, true}) {
        const at::Tensor eta = with_eta ? at::full(disps.sizes(), 0.01, disps.options()) : at::Tensor();
        const ReducedSystem stored = assemble_fused(lin, eta, layout, options);
        const DirectStep direct =
            assemble_fused_direct_cpu(poses, disps, intrinsics, s.ii, s.jj, target, weight, eta, layout, options);
        const std::string what = std::string(geometry ? "geometry" : "flow only") + (with_eta ? ", η" : "");
        EXPECT_TRUE(at::equal(direct.system.s_blocks, stored.s_blocks)) << what << " " << dtype;
        EXPECT_TRUE(at::equal(direct.system.rhs, stored.rhs)) << what;
        EXPECT_TRUE(at::equal(direct.system.e_blocks, stored.e_blocks)) << what;
        EXPECT_TRUE(at::equal(direct.system.inv_c, stored.inv_c)) << what;
        EXPECT_TRUE(at::equal(direct.system.w_disp, stored.w_disp)) << what;
        const at::Tensor r = lin.residual.to(at::kDouble), wt = lin.weight.to(at::kDouble);
        EXPECT_NEAR(direct.summary[0].item<double>(), (wt * r * r).sum().item<double>(),
                    1e-12 * direct.summary[0].item<double>());
        EXPECT_EQ(direct.summary[1].item<double>(), lin.flow_valid.sum().item<double>());
        EXPECT_EQ(direct.summary[2].item<double>(), geometry ? lin.geometry_active.sum().item<double>() : 0.0);
      }
    }
  }
}

TEST(BaFusedCuda, RunsOnTheCudaDevice) {
  FSLAM_REQUIRE_CUDA();
  EXPECT_TRUE(fused_supports(kCuda)) << "a CUDA device is present but this build has no BA CUDA kernels";
}

// On a GPU the kernel's per-edge blocks (in the kernels' packed layout) are summed by the ATen reduction of the
// torch implementation. The same path on the CPU kernel's blocks gives the CPU's fixed-order reduction.
TEST(BaFused, KernelBlocksSummedByAtenMatchTheCpuReduction) {
  for (const bool geometry : {false, true}) {
    const Scene s = scene(at::kDouble, 61);
    const auto [poses0, disps0] = testing::perturb(s, 2, 62, 0.02, 0.02, 0.1, 0.2);
    BaOptions options;
    options.use_geometry = geometry;
    at::NoGradGuard no_grad;
    const Linearization lin = linearize_fused(poses0, disps0, s.intrinsics, s.ii, s.jj, s.target, s.weight, options);
    const at::Tensor eta = at::full(disps0.sizes(), 0.01, disps0.options());
    const SystemLayout layout = make_layout(s.ii, s.jj, 7, 2, geometry);
    const ReducedSystem a = assemble_fused(lin, eta, layout, options);
    const ReducedSystem b =
        reduce_edge_terms(edge_terms_fused(lin).unpack(), lin.corner_index, lin.corner_weight, eta, layout, options);
    EXPECT_LT(relative_error(b.s_blocks, a.s_blocks), 1e-12) << "geometry " << geometry;
    EXPECT_LT(relative_error(b.rhs, a.rhs), 1e-12);
    EXPECT_LT(relative_error(b.e_blocks, a.e_blocks), 1e-12);
    EXPECT_LT(relative_error(b.inv_c, a.inv_c), 1e-12);
    EXPECT_LT(relative_error(b.w_disp, a.w_disp), 1e-12);
  }
}

// The same per-pixel code (fused_pixel.h) on both devices: float64 arithmetic, so the outputs agree to rounding
// (the GPU contracts multiply-adds); gates and masks may flip only on exact ties.
TEST(BaFusedCuda, LinearizationMatchesTheCpuKernel) {
  FSLAM_REQUIRE_CUDA();
  for (const at::ScalarType dtype : {at::kDouble, at::kFloat}) {
    for (const bool geometry : {false, true}) {
      const Scene s = scene(dtype, 71);
      const auto [poses0, disps0] = testing::perturb(s, 2, 72, 0.02, 0.02, 0.1, 0.2);
      BaOptions options;
      options.use_geometry = geometry;
      at::NoGradGuard no_grad;
      const Linearization cpu = linearize_fused(poses0, disps0, s.intrinsics, s.ii, s.jj, s.target, s.weight, options);
      const Linearization gpu =
          linearize_fused(poses0.to(kCuda), disps0.to(kCuda), s.intrinsics.to(kCuda), s.ii.to(kCuda), s.jj.to(kCuda),
                          s.target.to(kCuda), s.weight.to(kCuda), options);
      ASSERT_TRUE(gpu.residual.is_cuda());
      const double tolerance = dtype == at::kDouble ? 1e-9 : 1e-5;
      EXPECT_EQ(mismatch_fraction(cpu.flow_valid, gpu.flow_valid), 0.0);
      if (geometry) {
        EXPECT_LT(mismatch_fraction(cpu.geometry_active, gpu.geometry_active), 1e-3);
      }
      // Rows whose weights agree (all, but for a flipped gate) carry the same residuals and Jacobians.
      const at::Tensor same = (cpu.weight == gpu.weight.cpu()).all(-1);  // [B, E, hw]
      EXPECT_GT(same.to(at::kDouble).mean().item<double>(), 0.999);
      const auto where_same = [&](const at::Tensor& t, int64_t extra_dims) {
        at::Tensor mask = same;
        for (int64_t k = 0; k < extra_dims; ++k) mask = mask.unsqueeze(-1);
        return at::where(mask, t.cpu(), at::zeros_like(t.cpu()));
      };
      EXPECT_LT(relative_error(where_same(gpu.residual, 1), where_same(cpu.residual, 1)), tolerance);
      EXPECT_LT(relative_error(where_same(gpu.jac_pose_i, 2), where_same(cpu.jac_pose_i, 2)), tolerance);
      EXPECT_LT(relative_error(where_same(gpu.jac_pose_j, 2), where_same(cpu.jac_pose_j, 2)), tolerance);
      EXPECT_LT(relative_error(where_same(gpu.jac_disp, 1), where_same(cpu.jac_disp, 1)), tolerance);
      if (geometry) {
        EXPECT_LT(relative_error(where_same(gpu.jac_sample, 1), where_same(cpu.jac_sample, 1)), tolerance);
        EXPECT_LT(relative_error(where_same(gpu.corner_weight, 1), where_same(cpu.corner_weight, 1)), tolerance);
        EXPECT_LT(mismatch_fraction(gpu.corner_index, cpu.corner_index), 1e-3);
      }
    }
  }
}

// The per-edge blocks of our CUDA kernel, summed by ATen, against the CPU kernel's fixed-order sums of the same
// linearisation (float64 both: only the summation order differs).
TEST(BaFusedCuda, AssemblyMatchesTheCpuKernel) {
  FSLAM_REQUIRE_CUDA();
  for (const bool geometry : {false, true}) {
    const Scene s = scene(at::kDouble, 81);
    const auto [poses0, disps0] = testing::perturb(s, 2, 82, 0.02, 0.02, 0.1, 0.2);
    BaOptions options;
    options.use_geometry = geometry;
    at::NoGradGuard no_grad;
    const Linearization cpu = linearize_fused(poses0, disps0, s.intrinsics, s.ii, s.jj, s.target, s.weight, options);
    Linearization gpu = cpu;
    for (at::Tensor* t : {&gpu.residual, &gpu.weight, &gpu.jac_pose_i, &gpu.jac_pose_j, &gpu.jac_disp, &gpu.flow_valid,
                          &gpu.geometry_active, &gpu.jac_sample, &gpu.corner_index, &gpu.corner_weight}) {
      if (t->defined()) *t = t->to(kCuda);
    }
    const at::Tensor eta = at::full(disps0.sizes(), 0.01, disps0.options());
    const SystemLayout layout = make_layout(s.ii, s.jj, 7, 2, geometry);
    const ReducedSystem a = assemble_fused(cpu, eta, layout, options);
    const ReducedSystem b = assemble_fused(gpu, eta.to(kCuda), layout, options);
    ASSERT_TRUE(b.s_blocks.is_cuda());
    EXPECT_LT(relative_error(b.s_blocks.cpu(), a.s_blocks), 1e-10) << "geometry " << geometry;
    EXPECT_LT(relative_error(b.rhs.cpu(), a.rhs), 1e-10);
    EXPECT_LT(relative_error(b.e_blocks.cpu(), a.e_blocks), 1e-10);
    EXPECT_LT(relative_error(b.inv_c.cpu(), a.inv_c), 1e-10);
    EXPECT_LT(relative_error(b.w_disp.cpu(), a.w_disp), 1e-10);
    // And the whole step: the reduced system solved on the host, back-substituted on the GPU.
    const StepSolution da = solve_sparse(a, layout, options), db = solve_sparse(b, layout, options);
    EXPECT_TRUE(db.dz.is_cuda());
    EXPECT_LT(relative_error(db.dx.cpu(), da.dx), 1e-8);
    EXPECT_LT(relative_error(db.dz.cpu(), da.dz), 1e-8);
  }
}

TEST(BaFusedCuda, StepsAgreeWithTorchAndFixedPosesStay) {
  FSLAM_REQUIRE_CUDA();
  for (const at::ScalarType dtype : {at::kDouble, at::kFloat}) {
    const Scene s = scene(dtype, 91);
    const auto [poses0, disps0] = testing::perturb(s, 2, 92, 0.02, 0.02, 0.1, 0.2);
    BaOptions torch_options;
    torch_options.steps = 3;
    BaOptions fused = torch_options;
    fused.implementation = Implementation::kFused;
    at::NoGradGuard no_grad;
    const BaResult reference = bundle_adjust(problem_on(s, poses0, disps0, at::kCPU), torch_options);
    const BaResult result = bundle_adjust(problem_on(s, poses0, disps0, kCuda), fused);
    ASSERT_TRUE(result.poses.is_cuda());
    const double tolerance = dtype == at::kDouble ? 1e-4 : 3e-3;  // as FusedAgreesWithTorch on the CPU
    EXPECT_LT(relative_error(result.poses.cpu(), reference.poses), tolerance);
    EXPECT_LT(relative_error(result.disps.cpu(), reference.disps), tolerance);
    EXPECT_TRUE(at::equal(result.poses.narrow(1, 0, 2).cpu(), poses0.narrow(1, 0, 2)));
    EXPECT_EQ(result.summary.failed_steps, 0);
  }
}

TEST(BaFusedCuda, DegenerateInputsGiveFiniteOutputs) {
  FSLAM_REQUIRE_CUDA();
  const Scene s = scene(at::kFloat, 101);
  const auto [poses0, disps0] = testing::perturb(s, 2, 102, 0.01, 0.01, 0.05, 0.1);
  BaOptions options;
  options.implementation = Implementation::kFused;
  at::NoGradGuard no_grad;
  const auto expect_finite = [&](const BaResult& r, const at::Tensor& poses) {
    EXPECT_TRUE(at::isfinite(r.poses).all().item<bool>());
    EXPECT_TRUE(at::isfinite(r.disps).all().item<bool>());
    EXPECT_GE(r.disps.min().item<double>(), options.min_disp - 1e-9);
    EXPECT_TRUE(at::equal(r.poses.narrow(1, 0, 2).cpu(), poses.narrow(1, 0, 2).cpu()));
  };
  {  // zero weights
    BaProblem p = problem_on(s, poses0, disps0, kCuda);
    p.weight = at::zeros_like(p.weight);
    const BaResult r = bundle_adjust(p, options);
    expect_finite(r, poses0);
    EXPECT_LT((r.poses.cpu() - poses0).abs().max().item<double>(), 1e-6);
  }
  {  // NaN targets and weights
    BaProblem p = problem_on(s, poses0, disps0, kCuda);
    p.target = p.target.clone();
    p.target.narrow(2, 0, 3).fill_(std::numeric_limits<float>::quiet_NaN());
    p.weight = p.weight.clone();
    p.weight.narrow(3, 0, 2).fill_(std::numeric_limits<float>::quiet_NaN());
    expect_finite(bundle_adjust(p, options), poses0);
  }
  {  // inverse depth 0 everywhere
    expect_finite(bundle_adjust(problem_on(s, poses0, at::zeros_like(disps0), kCuda), options), poses0);
  }
  {  // coinciding frames
    at::Tensor poses = poses0.clone();
    poses[0][3] = poses0[0][2];
    expect_finite(bundle_adjust(problem_on(s, poses, disps0, kCuda), options), poses);
  }
}

}  // namespace
}  // namespace fslam::ba
