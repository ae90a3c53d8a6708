#include "fslam/io/torch_runtime.h"

#include <ATen/Parallel.h>
#include <dlfcn.h>
#include <torch/version.h>

#include <fstream>
#include <regex>

#include "fslam/util/check.h"

namespace fslam::io {

std::string compiled_torch_version() {
  return TORCH_VERSION;
}

std::optional<std::filesystem::path> loaded_torch_library() {
  Dl_info info{};
  // Any exported LibTorch function will do: its address lies in the library that was loaded.
  const auto symbol = reinterpret_cast<void*>(&at::get_num_threads);
  if (dladdr(symbol, &info) == 0 || info.dli_fname == nullptr) return std::nullopt;
  std::error_code error;
  std::filesystem::path path = std::filesystem::canonical(info.dli_fname, error);
  if (error) return std::nullopt;
  return path;
}

std::optional<std::string> torch_package_version(const std::filesystem::path& torch_library) {
  const std::filesystem::path version_file = torch_library.parent_path().parent_path() / "version.py";
  std::ifstream in(version_file);
  if (!in) return std::nullopt;
  static const std::regex kVersionLine(R"(^__version__\s*=\s*['"]([^'"]+)['"])");
  std::string line;
  std::smatch match;
  while (std::getline(in, line)) {
    if (std::regex_search(line, match, kVersionLine)) return match[1].str();
  }
  return std::nullopt;
}

void check_torch_versions(const std::string& compiled, const std::string& runtime, const std::string& where) {
  const std::string release = runtime.substr(0, runtime.find('+'));
  FSLAM_CHECK(release == compiled, "fslam was built against LibTorch ", compiled, " but runs on LibTorch ", runtime,
              " (", where,
              "): rebuild with scripts/build.sh, or reinstall the version it was built with: "
              "FSLAM_TORCH_VERSION=",
              compiled, " bash scripts/setup.sh");
}

void check_torch_runtime() {
  const std::optional<std::filesystem::path> library = loaded_torch_library();
  if (!library) return;
  const std::optional<std::string> runtime = torch_package_version(*library);
  if (!runtime) return;
  check_torch_versions(compiled_torch_version(), *runtime, library->string());
}

}  // namespace fslam::io
