// Which LibTorch this process runs on, against the one it was compiled with.
//
// The wheel's libraries are found at run time through the rpath; replacing the venv's torch after a build
// (pip install torch==other) would otherwise surface as an undefined symbol or a crash deep in a command.
// check_torch_runtime() turns that into one clear error at start-up.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

namespace fslam::io {

// The LibTorch version of the headers this build was compiled with (TORCH_VERSION, e.g. "2.15.0").
std::string compiled_torch_version();
// The shared library that holds LibTorch's CPU code in this process (dladdr), when it can be found.
std::optional<std::filesystem::path> loaded_torch_library();
// The wheel's version (`__version__` of torch/version.py beside torch/lib/, e.g. "2.15.0+cu132"); nullopt for a
// LibTorch without one (Debian's libtorch-dev) or an unreadable file.
std::optional<std::string> torch_package_version(const std::filesystem::path& torch_library);
// Throws fslam::Error naming both versions and the fix when `runtime` (local suffix such as "+cu132" ignored)
// differs from `compiled`.
void check_torch_versions(const std::string& compiled, const std::string& runtime, const std::string& where);
// check_torch_versions on this process; does nothing when the runtime version cannot be determined.
void check_torch_runtime();

}  // namespace fslam::io
