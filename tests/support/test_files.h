// Where tests find their files: the shared data, and a temporary directory of their own. Without LibTorch, so that
// every test binary (the torch-free base and eval tests too) has the same rules.
#pragma once

#include <filesystem>
#include <string>

namespace fslam::testing {

// Root of the shared data: $FSLAM_SHARED_DIR/data, else ../shared/data beside the sources ($FSLAM_SOURCE_DIR, else
// the working directory).
std::filesystem::path shared_data_dir();

// A fresh empty directory under the system temp dir, unique per test. Made inside a test, it is removed when the
// test ends without failing (kept for debugging when it fails); made by a suite's set-up, it stays.
std::filesystem::path make_temp_dir(const std::string& name);

// The whole content of a file (binary; "" when it cannot be read).
std::string read_file(const std::filesystem::path& path);

}  // namespace fslam::testing
