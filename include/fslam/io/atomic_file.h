// Atomic file writes: a killed process leaves either the old file or the complete new one, never a partial file.
#pragma once

#include <filesystem>
#include <functional>
#include <string>

namespace fslam::io {

// Writes `contents` to `path` through a temporary file in the same directory, flushed and then renamed.
void write_file_atomic(const std::filesystem::path& path, const std::string& contents);

// Calls `write(tmp_path)` to produce the file under a temporary name, then renames it onto `path`. Use it for
// writers that need a path (torch::save, cv::imwrite). The temporary file is removed if `write` throws.
void write_atomic_with(const std::filesystem::path& path,
                       const std::function<void(const std::filesystem::path&)>& write);

}  // namespace fslam::io
