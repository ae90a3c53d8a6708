// Every test process runs with the thread settings of the fslam program (io::configure_threads, called by its
// main): all cores, MKL's and OpenMP's dynamic thread adjustment off. Linked into every test binary by
// fslam_add_test, so that results computed twice in one test repeat bit for bit under load as they do in fslam.
#include <ATen/Parallel.h>
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <thread>

namespace {

class FixedThreadsEnvironment : public ::testing::Environment {
 public:
  void SetUp() override {
    omp_set_dynamic(0);
    at::set_num_threads(static_cast<int>(std::max(1u, std::thread::hardware_concurrency())));
  }
};

const ::testing::Environment* const kFixedThreads = ::testing::AddGlobalTestEnvironment(new FixedThreadsEnvironment);

}  // namespace
