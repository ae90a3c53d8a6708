#include "fslam/net/prior/prior_branch.h"

#include "fslam/device/upload.h"
#include "fslam/net/autocast.h"
#include "fslam/util/check.h"
#include "layers.h"

namespace fslam::net::prior {

using namespace detail;

// FoundationStereo's ChannelAttentionEnhancement (`cam`: σ(fc(avgpool) + fc(maxpool)), fc = 1×1 128→8, ReLU,
// 1×1 8→128, no biases) and SpatialAttentionExtractor (`sam`: σ(conv7×7([mean_c, max_c]))).
struct PriorBranch::Attention {
  std::shared_ptr<Conv2d> fc0, fc2, samconv;
  at::Tensor channel(const at::Tensor& x) const {
    auto fc = [&](const at::Tensor& t) { return fc2->forward(at::relu(fc0->forward(t))); };
    at::Tensor avg = at::mean(x, {2, 3}, /*keepdim=*/true);
    at::Tensor max = at::amax(x, {2, 3}, /*keepdim=*/true);
    return at::sigmoid(fc(avg) + fc(max));
  }
  at::Tensor spatial(const at::Tensor& x) const {
    at::Tensor avg = at::mean(x, {1}, /*keepdim=*/true);
    at::Tensor max = at::amax(x, {1}, /*keepdim=*/true);
    return at::sigmoid(samconv->forward(at::cat({avg, max}, 1)));
  }
};

PriorBranch::PriorBranch(PriorBranchOptions options) : options_(options) {
  feature_ = register_module("feature", std::make_shared<FeatureNet>());
  cnet_ = register_module("cnet", std::make_shared<ContextNet>());
  if (options_.attention) {
    attention_ = std::make_shared<Attention>();
    auto sam = register_module("sam", std::make_shared<Container>());
    attention_->samconv = sam->add("samconv", std::make_shared<Conv2d>(2, 1, 7, 1, 3, false));
    auto cam = register_module("cam", std::make_shared<Container>());
    auto fc = cam->add("fc", std::make_shared<Container>());
    attention_->fc0 = fc->add("0", std::make_shared<Conv2d>(128, 8, 1, 1, 0, false));
    attention_->fc2 = fc->add("2", std::make_shared<Conv2d>(8, 128, 1, 1, 0, false));
  }
  freeze(*this);
}

void PriorBranch::train(bool /*on*/) {
  torch::nn::Module::train(false);
}

void PriorBranch::set_inference_dtype(at::ScalarType dtype) {
  FSLAM_CHECK(dtype == at::kFloat || dtype == at::kHalf || dtype == at::kBFloat16,
              "PriorBranch: inference dtype must be float32, float16 or bfloat16, got ", c10::toString(dtype));
  inference_dtype_ = dtype;
}

void PriorBranch::check_inference_dtype() const {
  if (inference_dtype_ == at::kFloat) return;
  const at::Tensor weight = feature_net().parameters()[0];  // parameters() returns a temporary vector
  FSLAM_CHECK(weight.is_cuda(), "PriorBranch: ", inference_dtype_name(inference_dtype_),
              " inference runs on CUDA only (autocast), but the weights are on ", weight.device().str(),
              "; move the branch to a CUDA device or use float32");
  FSLAM_CHECK(weight.scalar_type() == at::kFloat, "PriorBranch: ", inference_dtype_name(inference_dtype_),
              " inference needs float32 weights, got ", c10::toString(weight.scalar_type()));
}

namespace {
// Outputs of a reduced-precision run come back in float32 (undefined tensors stay undefined).
void to_float(at::Tensor& t) {
  if (t.defined()) t = t.to(at::kFloat);
}
}  // namespace

at::Tensor PriorBranch::normalize_image(const at::Tensor& image) {
  const auto opts = image.options();
  // Uploaded without waiting (at::tensor with CUDA options copies from pageable memory: a synchronisation).
  at::Tensor mean =
      device::upload(at::tensor({0.485, 0.456, 0.406}, at::kDouble), opts.device()).to(opts).view({1, 3, 1, 1});
  at::Tensor std =
      device::upload(at::tensor({0.229, 0.224, 0.225}, at::kDouble), opts.device()).to(opts).view({1, 3, 1, 1});
  return ((image / 255.0) - mean) / std;
}

PriorFeatures PriorBranch::features(const at::Tensor& image_half, TensorTaps* taps) const {
  at::NoGradGuard no_grad;
  FSLAM_CHECK(image_half.dim() == 4 && image_half.size(1) == 3, "PriorBranch: image must be [B, 3, h, w], got ",
              image_half.sizes());
  FSLAM_CHECK(at::isFloatingType(image_half.scalar_type()), "PriorBranch::features: image must be floating point");
  check_inference_dtype();
  const CudaAutocastScope autocast(inference_dtype_);
  at::Tensor norm = normalize_image(image_half.to(feature_net().parameters()[0].scalar_type()));
  tap(taps, "image_norm", norm);
  PriorFeatures out;
  out.feature = feature_->forward(norm, taps);
  out.cnet = cnet_->forward(norm, out.feature.vit_feat, 3, taps);
  if (inference_dtype_ != at::kFloat) {
    for (at::Tensor* t :
         {&out.feature.x4, &out.feature.x8, &out.feature.x16, &out.feature.x32, &out.feature.vit_feat}) {
      to_float(*t);
    }
    for (at::Tensor& t : out.cnet.hidden) to_float(t);
    for (at::Tensor& t : out.cnet.context) to_float(t);
  }
  return out;
}

PriorPadding PriorPadding::for_half_size(int64_t half_height, int64_t half_width) {
  const auto split = [](int64_t size, int64_t& before, int64_t& after) {
    const int64_t pad = (32 - size % 32) % 32;
    before = pad / 8 * 4;
    after = pad - before;
  };
  PriorPadding p;
  split(half_height, p.top, p.bottom);
  split(half_width, p.left, p.right);
  return p;
}

PriorOutput PriorBranch::forward(const at::Tensor& image) const {
  return forward_context(forward_features(image));
}

PriorFeatureStage PriorBranch::forward_features(const at::Tensor& image) const {
  at::NoGradGuard no_grad;
  FSLAM_CHECK(image.dim() == 4 && image.size(1) == 3, "PriorBranch: image must be [B, 3, H, W], got ", image.sizes());
  FSLAM_CHECK(image.size(2) % 8 == 0 && image.size(3) % 8 == 0 && image.size(2) > 0 && image.size(3) > 0,
              "PriorBranch: image height and width must be positive multiples of 8, got ", image.size(2), "x",
              image.size(3));
  FSLAM_CHECK(image.scalar_type() == at::kByte || at::isFloatingType(image.scalar_type()),
              "PriorBranch: image must be uint8 or floating point (0..255), got ", image.scalar_type());
  check_inference_dtype();
  const CudaAutocastScope autocast(inference_dtype_);
  const auto dtype = feature_net().parameters()[0].scalar_type();
  at::Tensor half = at::avg_pool2d(image.to(dtype), {2, 2}, {2, 2});
  const PriorPadding pad = PriorPadding::for_half_size(half.size(2), half.size(3));
  if (pad.top + pad.bottom + pad.left + pad.right > 0) {
    half = at::replication_pad2d(half, {pad.left, pad.right, pad.top, pad.bottom});
  }
  PriorFeatureStage stage;
  stage.norm = normalize_image(half);
  stage.grid_top = pad.top / 4;
  stage.grid_left = pad.left / 4;
  FeatureNetOutput f = feature_->forward(stage.norm);
  stage.features = f.x4.narrow(2, stage.grid_top, image.size(2) / 8).narrow(3, stage.grid_left, image.size(3) / 8);
  stage.vit_feat = f.vit_feat;
  if (inference_dtype_ != at::kFloat) to_float(stage.features);
  return stage;
}

PriorOutput PriorBranch::forward_context(const PriorFeatureStage& stage) const {
  at::NoGradGuard no_grad;
  FSLAM_CHECK(stage.norm.defined() && stage.vit_feat.defined() && stage.features.defined(),
              "PriorBranch::forward_context: the stage lacks FeatureNet's outputs (use forward_features)");
  check_inference_dtype();
  const CudaAutocastScope autocast(inference_dtype_);
  ContextNetOutput c = cnet_->forward(stage.norm, stage.vit_feat, /*levels=*/1);
  PriorOutput out;
  out.features = stage.features;
  at::Tensor hidden = at::tanh(c.hidden[0]);
  at::Tensor context = at::relu(c.context[0]);
  at::Tensor spatial_attention;
  // On the padded map, as FoundationStereo (its padder crops only the final disparity).
  if (attention_) {
    context = attention_->channel(context) * context;
    spatial_attention = attention_->spatial(context);
  }
  const auto to_grid = [&](const at::Tensor& t) {
    return t.defined()
               ? t.narrow(2, stage.grid_top, stage.features.size(2)).narrow(3, stage.grid_left, stage.features.size(3))
               : t;
  };
  out.hidden = to_grid(hidden);
  out.context = to_grid(context);
  out.spatial_attention = to_grid(spatial_attention);
  if (inference_dtype_ != at::kFloat) {
    for (at::Tensor* t : {&out.hidden, &out.context, &out.spatial_attention}) to_float(*t);
  }
  return out;
}

}  // namespace fslam::net::prior
