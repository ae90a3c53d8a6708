// Which device each data-parallel worker trains on (the review of the CUDA paths, finding 8: an explicit cuda:N put
// every worker of `--nproc` on one GPU). Plain function of the configured name, the local rank, the world size and
// the visible GPUs, so the CPU checks every case a GPU machine has.
#include <gtest/gtest.h>

#include <string>

#include "fslam/train/training_run.h"
#include "fslam/util/check.h"

namespace fslam::train {
namespace {

c10::Device cuda(int index) {
  return c10::Device(c10::kCUDA, static_cast<c10::DeviceIndex>(index));
}

TEST(WorkerTrainingDevice, ASingleProcessTrainsOnTheNamedDevice) {
  EXPECT_EQ(worker_training_device("cpu", 0, 1, 4), c10::Device(c10::kCPU));
  EXPECT_EQ(worker_training_device("auto", 0, 1, 0), c10::Device(c10::kCPU));
  EXPECT_EQ(worker_training_device("auto", 0, 1, 2), cuda(0));
  EXPECT_EQ(worker_training_device("cuda", 0, 1, 2), cuda(0));
  EXPECT_EQ(worker_training_device("cuda:1", 0, 1, 2), cuda(1));
}

TEST(WorkerTrainingDevice, EachWorkerOfAMachineTakesItsOwnGpu) {
  for (int local_rank = 0; local_rank < 4; ++local_rank) {
    EXPECT_EQ(worker_training_device("auto", local_rank, 4, 4), cuda(local_rank));
    EXPECT_EQ(worker_training_device("cuda", local_rank, 4, 4), cuda(local_rank));
  }
  EXPECT_EQ(worker_training_device("cuda:0", 1, 2, 4), cuda(1)) << "cuda:0 used to put both workers on GPU 0";
  EXPECT_EQ(worker_training_device("cuda:2", 0, 2, 4), cuda(2));
  EXPECT_EQ(worker_training_device("cuda:2", 1, 2, 4), cuda(3));
  EXPECT_EQ(worker_training_device("cuda:3", 0, 8, 4), cuda(3)) << "one worker of this machine, of 8 in all";
  EXPECT_EQ(worker_training_device("cpu", 3, 4, 4), c10::Device(c10::kCPU)) << "Gloo workers share the CPU";
}

TEST(WorkerTrainingDevice, AMissingDeviceIsAnErrorNamingRuntimeDevice) {
  const auto message = [](const std::string& name, int64_t local_rank, int64_t world_size, int64_t gpus) {
    try {
      worker_training_device(name, local_rank, world_size, gpus);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("cuda:2", 2, 4, 4)
                .find("data-parallel worker 2 on this machine trains on cuda:4, but this "
                      "machine has 4 CUDA device(s)"),
            std::string::npos)
      << message("cuda:2", 2, 4, 4);
  EXPECT_NE(message("cuda", 0, 1, 0).find("no CUDA device is present"), std::string::npos);
  EXPECT_NE(message("cuda:5", 0, 1, 2).find("this machine has 2 CUDA device(s)"), std::string::npos);
  EXPECT_NE(message("tpu", 0, 1, 2).find("runtime.device 'tpu' is not a device"), std::string::npos);
}

}  // namespace
}  // namespace fslam::train
