#include "dinov2.h"

#include <algorithm>
#include <cmath>

namespace fslam::net::prior::detail {

VitBlock::VitBlock(int64_t dim, int64_t heads_) : heads(heads_) {
  norm1 = register_module("norm1", std::make_shared<LayerNorm>(dim));
  auto attn = register_module("attn", std::make_shared<Container>());
  qkv = attn->add("qkv", std::make_shared<Linear>(dim, 3 * dim));
  proj = attn->add("proj", std::make_shared<Linear>(dim, dim));
  auto ls1 = register_module("ls1", std::make_shared<Container>());
  ls1_gamma = ls1->register_parameter("gamma", at::ones({dim}));
  norm2 = register_module("norm2", std::make_shared<LayerNorm>(dim));
  auto mlp = register_module("mlp", std::make_shared<Container>());
  fc1 = mlp->add("fc1", std::make_shared<Linear>(dim, 4 * dim));
  fc2 = mlp->add("fc2", std::make_shared<Linear>(4 * dim, dim));
  auto ls2 = register_module("ls2", std::make_shared<Container>());
  ls2_gamma = ls2->register_parameter("gamma", at::ones({dim}));
}

at::Tensor VitBlock::forward(const at::Tensor& x) const {
  const int64_t B = x.size(0), N = x.size(1), C = x.size(2);
  // [B, N, 3, heads, C/heads] → q, k, v [B, heads, N, C/heads]
  at::Tensor t = qkv->forward(norm1->forward(x)).reshape({B, N, 3, heads, C / heads}).permute({2, 0, 3, 1, 4});
  at::Tensor q = t[0], k = t[1], v = t[2];
  const double scale = 1.0 / std::sqrt(static_cast<double>(C / heads));
  at::Tensor attn = at::softmax(at::matmul(q * scale, k.transpose(-2, -1)), -1);
  at::Tensor a = at::matmul(attn, v).transpose(1, 2).reshape({B, N, C});
  at::Tensor y = x + ls1_gamma * proj->forward(a);
  return y + ls2_gamma * fc2->forward(at::gelu(fc1->forward(norm2->forward(y))));
}

VisionTransformer::VisionTransformer() {
  cls_token = register_parameter("cls_token", at::zeros({1, 1, kDim}));
  pos_embed = register_parameter("pos_embed", at::zeros({1, kGrid * kGrid + 1, kDim}));
  mask_token = register_parameter("mask_token", at::zeros({1, kDim}));  // unused at inference
  auto patch_embed = register_module("patch_embed", std::make_shared<Container>());
  patch_proj = patch_embed->add("proj", std::make_shared<Conv2d>(3, kDim, kPatch, kPatch, 0));
  auto list = register_module("blocks", std::make_shared<Container>());
  for (int64_t i = 0; i < kDepth; ++i) {
    blocks.push_back(list->add(std::to_string(i), std::make_shared<VitBlock>(kDim, kHeads)));
  }
  norm = register_module("norm", std::make_shared<LayerNorm>(kDim));
}

at::Tensor VisionTransformer::interpolate_pos_encoding(int64_t patches_h, int64_t patches_w) const {
  if (patches_h == kGrid && patches_w == kGrid) return pos_embed;
  // DINOv2 interpolates in float32 (half-precision weights are cast up); float64 stays float64.
  at::Tensor pos = pos_embed.scalar_type() == at::kDouble ? pos_embed : pos_embed.to(at::kFloat);
  at::Tensor cls_pos = pos.slice(1, 0, 1);
  at::Tensor grid = pos.slice(1, 1).reshape({1, kGrid, kGrid, kDim}).permute({0, 3, 1, 2});
  // DINOv2's "historical kludge": scale factors with a +0.1 offset (not an output size). F.interpolate turns them
  // into an output size floor(37·s) and passes the same factors on to the kernel, which then samples at
  // (dst + 0.5) / s − 0.5.
  const double sh = (static_cast<double>(patches_h) + 0.1) / kGrid;
  const double sw = (static_cast<double>(patches_w) + 0.1) / kGrid;
  const auto out_h = static_cast<int64_t>(std::floor(kGrid * sh));
  const auto out_w = static_cast<int64_t>(std::floor(kGrid * sw));
  at::Tensor up = at::upsample_bicubic2d(grid, {out_h, out_w}, /*align_corners=*/false, sh, sw);
  TORCH_CHECK(out_h == patches_h && out_w == patches_w, "pos-embed interpolation gave ", out_h, "x", out_w);
  up = up.permute({0, 2, 3, 1}).reshape({1, patches_h * patches_w, kDim});
  return at::cat({cls_pos, up}, 1).to(pos_embed.dtype());
}

std::vector<std::pair<at::Tensor, at::Tensor>> VisionTransformer::intermediate_layers(
    const at::Tensor& image, const std::vector<int64_t>& layers, Taps* taps) const {
  const int64_t B = image.size(0);
  const int64_t ph = image.size(2) / kPatch, pw = image.size(3) / kPatch;
  at::Tensor x = patch_proj->forward(image).flatten(2).transpose(1, 2);  // [B, ph·pw, 384]
  tap(taps, "dino.patch_embed", x);
  x = at::cat({cls_token.expand({B, -1, -1}), x}, 1);
  at::Tensor pos = interpolate_pos_encoding(ph, pw);
  tap(taps, "dino.pos_embed_interp", pos);
  x = x + pos;
  tap(taps, "dino.tokens_in", x);
  std::vector<std::pair<at::Tensor, at::Tensor>> out;
  for (int64_t i = 0; i < kDepth; ++i) {
    x = blocks[i]->forward(x);
    if (std::find(layers.begin(), layers.end(), i) == layers.end()) continue;
    at::Tensor n = norm->forward(x);
    const std::string prefix = "dino.layer" + std::to_string(i);
    tap(taps, prefix + "_prenorm", x);
    tap(taps, prefix + "_tokens", n.slice(1, 1));
    tap(taps, prefix + "_cls", n.select(1, 0));
    out.emplace_back(n.slice(1, 1), n.select(1, 0));
  }
  return out;
}

ResidualConvUnit::ResidualConvUnit(int64_t features) {
  conv1 = register_module("conv1", std::make_shared<Conv2d>(features, features, 3, 1, 1));
  conv2 = register_module("conv2", std::make_shared<Conv2d>(features, features, 3, 1, 1));
}

at::Tensor ResidualConvUnit::forward(const at::Tensor& x) const {
  return conv2->forward(at::relu(conv1->forward(at::relu(x)))) + x;
}

FeatureFusionBlock::FeatureFusionBlock(int64_t features) {
  out_conv = register_module("out_conv", std::make_shared<Conv2d>(features, features, 1));
  unit1 = register_module("resConfUnit1", std::make_shared<ResidualConvUnit>(features));
  unit2 = register_module("resConfUnit2", std::make_shared<ResidualConvUnit>(features));
}

at::Tensor FeatureFusionBlock::forward(const at::Tensor& x0, const at::Tensor* x1, int64_t out_h, int64_t out_w) const {
  at::Tensor y = x0;
  if (x1 != nullptr) y = y + unit1->forward(*x1);
  y = unit2->forward(y);
  if (out_h <= 0) {
    out_h = 2 * y.size(2);
    out_w = 2 * y.size(3);
  }
  // align_corners = true: the scale factor of the scale-2 case plays no role in the sampling positions.
  y = resize_bilinear(y, out_h, out_w, /*align_corners=*/true);
  return out_conv->forward(y);
}

DptHead::DptHead() {
  const int64_t in = VisionTransformer::kDim, features = 64;
  const int64_t chans[4] = {48, 96, 192, 384};
  auto projects_list = register_module("projects", std::make_shared<Container>());
  for (int i = 0; i < 4; ++i) {
    projects.push_back(projects_list->add(std::to_string(i), std::make_shared<Conv2d>(in, chans[i], 1)));
  }
  auto resize = register_module("resize_layers", std::make_shared<Container>());
  resize0 = resize->add("0", std::make_shared<ConvTranspose2d>(chans[0], chans[0], 4, 4, 0, true));
  resize1 = resize->add("1", std::make_shared<ConvTranspose2d>(chans[1], chans[1], 2, 2, 0, true));
  resize3 = resize->add("3", std::make_shared<Conv2d>(chans[3], chans[3], 3, 2, 1));
  auto scratch = register_module("scratch", std::make_shared<Container>());
  for (int i = 0; i < 4; ++i) {
    layer_rn.push_back(scratch->add("layer" + std::to_string(i + 1) + "_rn",
                                    std::make_shared<Conv2d>(chans[i], features, 3, 1, 1, /*bias=*/false)));
  }
  for (int i = 0; i < 4; ++i) {
    refinenet.push_back(
        scratch->add("refinenet" + std::to_string(i + 1), std::make_shared<FeatureFusionBlock>(features)));
  }
  output_conv1 = scratch->add("output_conv1", std::make_shared<Conv2d>(features, features / 2, 3, 1, 1));
  auto tail = scratch->add("output_conv2", std::make_shared<Container>());
  tail->add("0", std::make_shared<Conv2d>(features / 2, 32, 3, 1, 1));
  tail->add("2", std::make_shared<Conv2d>(32, 1, 1));
}

at::Tensor DptHead::forward(const std::vector<std::pair<at::Tensor, at::Tensor>>& features, int64_t ph, int64_t pw,
                            Taps* taps) const {
  std::vector<at::Tensor> layers;
  for (int i = 0; i < 4; ++i) {
    const at::Tensor& tokens = features[i].first;  // [B, ph·pw, C]
    at::Tensor x = tokens.permute({0, 2, 1}).reshape({tokens.size(0), tokens.size(2), ph, pw});
    x = projects[i]->forward(x);
    tap(taps, "dpt.projects" + std::to_string(i), x);
    if (i == 0) x = resize0->forward(x);
    if (i == 1) x = resize1->forward(x);
    if (i == 3) x = resize3->forward(x);
    tap(taps, "dpt.resize_layers" + std::to_string(i), x);
    layers.push_back(layer_rn[i]->forward(x));
  }
  at::Tensor path4 = refinenet[3]->forward(layers[3], nullptr, layers[2].size(2), layers[2].size(3));
  at::Tensor path3 = refinenet[2]->forward(path4, &layers[2], layers[1].size(2), layers[1].size(3));
  at::Tensor path2 = refinenet[1]->forward(path3, &layers[1], layers[0].size(2), layers[0].size(3));
  at::Tensor path1 = refinenet[0]->forward(path2, &layers[0], 0, 0);
  tap(taps, "dpt.path_4", path4);
  tap(taps, "dpt.path_3", path3);
  tap(taps, "dpt.path_2", path2);
  tap(taps, "dpt.path_1", path1);
  at::Tensor out = output_conv1->forward(path1);
  tap(taps, "dpt.output_conv1", out);
  const int64_t patch = VisionTransformer::kPatch;
  return resize_bilinear(out, ph * patch, pw * patch, /*align_corners=*/true);
}

DepthAnythingFeature::DepthAnythingFeature() {
  auto da = register_module("depth_anything", std::make_shared<Container>());
  vit = da->add("pretrained", std::make_shared<VisionTransformer>());
  head = da->add("depth_head", std::make_shared<DptHead>());
}

at::Tensor DepthAnythingFeature::forward(const at::Tensor& image, Taps* taps) const {
  const int64_t patch = VisionTransformer::kPatch;
  const int64_t ph = image.size(2) / patch, pw = image.size(3) / patch;
  auto features = vit->intermediate_layers(image, {2, 5, 8, 11}, taps);
  return head->forward(features, ph, pw, taps);
}

}  // namespace fslam::net::prior::detail
