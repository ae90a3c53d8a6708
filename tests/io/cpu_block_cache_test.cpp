#include "fslam/io/cpu_block_cache.h"

#include <ATen/ATen.h>
#include <c10/core/CPUAllocator.h>
#include <gtest/gtest.h>

#include <thread>
#include <vector>

#include "fslam/util/check.h"

namespace fslam::io {
namespace {

constexpr int64_t kMiB = int64_t{1} << 20;

// Installs the cache for one test and removes it afterwards (the other io tests run on c10's allocator).
class CpuBlockCacheTest : public ::testing::Test {
 protected:
  void SetUp() override { configure_cpu_block_cache(4 * kMiB); }
  void TearDown() override { configure_cpu_block_cache(0); }
};

TEST_F(CpuBlockCacheTest, AFreedLargeBlockIsHandedOutAgainForTheSameSize) {
  const int64_t floats = kMiB / 4 * 2;  // 2 MiB
  void* first = nullptr;
  {
    at::Tensor t = at::empty({floats}, at::kFloat);
    first = t.data_ptr();
    t.fill_(3.0f);
  }
  const CpuBlockCacheStats before = cpu_block_cache_stats();
  EXPECT_EQ(before.cached_bytes, 2 * kMiB);
  at::Tensor again = at::empty({floats}, at::kFloat);
  EXPECT_EQ(again.data_ptr(), first);
  EXPECT_EQ(cpu_block_cache_stats().hits, before.hits + 1);
  EXPECT_EQ(cpu_block_cache_stats().cached_bytes, 0);
  // Another size misses; the tensor is usable like any other.
  at::Tensor other = at::ones({floats + 1}, at::kFloat);
  EXPECT_NE(other.data_ptr(), first);
  EXPECT_EQ(other.sum().item<float>(), static_cast<float>(floats + 1));
}

TEST_F(CpuBlockCacheTest, SmallBlocksAreNotKeptAndTheLimitEvictsTheOldest) {
  { at::Tensor small = at::empty({1000}, at::kFloat); }
  EXPECT_EQ(cpu_block_cache_stats().cached_blocks, 0);
  {
    std::vector<at::Tensor> blocks;
    for (int k = 0; k < 3; ++k) blocks.push_back(at::empty({3 * kMiB / 2}, at::kByte));  // 1.5 MiB each
  }  // freed in order: the first is the oldest kept, evicted when the third exceeds 4 MiB
  const CpuBlockCacheStats stats = cpu_block_cache_stats();
  EXPECT_EQ(stats.cached_blocks, 2);
  EXPECT_EQ(stats.cached_bytes, 3 * kMiB);
  configure_cpu_block_cache(kMiB);  // a lower limit frees what no longer fits
  EXPECT_EQ(cpu_block_cache_stats().cached_bytes, 0);
  EXPECT_THROW(configure_cpu_block_cache(-1), Error);
}

// LibTorch's raw_allocate / raw_deallocate (oneDNN's convolutions use them) go through the same blocks.
TEST_F(CpuBlockCacheTest, RawAllocationsAreSupported) {
  c10::Allocator* allocator = c10::GetCPUAllocator();
  ASSERT_NE(allocator->raw_deleter(), nullptr);
  void* large = allocator->raw_allocate(2 * kMiB);
  void* small = allocator->raw_allocate(100);
  allocator->raw_deallocate(small);
  allocator->raw_deallocate(large);
  EXPECT_EQ(cpu_block_cache_stats().cached_bytes, 2 * kMiB);
  EXPECT_EQ(allocator->raw_allocate(2 * kMiB), large);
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
      for (int k = 0; k < 50; ++k) {
        at::Tensor a = at::full({kMiB / 8 + t}, static_cast<double>(t + 1), at::kDouble);
        sums[t] += a.sum().item<double>() / static_cast<double>(a.numel());
      }
    });
  }
  for (std::thread& thread : threads) thread.join();
  for (int t = 0; t < 4; ++t) EXPECT_DOUBLE_EQ(sums[t], 50.0 * (t + 1));
  EXPECT_GT(cpu_block_cache_stats().hits, 0);
}

}  // namespace
}  // namespace fslam::io
