// SIGINT (Ctrl-C) and SIGTERM as a stop request for a long command (a training run, a SLAM run): while a
// StopOnSignal lives, the two signals set a flag that the command polls, instead of killing the process; the
// previous handlers come back when it ends. One at a time.
#pragma once

#include <atomic>

namespace fslam::cli {

class StopOnSignal {
 public:
  StopOnSignal();
  ~StopOnSignal();
  StopOnSignal(const StopOnSignal&) = delete;
  StopOnSignal& operator=(const StopOnSignal&) = delete;

  bool requested() const;
  // The flag itself, for APIs that poll one (train::run_training).
  const std::atomic<bool>* flag() const;

 private:
  using Handler = void (*)(int);
  Handler previous_int_, previous_term_;
};

}  // namespace fslam::cli
