// Process-wide runtime settings taken from a command's config: logging level and intra-op thread count (and the
// CPU block cache, io/cpu_block_cache.h).
// Called by the CLI (main and each subcommand), never from library constructors.
#pragma once

#include <cstdint>
#include <string>

namespace fslam::util {
template <typename Options>
class OptionTable;
}  // namespace fslam::util

namespace fslam::io {

// Sets spdlog's level from a name (trace, debug, info, warn, error, critical, off); throws naming it if unknown.
void set_log_level(const std::string& level_name);

// Sets LibTorch's intra-op thread count, `requested` 0 meaning all cores, with MKL's and OpenMP's dynamic thread
// adjustment off, so that the same input gives the same bits on the same machine at the same count (under load
// too). fslam's main() calls it with 0 before any command; a command's runtime.threads or --threads overrides it.
// Returns the count in effect.
int configure_threads(int64_t requested);

// The `runtime` section every command's config has.
struct RuntimeOptions {
  int64_t threads = 0;          // intra-op threads; 0 = all cores
  std::string device = "auto";  // auto (CUDA when present), cpu, cuda, cuda:N
  int64_t seed = 0;             // initial weights, data order, augmentation
  int64_t cpu_cache_mb = 512;   // freed CPU memory kept for reuse (io/cpu_block_cache.h), MiB; 0 = off
};
// Its option table (util/option_table.h), keyed `runtime.threads`, ...
const util::OptionTable<RuntimeOptions>& runtime_options_table();
// The YAML schema of the `runtime` section (runtime_options_table().yaml()).
const std::string& runtime_config_defaults();
// Applies threads (configure_threads) and the CPU block cache; returns the thread count in effect.
int apply_runtime_options(const RuntimeOptions& options);

}  // namespace fslam::io
