#include "fslam/net/descriptor_fusion.h"

#include <ATen/ATen.h>

#include "fslam/net/residual_encoder.h"
#include "fslam/util/check.h"

namespace fslam::net {

DescriptorFusionImpl::DescriptorFusionImpl(int64_t prior_dim, int64_t adaptation_dim, int64_t output_dim,
                                           int64_t residual_blocks)
    : prior_dim_(prior_dim), adaptation_dim_(adaptation_dim) {
  FSLAM_CHECK(prior_dim > 0 && adaptation_dim > 0 && output_dim > 0 && residual_blocks >= 0,
              "DescriptorFusion: dimensions must be positive and residual_blocks >= 0");
  merge_ = register_module(
      "merge", torch::nn::Conv2d(torch::nn::Conv2dOptions(prior_dim + adaptation_dim, output_dim, 3).padding(1)));
  blocks_ = register_module("blocks", torch::nn::Sequential());
  for (int64_t k = 0; k < residual_blocks; ++k) {
    blocks_->push_back(ResidualBlock(output_dim, output_dim, EncoderNorm::kInstance, 1));
  }
  project_ = register_module("project", torch::nn::Conv2d(torch::nn::Conv2dOptions(output_dim, output_dim, 1)));
}

at::Tensor DescriptorFusionImpl::forward(const at::Tensor& prior, const at::Tensor& adaptation) {
  FSLAM_CHECK(prior.dim() == 4 && prior.size(1) == prior_dim_, "DescriptorFusion: prior must be [M, ", prior_dim_,
              ", h, w], got ", prior.sizes());
  FSLAM_CHECK(adaptation.dim() == 4 && adaptation.size(1) == adaptation_dim_ && adaptation.size(0) == prior.size(0) &&
                  adaptation.size(2) == prior.size(2) && adaptation.size(3) == prior.size(3),
              "DescriptorFusion: adaptation must be [", prior.size(0), ", ", adaptation_dim_, ", ", prior.size(2), ", ",
              prior.size(3), "], got ", adaptation.sizes());
  at::Tensor x = at::relu(merge_->forward(at::cat({prior, adaptation}, 1)));
  if (!blocks_->is_empty()) x = blocks_->forward(x);
  return project_->forward(x);
}

}  // namespace fslam::net
