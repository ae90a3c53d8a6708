#include "fslam/train/distributed.h"

#include <ATen/ATen.h>

#include <torch/csrc/distributed/c10d/Backend.hpp>
#include <torch/csrc/distributed/c10d/FileStore.hpp>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>
#ifdef FSLAM_WITH_GLOO
#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#endif
#ifdef FSLAM_WITH_NCCL
#include <c10/cuda/CUDAFunctions.h>

#include <torch/csrc/distributed/c10d/ProcessGroupNCCL.hpp>
#endif

#include <cstdlib>
#include <limits>

#include "fslam/device/host_read.h"
#include "fslam/device/upload.h"
#include "fslam/util/check.h"

namespace fslam::train {
namespace {

int64_t env_int(const char* name, int64_t fallback, bool required) {
  const char* text = std::getenv(name);
  if (text == nullptr || *text == '\0') {
    FSLAM_CHECK(!required, "data-parallel environment: ", name, " is not set (RANK and WORLD_SIZE go together)");
    return fallback;
  }
  char* end = nullptr;
  const long long value = std::strtoll(text, &end, 10);
  FSLAM_CHECK(end != text && *end == '\0', "data-parallel environment: ", name, "='", text, "' is not an integer");
  return value;
}

// c10d's message without the C++ stack trace some of its errors (Gloo's) carry inside the text.
std::string brief(const c10::Error& error) {
  const std::string text = error.what_without_backtrace();
  return text.substr(0, text.find("Exception raised from"));
}

c10::intrusive_ptr<c10d::Backend> make_backend(const c10::intrusive_ptr<c10d::Store>& store, int64_t rank,
                                               int64_t world_size, c10::Device device,
                                               std::chrono::milliseconds timeout) {
  if (device.is_cuda()) {
#ifdef FSLAM_WITH_NCCL
    c10::cuda::set_device(device.has_index() ? device.index() : 0);
    auto options = c10d::ProcessGroupNCCL::Options::create();
    options->timeout = timeout;
    return c10::make_intrusive<c10d::ProcessGroupNCCL>(store, static_cast<int>(rank), static_cast<int>(world_size),
                                                       options);
#else
    throw Error(
        "data-parallel on CUDA needs NCCL, and this fslam was built without it (LibTorch without CUDA or "
        "no nccl.h found at configure time)");
#endif
  }
#ifdef FSLAM_WITH_GLOO
  auto options = c10d::ProcessGroupGloo::Options::create();
  options->timeout = timeout;
  // As torch.distributed: GLOO_SOCKET_IFNAME picks the network interface, otherwise the host name's address.
  const char* interface = std::getenv("GLOO_SOCKET_IFNAME");
  options->devices.push_back(interface != nullptr && *interface != '\0'
                                 ? c10d::ProcessGroupGloo::createDeviceForInterface(interface)
                                 : c10d::ProcessGroupGloo::createDefaultDevice());
  return c10::make_intrusive<c10d::ProcessGroupGloo>(store, static_cast<int>(rank), static_cast<int>(world_size),
                                                     options);
#else
  throw Error(
      "data-parallel on CPU needs Gloo, and this fslam was built without its headers (install libgloo-dev "
      "and reconfigure)");
#endif
}

// Consecutive tensors of one dtype, at most `bucket_bytes` together (a larger tensor is a bucket of its own).
std::vector<std::vector<at::Tensor>> buckets_of(const std::vector<at::Tensor>& tensors, int64_t bucket_bytes) {
  std::vector<std::vector<at::Tensor>> buckets;
  int64_t bytes = 0;
  for (const at::Tensor& t : tensors) {
    const int64_t size = t.numel() * static_cast<int64_t>(t.element_size());
    if (buckets.empty() || buckets.back().front().scalar_type() != t.scalar_type() ||
        buckets.back().front().device() != t.device() || bytes + size > bucket_bytes) {
      buckets.emplace_back();
      bytes = 0;
    }
    buckets.back().push_back(t);
    bytes += size;
  }
  return buckets;
}

// Flattens the bucket into one contiguous tensor, lets `collective` work on it in place, and copies it back.
template <typename Collective>
void over_flat_bucket(const std::vector<at::Tensor>& bucket, Collective&& collective) {
  std::vector<at::Tensor> flat_parts;
  flat_parts.reserve(bucket.size());
  for (const at::Tensor& t : bucket) flat_parts.push_back(t.detach().reshape(-1));
  at::Tensor flat = at::cat(flat_parts);
  collective(flat);
  int64_t offset = 0;
  for (const at::Tensor& t : bucket) {
    t.detach().copy_(flat.narrow(0, offset, t.numel()).view_as(t));
    offset += t.numel();
  }
}

}  // namespace

void DistributedEnvironment::check() const {
  FSLAM_CHECK(world_size >= 1, "data-parallel: WORLD_SIZE must be >= 1, got ", world_size);
  FSLAM_CHECK(rank >= 0 && rank < world_size, "data-parallel: RANK must lie in [0, WORLD_SIZE = ", world_size,
              "), got ", rank);
  FSLAM_CHECK(local_rank >= 0, "data-parallel: LOCAL_RANK must be >= 0, got ", local_rank);
  FSLAM_CHECK(!master_addr.empty(), "data-parallel: MASTER_ADDR is empty");
  FSLAM_CHECK(master_port > 0 && master_port <= std::numeric_limits<uint16_t>::max(),
              "data-parallel: MASTER_PORT must lie in [1, 65535], got ", master_port);
}

std::optional<DistributedEnvironment> distributed_environment_from_env() {
  const char* world = std::getenv("WORLD_SIZE");
  if (world == nullptr || *world == '\0') return std::nullopt;
  DistributedEnvironment environment;
  environment.world_size = env_int("WORLD_SIZE", 1, true);
  environment.rank = env_int("RANK", 0, true);
  environment.local_rank = env_int("LOCAL_RANK", environment.rank, false);
  const char* addr = std::getenv("MASTER_ADDR");
  if (addr != nullptr && *addr != '\0') environment.master_addr = addr;
  environment.master_port = env_int("MASTER_PORT", environment.master_port, false);
  environment.check();
  return environment;
}

struct DataParallel::Group {
  c10::intrusive_ptr<c10d::Store> store;
  c10::intrusive_ptr<c10d::Backend> backend;
  c10::Device device;

  void wait(const c10::intrusive_ptr<c10d::Work>& work) {
    try {
      work->wait();
    } catch (const c10::Error& error) {
      throw Error("data-parallel collective failed (a rank died or timed out?): " + brief(error));
    } catch (const std::exception& error) {  // Gloo's transport errors
      throw Error(std::string("data-parallel collective failed (a rank died or timed out?): ") + error.what());
    }
  }
};

DataParallel::DataParallel(const DistributedEnvironment& environment, c10::Device device,
                           std::chrono::milliseconds timeout)
    : rank_(environment.rank), world_size_(environment.world_size) {
  environment.check();
  c10d::TCPStoreOptions store_options;
  store_options.port = static_cast<uint16_t>(environment.master_port);
  store_options.isServer = environment.rank == 0;
  store_options.numWorkers = static_cast<size_t>(environment.world_size);
  store_options.waitWorkers = true;
  store_options.timeout = timeout;
  c10::intrusive_ptr<c10d::Store> store;
  try {
    store = c10::make_intrusive<c10d::TCPStore>(environment.master_addr, store_options);
    group_ = std::make_unique<Group>(Group{store, make_backend(store, rank_, world_size_, device, timeout), device});
  } catch (const c10::Error& error) {
    throw Error("data-parallel rendezvous at " + environment.master_addr + ":" +
                std::to_string(environment.master_port) + " failed for rank " + std::to_string(rank_) + " of " +
                std::to_string(world_size_) + ": " + brief(error));
  }
}

DataParallel::DataParallel(const std::filesystem::path& store_file, int64_t rank, int64_t world_size,
                           c10::Device device, std::chrono::milliseconds timeout)
    : rank_(rank), world_size_(world_size) {
  DistributedEnvironment environment;
  environment.rank = rank;
  environment.world_size = world_size;
  environment.check();
  try {
    auto store = c10::make_intrusive<c10d::FileStore>(store_file.string(), static_cast<int>(world_size));
    store->setTimeout(timeout);
    group_ = std::make_unique<Group>(Group{store, make_backend(store, rank, world_size, device, timeout), device});
  } catch (const c10::Error& error) {
    throw Error("data-parallel rendezvous through '" + store_file.string() + "' failed for rank " +
                std::to_string(rank) + ": " + brief(error));
  }
}

DataParallel::~DataParallel() = default;

std::string DataParallel::backend_name() const {
  return group_->backend->getBackendName();
}

void DataParallel::broadcast_from_rank0(const std::vector<at::Tensor>& tensors) {
  for (const std::vector<at::Tensor>& bucket : buckets_of(tensors, 25 << 20)) {
    over_flat_bucket(bucket, [&](at::Tensor& flat) {
      std::vector<at::Tensor> io{flat};
      c10d::BroadcastOptions options;
      options.rootRank = 0;
      group_->wait(group_->backend->broadcast(io, options));
    });
  }
}

bool DataParallel::all_ranks(bool local) {
  std::vector<at::Tensor> io{at::full({1}, local ? 1.0 : 0.0, at::TensorOptions(at::kFloat).device(group_->device))};
  c10d::AllreduceOptions options;
  options.reduceOp = c10d::ReduceOp::MIN;
  group_->wait(group_->backend->allreduce(io, options));
  return device::read_double(io[0]) > 0.5;
}

std::vector<double> DataParallel::mean_over_ranks(const std::vector<double>& values) {
  std::vector<at::Tensor> io{device::upload(at::tensor(values, at::kDouble), group_->device)};
  group_->wait(group_->backend->allreduce(io, c10d::AllreduceOptions()));
  const at::Tensor mean = device::read_to_host(io[0] / static_cast<double>(world_size_), at::kDouble);
  return std::vector<double>(mean.data_ptr<double>(), mean.data_ptr<double>() + mean.numel());
}

void DataParallel::sum_gradients(const std::vector<at::Tensor>& parameters, double scale, int64_t bucket_bytes) {
  FSLAM_CHECK(bucket_bytes > 0, "data-parallel: bucket size must be > 0, got ", bucket_bytes);
  std::vector<at::Tensor> gradients;
  for (const at::Tensor& p : parameters) {
    if (p.grad().defined()) gradients.push_back(p.grad());
  }
  for (const std::vector<at::Tensor>& bucket : buckets_of(gradients, bucket_bytes)) {
    over_flat_bucket(bucket, [&](at::Tensor& flat) {
      std::vector<at::Tensor> io{flat};
      group_->wait(group_->backend->allreduce(io, c10d::AllreduceOptions()));
      if (scale != 1.0) flat.mul_(scale);
    });
  }
}

void DataParallel::barrier() {
  group_->wait(group_->backend->barrier(c10d::BarrierOptions()));
}

}  // namespace fslam::train
