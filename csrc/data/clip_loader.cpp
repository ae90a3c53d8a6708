#include "fslam/data/clip_loader.h"

#include <random>

#include "fslam/data/options_table.h"
#include "fslam/util/check.h"

namespace fslam::data {

const util::OptionTable<LoaderOptions>& loader_options_table() {
  static const util::OptionTable<LoaderOptions> table = [] {
    using util::at_least;
    util::OptionTable<LoaderOptions> t;
    t.add("workers", &LoaderOptions::workers, "clip loader threads", at_least<int64_t>(1))
        .add("queue_size", &LoaderOptions::queue_size, "clips prepared ahead", at_least<int64_t>(1))
        .add("rank", &LoaderOptions::rank, "data-parallel rank (ranks draw different clips)", at_least<int64_t>(0))
        .add("start_index", &LoaderOptions::start_index, "first clip index (resume)", at_least<int64_t>(0));
    return t;
  }();
  return table;
}

void LoaderOptions::check() const {
  loader_options_table().check(*this, "loader");
}

namespace {
uint64_t splitmix(uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}
}  // namespace

uint64_t ClipLoader::clip_seed(uint64_t seed, int64_t rank, int64_t index) {
  return splitmix(splitmix(splitmix(seed) ^ static_cast<uint64_t>(rank)) ^ static_cast<uint64_t>(index));
}

ClipLoader::ClipLoader(std::shared_ptr<const TartanAirDataset> dataset, const ClipOptions& clip,
                       const LoaderOptions& options)
    : dataset_(std::move(dataset)), clip_options_(clip), options_(options) {
  FSLAM_CHECK(dataset_ != nullptr, "loader: no dataset");
  options.check();
  clip.check();
  next_job_ = position_ = options.start_index;
  for (int64_t w = 0; w < options.workers; ++w) workers_.emplace_back([this] { work(); });
}

ClipLoader::~ClipLoader() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  space_cv_.notify_all();
  ready_cv_.notify_all();
  for (std::thread& t : workers_) t.join();
}

int64_t ClipLoader::position() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return position_;
}

void ClipLoader::work() {
  while (true) {
    int64_t index = 0;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      space_cv_.wait(lock, [&] { return stop_ || next_job_ < position_ + options_.queue_size; });
      if (stop_) return;
      index = next_job_++;
    }
    Clip clip;
    std::exception_ptr error;
    try {
      std::mt19937_64 rng(clip_seed(options_.seed, options_.rank, index));
      clip = sample_clip(*dataset_, clip_options_, rng, stats_);
    } catch (...) {
      error = std::current_exception();
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (error) {
        errors_[index] = error;
      } else {
        ready_[index] = std::move(clip);
      }
    }
    ready_cv_.notify_all();
  }
}

Clip ClipLoader::next() {
  std::unique_lock<std::mutex> lock(mutex_);
  ready_cv_.wait(lock, [&] { return ready_.count(position_) || errors_.count(position_); });
  if (errors_.count(position_)) {
    const std::exception_ptr error = errors_[position_];
    errors_.erase(position_);
    ++position_;
    lock.unlock();
    space_cv_.notify_all();
    std::rethrow_exception(error);
  }
  Clip clip = std::move(ready_[position_]);
  ready_.erase(position_);
  ++position_;
  lock.unlock();
  space_cv_.notify_all();
  return clip;
}

}  // namespace fslam::data
