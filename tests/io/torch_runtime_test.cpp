// The start-up check of the LibTorch this process runs on: the real loaded library, and mismatches named.
#include "fslam/io/torch_runtime.h"

#include <gtest/gtest.h>

#include <fstream>

#include "fslam/util/check.h"
#include "test_support.h"

namespace fslam::io {
namespace {

TEST(TorchRuntime, TheLoadedLibraryIsTheOneThisBuildWasCompiledAgainst) {
  const auto library = loaded_torch_library();
  ASSERT_TRUE(library.has_value());
  EXPECT_NE(library->filename().string().find("libtorch"), std::string::npos) << *library;
  const auto version = torch_package_version(*library);
  if (!version) GTEST_SKIP() << "no torch/version.py beside " << *library << " (not a wheel's LibTorch)";
  EXPECT_EQ(version->substr(0, version->find('+')), compiled_torch_version());
  EXPECT_NO_THROW(check_torch_runtime());
}

TEST(TorchRuntime, AnotherVersionIsAnErrorNamingBothAndTheFix) {
  EXPECT_NO_THROW(check_torch_versions("2.15.0", "2.15.0+cu132", "lib"));
  EXPECT_NO_THROW(check_torch_versions("2.15.0", "2.15.0", "lib"));
  try {
    check_torch_versions("2.15.0", "2.16.0+cu132", "/venv/torch/lib/libtorch_cpu.so");
    ADD_FAILURE() << "a mismatch passed";
  } catch (const Error& e) {
    const std::string what = e.what();
    for (const char* part : {"2.15.0", "2.16.0+cu132", "/venv/torch/lib/libtorch_cpu.so", "FSLAM_TORCH_VERSION"}) {
      EXPECT_NE(what.find(part), std::string::npos) << what;
    }
  }
}

TEST(TorchRuntime, VersionIsReadFromTheWheelsVersionFile) {
  const std::filesystem::path root = fslam::testing::make_temp_dir("torch_version");
  std::filesystem::create_directories(root / "torch" / "lib");
  std::ofstream(root / "torch" / "version.py") << "from typing import Optional\n__version__ = '9.1.0+cpu'\n";
  EXPECT_EQ(torch_package_version(root / "torch" / "lib" / "libtorch_cpu.so").value_or(""), "9.1.0+cpu");
  EXPECT_FALSE(torch_package_version(root / "nowhere" / "lib" / "libtorch_cpu.so").has_value());
  std::filesystem::remove_all(root);
}

}  // namespace
}  // namespace fslam::io
