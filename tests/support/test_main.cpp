// The main of every test binary. CTest runs one test suite per process (cmake/FslamTestSuites.cmake), so a suite
// whose tests all skip (CUDA tests without a device) must say so: it exits with kSkippedExitCode, which CTest reports
// as skipped (SKIP_RETURN_CODE), never as passed. A suite with any failure fails; one with a pass and a skip passes
// (gtest's output lists the skipped tests).
#include <gtest/gtest.h>

namespace {

constexpr int kSkippedExitCode = 77;

}  // namespace

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  const int status = RUN_ALL_TESTS();
  const ::testing::UnitTest& run = *::testing::UnitTest::GetInstance();
  if (status == 0 && run.successful_test_count() == 0 && run.skipped_test_count() > 0) return kSkippedExitCode;
  return status;
}
