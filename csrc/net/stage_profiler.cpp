#include "fslam/net/stage_profiler.h"

#include <ATen/record_function.h>

#include <chrono>
#include <cstring>
#include <memory>
#include <vector>

#include "fslam/net/benchmark_support.h"
#include "fslam/util/check.h"

namespace fslam::net {
namespace {

constexpr const char kPrefix[] = "fslam::";
using Clock = std::chrono::steady_clock;

// The observing thread's state: RecordFunction callbacks are plain function pointers.
struct Observation {
  c10::Device device{c10::kCPU};
  std::map<std::string, double> exclusive_ms;
  std::map<std::string, int64_t> calls;
  std::vector<double> child_ms;  // per open fslam scope: time spent in its nested fslam scopes
  bool active = false;
};
thread_local Observation observation;

struct ScopeStart : at::ObserverContext {
  Clock::time_point start;
};

bool is_stage(const at::RecordFunction& fn) {
  return std::strncmp(fn.name(), kPrefix, sizeof(kPrefix) - 1) == 0;
}

std::unique_ptr<at::ObserverContext> on_scope_start(const at::RecordFunction& fn) {
  if (!observation.active || !is_stage(fn)) return nullptr;
  synchronize_device(observation.device);
  observation.child_ms.push_back(0.0);
  auto context = std::make_unique<ScopeStart>();
  context->start = Clock::now();
  return context;
}

void on_scope_end(const at::RecordFunction& fn, at::ObserverContext* context) {
  if (context == nullptr || !observation.active) return;
  synchronize_device(observation.device);
  const double total =
      std::chrono::duration<double, std::milli>(Clock::now() - static_cast<ScopeStart*>(context)->start).count();
  const double nested = observation.child_ms.back();
  observation.child_ms.pop_back();
  const std::string stage = fn.name() + sizeof(kPrefix) - 1;
  observation.exclusive_ms[stage] += total - nested;
  ++observation.calls[stage];
  if (!observation.child_ms.empty()) observation.child_ms.back() += total;
}

thread_local at::CallbackHandle stage_callback = 0;

}  // namespace

StageProfiler::StageProfiler(const c10::Device& device) {
  FSLAM_CHECK(!observation.active, "StageProfiler: this thread is already observed by another StageProfiler");
  observation = Observation{};
  observation.device = device;
  observation.active = true;
  stage_callback = at::addThreadLocalCallback(
      at::RecordFunctionCallback(on_scope_start, on_scope_end).scopes({at::RecordScope::USER_SCOPE}));
}

StageProfiler::~StageProfiler() {
  at::removeCallback(stage_callback);
  observation.active = false;
}

std::map<std::string, double> StageProfiler::stage_ms() const {
  return observation.exclusive_ms;
}

std::map<std::string, int64_t> StageProfiler::stage_calls() const {
  return observation.calls;
}

void StageProfiler::reset() {
  observation.exclusive_ms.clear();
  observation.calls.clear();
}

}  // namespace fslam::net
