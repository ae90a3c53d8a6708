#include "fslam/slam/host_sync.h"

namespace fslam::slam {

int64_t host_syncs() {
  return device::host_reads();
}

}  // namespace fslam::slam
