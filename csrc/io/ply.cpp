#include "fslam/io/ply.h"

#include <ATen/ATen.h>

#include <cstring>

#include "fslam/util/check.h"

namespace fslam::io {

void write_ply(const std::filesystem::path& path, const at::Tensor& points, const at::Tensor& colors,
               PlyEncoding encoding) {
  FSLAM_CHECK(points.defined() && points.dim() == 2 && points.size(1) == 3 && points.is_floating_point(), "write_ply ",
              path.string(), ": points must be a floating-point [P, 3] tensor");
  const bool with_color = colors.defined();
  FSLAM_CHECK(!with_color || (colors.dim() == 2 && colors.size(0) == points.size(0) && colors.size(1) == 3 &&
                              colors.scalar_type() == at::kByte),
              "write_ply ", path.string(), ": colors must be a uint8 [", points.size(0), ", 3] tensor");
  const at::Tensor xyz = points.detach().to(at::kCPU, at::kFloat).contiguous();
  const int64_t count = xyz.size(0);
  base::PointCloud cloud;
  cloud.points.resize(static_cast<size_t>(count));
  const float* p = xyz.data_ptr<float>();
  for (int64_t v = 0; v < count; ++v) cloud.points[v] = Eigen::Map<const Eigen::Vector3f>(p + 3 * v).cast<double>();
  if (with_color) {
    const at::Tensor rgb = colors.to(at::kCPU).contiguous();
    cloud.colours.resize(static_cast<size_t>(count));
    static_assert(sizeof(cloud.colours[0]) == 3, "std::array<uint8_t, 3> is 3 packed bytes");
    std::memcpy(cloud.colours.data(), rgb.data_ptr<uint8_t>(), static_cast<size_t>(3 * count));
  }
  base::write_ply(path, cloud, encoding, base::PlyScalar::kFloat);
}

}  // namespace fslam::io
