#include "fslam/io/cpu_block_cache.h"

#include <ATen/ATen.h>
#include <c10/core/CPUAllocator.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <thread>
#include <vector>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include "fslam/util/check.h"

namespace fslam::io {
namespace {

constexpr int64_t kMiB = int64_t{1} << 20;
constexpr int64_t kMin = static_cast<int64_t>(kCpuBlockCacheMinBytes);  // 32 MiB

// Installs the cache for one test and removes it afterwards (the other io tests run on c10's allocator).
class CpuBlockCacheTest : public ::testing::Test {
 protected:
  void SetUp() override { configure_cpu_block_cache(4 * kMin); }
  void TearDown() override { configure_cpu_block_cache(0); }
};

TEST(CpuBlockSizeClass, RoundsUpToAQuarterOfTheOctave) {
  EXPECT_EQ(cpu_block_size_class(32 * kMiB), 32 * kMiB);
  EXPECT_EQ(cpu_block_size_class(32 * kMiB + 1), 40 * kMiB);
  EXPECT_EQ(cpu_block_size_class(47 * kMiB), 48 * kMiB);
  EXPECT_EQ(cpu_block_size_class(63 * kMiB + 5), 64 * kMiB);
  EXPECT_EQ(cpu_block_size_class(64 * kMiB + 1), 80 * kMiB);
  EXPECT_EQ(cpu_block_size_class(3), 3);
  for (size_t bytes : {size_t{33} << 20, (size_t{100} << 20) + 7, size_t{1} << 31}) {
    const size_t block = cpu_block_size_class(bytes);
    EXPECT_GE(block, bytes);
    EXPECT_LE(static_cast<double>(block), 1.25 * static_cast<double>(bytes));
  }
}

TEST_F(CpuBlockCacheTest, AFreedLargeBlockIsHandedOutAgainForASizeOfItsClass) {
  const int64_t floats = kMin / 4 + kMiB;  // 33 MiB: a 40 MiB block
  void* first = nullptr;
  {
    at::Tensor t = at::empty({floats}, at::kFloat);
    first = t.data_ptr();
    t.narrow(0, 0, kMiB).fill_(3.0f);
  }
  const CpuBlockCacheStats before = cpu_block_cache_stats();
  EXPECT_EQ(before.cached_bytes, 40 * kMiB);
  at::Tensor again = at::empty({floats + kMiB}, at::kFloat);  // 37 MiB: the same class
  EXPECT_EQ(again.data_ptr(), first);
  EXPECT_EQ(cpu_block_cache_stats().hits, before.hits + 1);
  EXPECT_EQ(cpu_block_cache_stats().cached_bytes, 0);
  // Another class misses; the tensor is usable like any other.
  at::Tensor other = at::ones({floats + 3 * kMiB}, at::kFloat);  // 45 MiB: a 48 MiB block
  EXPECT_NE(other.data_ptr(), first);
  EXPECT_EQ(other.sum().item<float>(), static_cast<float>(floats + 3 * kMiB));
}

TEST_F(CpuBlockCacheTest, SmallBlocksAreNotKeptAndTheLimitEvictsTheOldest) {
  { at::Tensor small = at::empty({kMin - 1}, at::kByte); }
  EXPECT_EQ(cpu_block_cache_stats().cached_blocks, 0);
  {
    std::vector<at::Tensor> blocks;
    for (int k = 0; k < 3; ++k) blocks.push_back(at::empty({3 * kMin / 2}, at::kByte));  // 48 MiB each
  }  // freed in order: the first is the oldest kept, evicted when the third exceeds 128 MiB
  const CpuBlockCacheStats stats = cpu_block_cache_stats();
  EXPECT_EQ(stats.cached_blocks, 2);
  EXPECT_EQ(stats.cached_bytes, 3 * kMin);
  configure_cpu_block_cache(kMin);  // a lower limit frees what no longer fits
  EXPECT_EQ(cpu_block_cache_stats().cached_bytes, 0);
  EXPECT_THROW(configure_cpu_block_cache(-1), Error);
}

#if defined(__GLIBC__) && !defined(__SANITIZE_ADDRESS__)
// Below the cache's blocks glibc's heap keeps freed memory: a 24 MiB block comes from the heap (glibc's default
// would map it: its threshold starts at 128 KiB) and stays there, free, once released.
TEST_F(CpuBlockCacheTest, GlibcKeepsFreedBlocksBelowTheCachesInItsHeap) {
  const size_t bytes = 24 * kMiB;
  const size_t mapped_before = mallinfo2().hblkhd;
  void* block = std::malloc(bytes);
  ASSERT_NE(block, nullptr);
  std::memset(block, 1, bytes);
  EXPECT_EQ(mallinfo2().hblkhd, mapped_before);  // not a mapping of its own
  std::free(block);
  EXPECT_GE(mallinfo2().fordblks, bytes);  // kept as free memory of the heap, not returned
  configure_cpu_block_cache(0);            // off: glibc returns free memory again
  EXPECT_LT(mallinfo2().fordblks, bytes);
}
#endif

// LibTorch's raw_allocate / raw_deallocate (oneDNN's convolutions use them) go through the same blocks.
TEST_F(CpuBlockCacheTest, RawAllocationsAreSupported) {
  c10::Allocator* allocator = c10::GetCPUAllocator();
  ASSERT_NE(allocator->raw_deleter(), nullptr);
  void* large = allocator->raw_allocate(kMin);
  void* small = allocator->raw_allocate(100);
  allocator->raw_deallocate(small);
  allocator->raw_deallocate(large);
  EXPECT_EQ(cpu_block_cache_stats().cached_bytes, kMin);
  EXPECT_EQ(allocator->raw_allocate(kMin), large);
  allocator->raw_deallocate(large);
  // A convolution on the CPU (the path that found the need).
  const at::Tensor image = at::randn({1, 8, 256, 256}), weight = at::randn({16, 8, 3, 3});
  EXPECT_TRUE(at::isfinite(at::conv2d(image, weight)).all().item<bool>());
}

TEST_F(CpuBlockCacheTest, ConcurrentAllocationsStayCorrect) {
  std::vector<std::thread> threads;
  std::vector<double> sums(4, 0.0);
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([t, &sums] {
      for (int k = 0; k < 20; ++k) {
        at::Tensor a = at::full({kMin / 8 + t}, static_cast<double>(t + 1), at::kDouble);
        sums[t] += a.sum().item<double>() / static_cast<double>(a.numel());
      }
    });
  }
  for (std::thread& thread : threads) thread.join();
  for (int t = 0; t < 4; ++t) EXPECT_DOUBLE_EQ(sums[t], 20.0 * (t + 1));
  EXPECT_GT(cpu_block_cache_stats().hits, 0);
}

}  // namespace
}  // namespace fslam::io
