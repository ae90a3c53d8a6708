// Process-wide runtime settings taken from a command's config: logging level and intra-op thread count (and the
// CPU block cache, io/cpu_block_cache.h).
// Called by the CLI (main and each subcommand), never from library constructors.
#pragma once

#include <cstdint>
#include <string>

namespace fslam::io {

// Sets spdlog's level from a name (trace, debug, info, warn, error, critical, off); throws naming it if unknown.
void set_log_level(const std::string& level_name);

// Sets LibTorch's intra-op thread count, `requested` 0 meaning all cores, with MKL's and OpenMP's dynamic thread
// adjustment off, so that the same input gives the same bits on the same machine at the same count (under load
// too). fslam's main() calls it with 0 before any command; a command's runtime.threads or --threads overrides it.
// Returns the count in effect.
int configure_threads(int64_t requested);

// The YAML schema of the `runtime` section shared by every command's config.
const char* runtime_config_defaults();

}  // namespace fslam::io
