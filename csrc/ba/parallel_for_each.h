// The CPU loops' schedule over edges, frames, blocks and pairs: every intra-op thread takes the next item when it is
// done with its last. With a classical flow most pixel-edges carry no weighted row and the weighted ones cluster on a
// few edges, so the items' work differs several-fold; ATen's static split into equal ranges left one thread waiting
// for the other for 18 % of the linearisation's and the per-edge sums' time on fslam synth seed 43 (docs/bi_ba.md,
// "fused"). Each item is processed whole by one thread, so the results do not depend on the schedule or the thread
// count.
#pragma once

#include <ATen/Parallel.h>

#include <atomic>
#include <cstdint>

namespace fslam::ba {

// f(k) for every k in [0, n) on ATen's intra-op threads.
template <typename F>
void parallel_for_each(int64_t n, const F& f) {
  std::atomic<int64_t> next{0};
  at::parallel_for(0, at::get_num_threads(), 1, [&](int64_t, int64_t) {
    for (int64_t k = next.fetch_add(1, std::memory_order_relaxed); k < n;
         k = next.fetch_add(1, std::memory_order_relaxed)) {
      f(k);
    }
  });
}

}  // namespace fslam::ba
