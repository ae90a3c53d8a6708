#include "fslam/io/runtime.h"

#include <ATen/Parallel.h>
#include <omp.h>
#include <spdlog/spdlog.h>

#include <thread>

#include "fslam/io/cpu_block_cache.h"
#include "fslam/util/check.h"
#include "fslam/util/option_table.h"

namespace fslam::io {

void set_log_level(const std::string& level_name) {
  const spdlog::level::level_enum level = spdlog::level::from_str(level_name);
  // from_str maps unknown names to `off`; only "off" itself may mean off.
  FSLAM_CHECK(level != spdlog::level::off || level_name == "off", "unknown log level '", level_name,
              "' (use trace, debug, info, warn, error, critical or off)");
  spdlog::set_level(level);
}

int configure_threads(int64_t requested) {
  FSLAM_CHECK(requested >= 0, "runtime.threads must be >= 0 (0 = all cores), got ", requested);
  const int hardware = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const int threads = requested == 0 ? hardware : static_cast<int>(requested);
  // A fixed team size is what makes LibTorch's CPU results repeat run to run: at::parallel_for and oneDNN split
  // their work (and so their sums) by the team size, and MKL, left at its default MKL_DYNAMIC=TRUE, picks its own
  // thread count per call. set_num_threads also turns MKL's dynamic adjustment off; OpenMP's is turned off too, in
  // case the environment (OMP_DYNAMIC) turned it on.
  omp_set_dynamic(0);
  at::set_num_threads(threads);
  return at::get_num_threads();
}

const util::OptionTable<RuntimeOptions>& runtime_options_table() {
  static const util::OptionTable<RuntimeOptions> table = [] {
    util::OptionTable<RuntimeOptions> t;
    t.add("runtime.threads", &RuntimeOptions::threads, "intra-op threads; 0 = all cores", util::at_least(0))
        .add("runtime.device", &RuntimeOptions::device, "auto (CUDA when present), cpu, cuda, cuda:N")
        .add("runtime.seed", &RuntimeOptions::seed, "initial weights, data order, augmentation", util::at_least(0))
        .add("runtime.cpu_cache_mb", &RuntimeOptions::cpu_cache_mb,
             "freed CPU memory kept for reuse (block cache, glibc heap), MiB; 0 = off", util::at_least(0));
    return t;
  }();
  return table;
}

const std::string& runtime_config_defaults() {
  static const std::string defaults = runtime_options_table().yaml();
  return defaults;
}

int apply_runtime_options(const RuntimeOptions& options) {
  const int threads = configure_threads(options.threads);
  configure_cpu_block_cache(options.cpu_cache_mb * (int64_t{1} << 20));
  return threads;
}

}  // namespace fslam::io
