// The counted device→host reads: each helper counts one read whatever the tensor's size, returns the values as a
// plain read would, and counts per thread (a test or a run on another thread does not see them).
#include "fslam/device/host_read.h"

#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include <thread>

namespace fslam::device {
namespace {

TEST(HostReads, EachReadCountsOnceAndReturnsTheValues) {
  const int64_t before = host_reads();
  EXPECT_DOUBLE_EQ(read_double(at::tensor({2.5f})), 2.5);
  EXPECT_TRUE(read_bool(at::tensor({3.0}) > 2.0));
  const at::Tensor host = read_to_host(at::arange(6, at::kLong).view({2, 3}).t(), at::kDouble);
  EXPECT_EQ(host.scalar_type(), at::kDouble);
  EXPECT_TRUE(host.is_contiguous());
  EXPECT_TRUE(at::equal(host, at::arange(6, at::kDouble).view({2, 3}).t()));
  EXPECT_EQ(host_reads() - before, 3);
}

TEST(HostReads, AreCountedPerThread) {
  const int64_t before = host_reads();
  int64_t other_thread = -1;
  std::thread reader([&other_thread] {
    const int64_t start = host_reads();
    read_double(at::tensor({1.0}));
    read_double(at::tensor({1.0}));
    other_thread = host_reads() - start;
  });
  reader.join();
  EXPECT_EQ(other_thread, 2);
  EXPECT_EQ(host_reads() - before, 0);
}

}  // namespace
}  // namespace fslam::device
