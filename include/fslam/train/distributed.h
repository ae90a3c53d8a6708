// Data-parallel training over c10d (DESIGN.md §4 train/): one process per rank, a process group (Gloo on CPU, NCCL
// on CUDA) through which the ranks start from rank 0's weights, agree on skipping a step, and combine their
// gradients with a bucketed all-reduce in a fixed order (the parameters' order), so every rank applies the same
// update.
//
// Ranks find each other as PyTorch's launchers do: RANK, WORLD_SIZE, LOCAL_RANK, MASTER_ADDR, MASTER_PORT; rank 0
// hosts the TCPStore at MASTER_ADDR:MASTER_PORT. `fslam train --nproc N` sets them for N workers on one machine.
#pragma once

#include <ATen/core/Tensor.h>
#include <c10/core/Device.h>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace fslam::train {

struct DistributedEnvironment {
  int64_t rank = 0;
  int64_t world_size = 1;
  int64_t local_rank = 0;  // the rank on this machine (the CUDA device index with NCCL)
  std::string master_addr = "127.0.0.1";
  int64_t master_port = 29500;
  void check() const;
};

// The environment of a data-parallel worker, or nullopt when WORLD_SIZE is unset (a single process). Throws
// fslam::Error naming the variable when one is malformed or missing (RANK and WORLD_SIZE are required together).
std::optional<DistributedEnvironment> distributed_environment_from_env();

class DataParallel {
 public:
  // Joins the group through a TCPStore at master_addr:master_port (rank 0 hosts it); blocks until every rank has
  // joined or `timeout` passes (then throws fslam::Error). The backend is Gloo for a CPU device, NCCL for CUDA.
  DataParallel(const DistributedEnvironment& environment, c10::Device device,
               std::chrono::milliseconds timeout = std::chrono::minutes(10));
  // Joins through a FileStore at `store_file` (all ranks on one machine; tests).
  DataParallel(const std::filesystem::path& store_file, int64_t rank, int64_t world_size, c10::Device device,
               std::chrono::milliseconds timeout = std::chrono::minutes(10));
  ~DataParallel();
  DataParallel(const DataParallel&) = delete;
  DataParallel& operator=(const DataParallel&) = delete;

  int64_t rank() const { return rank_; }
  int64_t world_size() const { return world_size_; }
  std::string backend_name() const;

  // Copies rank 0's values into every rank's tensors, in place (same shapes and order on every rank).
  void broadcast_from_rank0(const std::vector<at::Tensor>& tensors);
  // True when `local` is true on every rank (collective).
  bool all_ranks(bool local);
  // The mean over the ranks of each value (collective).
  std::vector<double> mean_over_ranks(const std::vector<double>& values);
  // Replaces each defined .grad() by `scale` times its sum over the ranks: gradients are flattened into buckets of
  // at most `bucket_bytes` (one dtype per bucket, parameter order), each bucket all-reduced, scaled and copied back.
  // Every rank must pass the same parameters with the same gradients defined. The Trainer gets the gradient of the
  // mean over all ranks' clips either way (train::DdpGradients): losses divided by the world size and scale 1, or
  // unscaled losses and scale 1 / world size.
  void sum_gradients(const std::vector<at::Tensor>& parameters, double scale = 1.0, int64_t bucket_bytes = 25 << 20);
  void barrier();

 private:
  struct Group;
  std::unique_ptr<Group> group_;
  int64_t rank_ = 0, world_size_ = 1;
};

}  // namespace fslam::train
