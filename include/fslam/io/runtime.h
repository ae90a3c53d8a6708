// Process-wide runtime settings taken from a command's config: logging level and intra-op thread count (and the
// CPU block cache, io/cpu_block_cache.h).
// Called once by each CLI subcommand, never from library constructors.
#pragma once

#include <cstdint>
#include <string>

namespace fslam::io {

// Sets spdlog's level from a name (trace, debug, info, warn, error, critical, off); throws naming it if unknown.
void set_log_level(const std::string& level_name);

// Sets LibTorch's intra-op thread count; `requested` 0 means all cores. Returns the count in effect.
int configure_threads(int64_t requested);

// The YAML schema of the `runtime` section shared by every command's config.
const char* runtime_config_defaults();

}  // namespace fslam::io
