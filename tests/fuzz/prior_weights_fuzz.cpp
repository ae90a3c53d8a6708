// Fuzz target: the prior branch's weight file (net/prior/prior_weights.h read_prior_weights): a torch.save archive
// read by LibTorch's pickle loader, then checked entry by entry. Every tensor it returns must lie inside its
// storage: load_prior_weights copies from it, and LibTorch's kernels are not instrumented, so an out-of-bounds view
// would go unseen by ASan.
#include <ATen/ATen.h>

#include "fslam/net/prior/prior_weights.h"
#include "fuzz_support.h"

namespace {

bool within_storage(const at::Tensor& tensor) {
  if (tensor.numel() == 0) return true;
  int64_t last = tensor.storage_offset();
  for (int64_t d = 0; d < tensor.dim(); ++d) {
    if (tensor.stride(d) < 0) return false;
    int64_t step = 0;
    if (__builtin_mul_overflow(tensor.size(d) - 1, tensor.stride(d), &step)) return false;
    if (__builtin_add_overflow(last, step, &last)) return false;
  }
  int64_t end = 0;
  if (__builtin_mul_overflow(last + 1, static_cast<int64_t>(tensor.element_size()), &end)) return false;
  return end <= static_cast<int64_t>(tensor.storage().nbytes());
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::filesystem::path path = fslam::fuzz::scratch_dir() / "prior.pt";
  fslam::fuzz::write_file(path, {reinterpret_cast<const char*>(data), size});
  fslam::fuzz::expect_clean([&] {
    for (const auto& [name, tensor] : fslam::net::prior::read_prior_weights(path)) {
      if (!within_storage(tensor)) fslam::fuzz::fail("nothing: it returned a tensor beyond its storage", name.c_str());
    }
  });
  return 0;
}
