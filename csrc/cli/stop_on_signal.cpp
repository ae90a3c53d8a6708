#include "stop_on_signal.h"

#include <csignal>

namespace fslam::cli {
namespace {

std::atomic<bool> g_stop_requested{false};
extern "C" void fslam_request_stop(int) {
  g_stop_requested = true;
}

}  // namespace

StopOnSignal::StopOnSignal() {
  g_stop_requested = false;
  previous_int_ = std::signal(SIGINT, fslam_request_stop);
  previous_term_ = std::signal(SIGTERM, fslam_request_stop);
}

StopOnSignal::~StopOnSignal() {
  std::signal(SIGINT, previous_int_);
  std::signal(SIGTERM, previous_term_);
}

bool StopOnSignal::requested() const {
  return g_stop_requested;
}

const std::atomic<bool>* StopOnSignal::flag() const {
  return &g_stop_requested;
}

}  // namespace fslam::cli
