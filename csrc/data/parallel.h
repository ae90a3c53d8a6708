// Private: a simple parallel loop on std::threads (chunks from an atomic counter, then join). Unlike OpenMP-backed
// at::parallel_for it has no spinning barrier, which matters on oversubscribed machines (it was 40× slower on a
// 2-core machine under load in the frame-graph build).
#pragma once

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace fslam::data {

// Calls fn(begin, end) over [0, n) in chunks of `grain`, on up to hardware_concurrency threads (the caller included).
// The first exception thrown by fn is rethrown after all threads joined.
template <typename Fn>
void parallel_chunks(int64_t n, int64_t grain, const Fn& fn) {
  if (n <= 0) return;
  grain = std::max<int64_t>(grain, 1);
  const int64_t chunks = (n + grain - 1) / grain;
  const int64_t threads = std::min<int64_t>(chunks, std::max(1u, std::thread::hardware_concurrency()));
  std::atomic<int64_t> next{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto run = [&] {
    while (true) {
      const int64_t chunk = next.fetch_add(1);
      if (chunk >= chunks) return;
      try {
        fn(chunk * grain, std::min(n, (chunk + 1) * grain));
      } catch (...) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
        next.store(chunks);
      }
    }
  };
  std::vector<std::thread> pool;
  for (int64_t t = 1; t < threads; ++t) pool.emplace_back(run);
  run();
  for (std::thread& t : pool) t.join();
  if (error) std::rethrow_exception(error);
}

}  // namespace fslam::data
