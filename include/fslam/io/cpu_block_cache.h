// A CPU allocator for LibTorch that keeps freed large blocks for reuse. The BA, correlation and network steps
// allocate the same hundreds of MB of tensors every iteration; glibc returns blocks above its mmap threshold (a
// dynamic one, at most 32 MiB) to the kernel on free, so every step faults the same pages in again, zero-filled
// (at 128 keyframes that was ~25–40 % of a fused BA step). Blocks of at least kCpuBlockCacheMinBytes that are freed
// are kept, up to a byte limit (oldest evicted first), and handed out again for an allocation of exactly their
// size. Smaller allocations go to c10's allocator untouched.
//
// Process-wide, like the thread count: installed by each CLI command from `runtime.cpu_cache_mb` (io/runtime.h),
// never from library code. Thread-safe. The price: up to the limit in resident memory (docs/benchmarks.md).
#pragma once

#include <cstddef>
#include <cstdint>

namespace fslam::io {

inline constexpr size_t kCpuBlockCacheMinBytes = size_t{1} << 20;

// Installs the cache with this limit (bytes held by freed blocks), or with 0 removes it and frees what it holds
// (c10's allocator serves new allocations again; blocks it handed out are still freed correctly). Callable again
// to change the limit.
void configure_cpu_block_cache(int64_t max_cached_bytes);

struct CpuBlockCacheStats {
  int64_t hits = 0;          // allocations served from a kept block
  int64_t misses = 0;        // cacheable allocations that found no block of their size
  int64_t cached_bytes = 0;  // bytes of freed blocks held now
  int64_t cached_blocks = 0;
};
CpuBlockCacheStats cpu_block_cache_stats();

}  // namespace fslam::io
