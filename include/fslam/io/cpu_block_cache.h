// CPU memory reuse for LibTorch's tensors. The BA, correlation and network steps allocate the same hundreds of MB of
// tensors every iteration; glibc returns blocks above its mmap threshold (a dynamic one, at most 32 MiB) and free
// memory at the top of its heap to the kernel, so every step faults the same pages in again, zero-filled (at 128
// keyframes that was ~25–40 % of a fused BA step; a classical-flow SLAM run at 240×320 took 1.3 M page faults).
// Two parts, one limit:
// - blocks of at least kCpuBlockCacheMinBytes (glibc's largest mmap threshold) come from a cache of freed blocks,
//   by size class (cpu_block_size_class), most recently freed first, up to the limit (oldest evicted first);
// - smaller ones come from glibc's heap, told to serve all of them from its free lists and to keep up to the limit
//   of free memory instead of returning it (mallopt M_MMAP_THRESHOLD, M_TRIM_THRESHOLD; glibc only).
//
// Process-wide, like the thread count: installed by each CLI command from `runtime.cpu_cache_mb` (io/runtime.h),
// never from library code. Thread-safe. The price: up to the limit in resident memory, twice (docs/benchmarks.md).
#pragma once

#include <cstddef>
#include <cstdint>

namespace fslam::io {

inline constexpr size_t kCpuBlockCacheMinBytes = size_t{32} << 20;

// The bytes of the block that serves a request: rounded up to a quarter of the request's octave ([2^k, 2^(k+1))), so
// that tensors whose sizes change by a few edges or keyframes from one BA call to the next share blocks (at most
// 25 % more memory, 12 % on average).
size_t cpu_block_size_class(size_t bytes);

// Installs the cache and tunes glibc's heap with this limit (bytes of freed memory kept, each), or with 0 removes the
// cache, frees what it holds and lets glibc return free memory again (c10's allocator serves new allocations; blocks
// the cache handed out are still freed correctly). Callable again to change the limit.
void configure_cpu_block_cache(int64_t max_cached_bytes);

struct CpuBlockCacheStats {
  int64_t hits = 0;          // allocations served from a kept block
  int64_t misses = 0;        // cacheable allocations that found no block of their size
  int64_t cached_bytes = 0;  // bytes of freed blocks held now
  int64_t cached_blocks = 0;
};
CpuBlockCacheStats cpu_block_cache_stats();

}  // namespace fslam::io
