#include "fslam/slam/run_stats.h"

#include <sys/resource.h>

#include <iomanip>
#include <sstream>

#if defined(FSLAM_SLAM_WITH_CUDA)
#include <c10/cuda/CUDACachingAllocator.h>
#include <c10/cuda/CUDAFunctions.h>
#endif

namespace fslam::slam {
namespace {

std::string json_string(const std::string& text) {
  std::ostringstream out;
  out << '"';
  for (const char c : text) {
    if (c == '"' || c == '\\')
      out << '\\' << c;
    else if (c == '\n')
      out << "\\n";
    else if (static_cast<unsigned char>(c) < 0x20)
      out << ' ';
    else
      out << c;
  }
  out << '"';
  return out.str();
}

}  // namespace

std::string SlamStats::to_json() const {
  std::ostringstream out;
  out << std::setprecision(6);
  out << "{\n"
      << "  \"flow_source\": " << json_string(flow_source) << ",\n"
      << "  \"frames\": " << frames << ",\n"
      << "  \"keyframes\": " << keyframes << ",\n"
      << "  \"removed_keyframes\": " << removed_keyframes << ",\n"
      << "  \"edges\": " << edges << ",\n"
      << "  \"seconds\": " << seconds << ",\n"
      << "  \"fps\": " << fps() << ",\n"
      << "  \"stages\": {\n";
  const std::pair<const char*, double> stages[] = {{"motion_filter", times.motion_filter},
                                                   {"frontend", times.frontend},
                                                   {"backend", times.backend},
                                                   {"filler", times.filler}};
  for (size_t k = 0; k < 4; ++k) {
    out << "    \"" << stages[k].first << "\": {\"seconds\": " << stages[k].second
        << ", \"fps\": " << stage_fps(stages[k].second) << "}" << (k + 1 < 4 ? "," : "") << "\n";
  }
  out << "  },\n"
      << "  \"peak_rss_bytes\": " << peak_rss_bytes << ",\n"
      << "  \"peak_cuda_bytes\": " << peak_cuda_bytes << ",\n"
      << "  \"host_syncs\": " << host_syncs << ",\n"
      << "  \"message\": " << json_string(message) << "\n"
      << "}\n";
  return out.str();
}

int64_t peak_rss_bytes() {
  rusage usage{};
  if (getrusage(RUSAGE_SELF, &usage) != 0) return -1;
  return static_cast<int64_t>(usage.ru_maxrss) * 1024;  // Linux reports kilobytes
}

int64_t peak_cuda_bytes() {
#if defined(FSLAM_SLAM_WITH_CUDA)
  if (c10::cuda::device_count() == 0) return -1;
  const auto stats = c10::cuda::CUDACachingAllocator::getDeviceStats(c10::cuda::current_device());
  return stats.allocated_bytes[0].peak;
#else
  return -1;
#endif
}

}  // namespace fslam::slam
