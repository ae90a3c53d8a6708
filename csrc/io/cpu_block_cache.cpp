#include "fslam/io/cpu_block_cache.h"

#include <c10/core/Allocator.h>
#include <c10/core/CPUAllocator.h>
#include <c10/core/impl/alloc_cpu.h>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include <algorithm>
#include <iterator>
#include <limits>
#include <list>
#include <mutex>
#include <unordered_map>

#include "fslam/util/check.h"

namespace fslam::io {
namespace {

// Above c10's default allocator (0) and below the corr benchmark's counting wrapper (100), which wraps whatever is
// installed.
constexpr uint8_t kPriority = 50;
constexpr int kGlibcDefaultTrimThreshold = 128 * 1024;  // M_TRIM_THRESHOLD's default (mallopt(3))

// Every allocation comes from c10::alloc_cpu with the data pointer as its context and one deleter (`release`), so
// that LibTorch's raw_allocate / raw_deallocate (used by oneDNN's convolutions) work too. The sizes of live
// cacheable blocks are looked up by pointer.
class CpuBlockCache final : public c10::Allocator {
 public:
  explicit CpuBlockCache(c10::Allocator* base) : base_(base) {}

  c10::DataPtr allocate(size_t bytes) override {
    void* data = nullptr;
    if (bytes >= kCpuBlockCacheMinBytes) {
      const size_t block_bytes = cpu_block_size_class(bytes);
      std::lock_guard<std::mutex> lock(mutex_);
      data = take(block_bytes);
      if (data == nullptr) data = c10::alloc_cpu(block_bytes);
      live_[data] = block_bytes;
    } else {
      data = c10::alloc_cpu(bytes);
    }
    return c10::DataPtr(data, data, &release, c10::Device(c10::kCPU));
  }
  c10::DeleterFnPtr raw_deleter() const override { return &release; }
  void copy_data(void* dest, const void* src, std::size_t count) const override { default_copy_data(dest, src, count); }

  void set_limit(int64_t bytes) {
    std::lock_guard<std::mutex> lock(mutex_);
    limit_ = bytes;
    evict_to_limit();
  }
  c10::Allocator* base() const { return base_; }
  CpuBlockCacheStats stats() {
    std::lock_guard<std::mutex> lock(mutex_);
    return {hits_, misses_, cached_bytes_, static_cast<int64_t>(free_.size())};
  }

 private:
  struct Block {
    void* data;
    size_t bytes;
  };

  static void release(void* data);

  // Keeps a freed block of this allocator's, or frees memory it does not know (allocated before it was installed).
  void give_back(void* data) {
    if (data == nullptr) return;
    std::lock_guard<std::mutex> lock(mutex_);
    const auto it = live_.find(data);
    if (it == live_.end()) {
      c10::free_cpu(data);
      return;
    }
    free_.push_back({data, it->second});
    cached_bytes_ += static_cast<int64_t>(it->second);
    live_.erase(it);
    evict_to_limit();
  }

  // The most recently kept block of `bytes` (a size class), or null. Called with the mutex held.
  void* take(size_t bytes) {
    for (auto it = free_.rbegin(); it != free_.rend(); ++it) {
      if (it->bytes == bytes) {
        void* data = it->data;
        cached_bytes_ -= static_cast<int64_t>(bytes);
        free_.erase(std::next(it).base());
        ++hits_;
        return data;
      }
    }
    ++misses_;
    return nullptr;
  }

  // Frees the oldest kept blocks until the limit holds. Called with the mutex held.
  void evict_to_limit() {
    while (cached_bytes_ > limit_ && !free_.empty()) {
      c10::free_cpu(free_.front().data);
      cached_bytes_ -= static_cast<int64_t>(free_.front().bytes);
      free_.pop_front();
    }
  }

  c10::Allocator* base_;
  std::mutex mutex_;
  std::list<Block> free_;                   // oldest first
  std::unordered_map<void*, size_t> live_;  // cacheable blocks handed out
  int64_t limit_ = 0, cached_bytes_ = 0, hits_ = 0, misses_ = 0;
};

// Never destroyed: tensors allocated through it may outlive every scope.
CpuBlockCache& cache() {
  static auto* instance = new CpuBlockCache(c10::GetCPUAllocator());
  return *instance;
}

void CpuBlockCache::release(void* data) {
  cache().give_back(data);
}

// glibc's heap below kCpuBlockCacheMinBytes: every block from its free lists (a fixed mmap threshold at glibc's
// largest dynamic one) and up to `keep_bytes` of free memory at the top of the heap kept. Without a limit the
// trim threshold goes back to glibc's default (the mmap threshold stays fixed: glibc cannot return to its dynamic
// one, and the fixed one only keeps more blocks in the heap).
void configure_glibc_heap(int64_t keep_bytes) {
#if defined(__GLIBC__)
  static bool tuned = false;
  if (keep_bytes > 0) {
    mallopt(M_MMAP_THRESHOLD, static_cast<int>(kCpuBlockCacheMinBytes));
    mallopt(M_TRIM_THRESHOLD, static_cast<int>(std::min<int64_t>(keep_bytes, std::numeric_limits<int>::max())));
    tuned = true;
  } else if (tuned) {
    mallopt(M_TRIM_THRESHOLD, kGlibcDefaultTrimThreshold);
    malloc_trim(0);
  }
#else
  (void)keep_bytes;
#endif
}

}  // namespace

size_t cpu_block_size_class(size_t bytes) {
  size_t octave = 1;
  while (octave <= bytes / 2) octave *= 2;
  const size_t quarter = std::max<size_t>(1, octave / 4);
  return (bytes + quarter - 1) / quarter * quarter;
}

void configure_cpu_block_cache(int64_t max_cached_bytes) {
  FSLAM_CHECK(max_cached_bytes >= 0, "runtime.cpu_cache_mb must be >= 0, got ", max_cached_bytes / (1 << 20));
  CpuBlockCache& c = cache();
  c.set_limit(max_cached_bytes);
  c10::SetCPUAllocator(max_cached_bytes > 0 ? static_cast<c10::Allocator*>(&c) : c.base(), kPriority);
  configure_glibc_heap(max_cached_bytes);
}

CpuBlockCacheStats cpu_block_cache_stats() {
  return cache().stats();
}

}  // namespace fslam::io
