#include "edgenext.h"

#include <cmath>

namespace fslam::net::prior::detail {
namespace {

constexpr int64_t kDepths[4] = {3, 3, 9, 3};
constexpr int64_t kGlobalBlocks[4] = {0, 1, 1, 1};
constexpr int64_t kKernels[4] = {3, 5, 7, 9};
constexpr int64_t kHeads = 8;
constexpr int64_t kScales[4] = {2, 2, 3, 4};
constexpr bool kPosEmb[4] = {false, true, false, false};
constexpr int64_t kExpand = 4;

// F.normalize(x, dim=-1): x / max(‖x‖₂, 1e-12).
at::Tensor l2_normalize(const at::Tensor& x) {
  return x / at::clamp_min(at::linalg_vector_norm(x, 2, {-1}, /*keepdim=*/true), 1e-12);
}

}  // namespace

EdgeConvBlock::EdgeConvBlock(int64_t dim, int64_t kernel) {
  gamma = register_parameter("gamma", at::ones({dim}));
  conv_dw = register_module("conv_dw", std::make_shared<Conv2d>(dim, dim, kernel, 1, kernel / 2, true, dim));
  norm = register_module("norm", std::make_shared<LayerNorm>(dim));
  auto mlp = register_module("mlp", std::make_shared<Container>());
  fc1 = mlp->add("fc1", std::make_shared<Linear>(dim, kExpand * dim));
  fc2 = mlp->add("fc2", std::make_shared<Linear>(kExpand * dim, dim));
}

at::Tensor EdgeConvBlock::forward(const at::Tensor& x) const {
  at::Tensor y = conv_dw->forward(x).permute({0, 2, 3, 1});
  y = gamma * fc2->forward(at::gelu(fc1->forward(norm->forward(y))));
  return x + y.permute({0, 3, 1, 2});
}

PositionalEncodingFourier::PositionalEncodingFourier(int64_t dim) {
  token_projection = register_module("token_projection", std::make_shared<Conv2d>(2 * kHidden, dim, 1));
}

at::Tensor PositionalEncodingFourier::forward(int64_t B, int64_t H, int64_t W) const {
  const auto opts = token_projection->weight.options();
  const double scale = 2.0 * M_PI, eps = 1e-6;
  at::Tensor y_embed = at::arange(1, H + 1, opts).view({1, H, 1}).expand({B, H, W});
  at::Tensor x_embed = at::arange(1, W + 1, opts).view({1, 1, W}).expand({B, H, W});
  y_embed = y_embed / (static_cast<double>(H) + eps) * scale;
  x_embed = x_embed / (static_cast<double>(W) + eps) * scale;
  at::Tensor dim_t = at::arange(kHidden, opts);
  dim_t = at::pow(10000.0, 2 * at::floor(dim_t / 2) / static_cast<double>(kHidden));
  auto encode = [&](const at::Tensor& e) {
    at::Tensor p = e.unsqueeze(-1) / dim_t;  // [B, H, W, 32]
    using at::indexing::None;
    using at::indexing::Slice;
    at::Tensor s = p.index({"...", Slice(0, None, 2)}).sin();
    at::Tensor c = p.index({"...", Slice(1, None, 2)}).cos();
    return at::stack({s, c}, 4).flatten(3);  // interleaved sin/cos
  };
  at::Tensor pos = at::cat({encode(y_embed), encode(x_embed)}, 3).permute({0, 3, 1, 2});
  return token_projection->forward(pos.contiguous());
}

SplitTransposeBlock::SplitTransposeBlock(int64_t dim, int64_t scales, int64_t heads_, bool pos_emb) : heads(heads_) {
  const auto width = static_cast<int64_t>(std::ceil(static_cast<double>(dim) / scales));
  const int64_t n_convs = std::max<int64_t>(1, scales - 1);
  gamma_xca = register_parameter("gamma_xca", at::ones({dim}));
  gamma = register_parameter("gamma", at::ones({dim}));
  auto list = register_module("convs", std::make_shared<Container>());
  for (int64_t i = 0; i < n_convs; ++i) {
    convs.push_back(list->add(std::to_string(i), std::make_shared<Conv2d>(width, width, 3, 1, 1, true, width)));
  }
  if (pos_emb) pos_embd = register_module("pos_embd", std::make_shared<PositionalEncodingFourier>(dim));
  norm_xca = register_module("norm_xca", std::make_shared<LayerNorm>(dim));
  auto xca = register_module("xca", std::make_shared<Container>());
  temperature = xca->register_parameter("temperature", at::ones({heads, 1, 1}));
  qkv = xca->add("qkv", std::make_shared<Linear>(dim, 3 * dim));
  proj = xca->add("proj", std::make_shared<Linear>(dim, dim));
  norm = register_module("norm", std::make_shared<LayerNorm>(dim));
  auto mlp = register_module("mlp", std::make_shared<Container>());
  fc1 = mlp->add("fc1", std::make_shared<Linear>(dim, kExpand * dim));
  fc2 = mlp->add("fc2", std::make_shared<Linear>(kExpand * dim, dim));
}

at::Tensor SplitTransposeBlock::forward(const at::Tensor& input) const {
  // Multi-scale depthwise convolutions on channel chunks (torch.chunk sizes), the last chunk passed through.
  auto chunks = input.chunk(static_cast<int64_t>(convs.size()) + 1, 1);
  std::vector<at::Tensor> outs;
  at::Tensor sp = chunks[0];
  for (size_t i = 0; i < convs.size(); ++i) {
    if (i > 0) sp = sp + chunks[i];
    sp = convs[i]->forward(sp);
    outs.push_back(sp);
  }
  outs.push_back(chunks.back());
  at::Tensor x = at::cat(outs, 1);

  const int64_t B = x.size(0), C = x.size(1), H = x.size(2), W = x.size(3), N = H * W;
  x = x.reshape({B, C, N}).permute({0, 2, 1});  // [B, N, C]
  if (pos_embd) x = x + pos_embd->forward(B, H, W).reshape({B, -1, N}).permute({0, 2, 1});

  // Cross-covariance attention: a C/h × C/h attention map per head over L2-normalised token sequences.
  at::Tensor t = qkv->forward(norm_xca->forward(x)).reshape({B, N, 3, heads, -1}).permute({2, 0, 3, 4, 1});
  at::Tensor q = l2_normalize(t[0]), k = l2_normalize(t[1]), v = t[2];  // [B, heads, C/h, N]
  at::Tensor attn = at::softmax(at::matmul(q, k.transpose(-2, -1)) * temperature, -1);
  at::Tensor a = at::matmul(attn, v).permute({0, 3, 1, 2}).reshape({B, N, C});
  x = x + gamma_xca * proj->forward(a);

  x = x.reshape({B, H, W, C});
  x = gamma * fc2->forward(at::gelu(fc1->forward(norm->forward(x))));
  return input + x.permute({0, 3, 1, 2});
}

EdgeNextStage::EdgeNextStage(int i) {
  const int64_t dim = kEdgeNextDims[i];
  if (i > 0) {
    auto down = register_module("downsample", std::make_shared<Container>());
    down_norm = down->add("0", std::make_shared<LayerNorm2d>(kEdgeNextDims[i - 1]));
    down_conv = down->add("1", std::make_shared<Conv2d>(kEdgeNextDims[i - 1], dim, 2, 2, 0));
  }
  auto blocks = register_module("blocks", std::make_shared<Container>());
  for (int64_t j = 0; j < kDepths[i]; ++j) {
    if (j < kDepths[i] - kGlobalBlocks[i]) {
      conv_blocks.push_back(blocks->add(std::to_string(j), std::make_shared<EdgeConvBlock>(dim, kKernels[i])));
    } else {
      global_block =
          blocks->add(std::to_string(j), std::make_shared<SplitTransposeBlock>(dim, kScales[i], kHeads, kPosEmb[i]));
    }
  }
}

at::Tensor EdgeNextStage::forward(const at::Tensor& input) const {
  at::Tensor x = input;
  if (down_conv) x = down_conv->forward(down_norm->forward(x));
  for (const auto& b : conv_blocks) x = b->forward(x);
  if (global_block) x = global_block->forward(x);
  return x;
}

}  // namespace fslam::net::prior::detail
