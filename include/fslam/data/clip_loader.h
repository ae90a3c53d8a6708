// Multi-threaded prefetching loader of training clips: worker threads fill a bounded reorder buffer; clips come out
// in a fixed order that depends only on (seed, rank, clip index), never on the number of workers or on timing.
// Clip k is drawn with an RNG seeded from (seed, rank, k), so a run resumes exactly from position().
#pragma once

#include <condition_variable>
#include <cstdint>
#include <exception>
#include <map>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "fslam/data/tartanair_dataset.h"

namespace fslam::data {

struct LoaderOptions {
  int64_t workers = 2;     // worker threads (≥ 1)
  int64_t queue_size = 8;  // clips prepared ahead of the consumer at most (≥ 1)
  uint64_t seed = 0;
  int64_t rank = 0;         // data-parallel rank: ranks draw different clips
  int64_t start_index = 0;  // first clip index (resume)
  void check() const;
};

class ClipLoader {
 public:
  ClipLoader(std::shared_ptr<const TartanAirDataset> dataset, const ClipOptions& clip, const LoaderOptions& options);
  ~ClipLoader();  // stops and joins the workers
  ClipLoader(const ClipLoader&) = delete;
  ClipLoader& operator=(const ClipLoader&) = delete;

  // The clip at position(), then advances. Rethrows (as fslam::Error) an error a worker hit on this clip.
  Clip next();
  int64_t position() const;
  const SamplerStats& stats() const { return stats_; }

  // The RNG seed of clip `index` for (seed, rank).
  static uint64_t clip_seed(uint64_t seed, int64_t rank, int64_t index);

 private:
  void work();

  std::shared_ptr<const TartanAirDataset> dataset_;
  ClipOptions clip_options_;
  LoaderOptions options_;
  SamplerStats stats_;
  mutable std::mutex mutex_;
  std::condition_variable ready_cv_, space_cv_;
  std::map<int64_t, Clip> ready_;
  std::map<int64_t, std::exception_ptr> errors_;
  int64_t next_job_ = 0;
  int64_t position_ = 0;
  bool stop_ = false;
  std::vector<std::thread> workers_;
};

}  // namespace fslam::data
