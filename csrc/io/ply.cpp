#include "fslam/io/ply.h"

#include <ATen/ATen.h>

#include <cstdio>
#include <cstring>
#include <string>

#include "fslam/io/atomic_file.h"
#include "fslam/util/check.h"

namespace fslam::io {
namespace {

bool little_endian_host() {
  const uint16_t one = 1;
  unsigned char first;
  std::memcpy(&first, &one, 1);
  return first == 1;
}

}  // namespace

void write_ply(const std::filesystem::path& path, const at::Tensor& points, const at::Tensor& colors,
               PlyEncoding encoding) {
  FSLAM_CHECK(points.defined() && points.dim() == 2 && points.size(1) == 3 && points.is_floating_point(), "write_ply ",
              path.string(), ": points must be a floating-point [P, 3] tensor");
  const bool with_color = colors.defined();
  FSLAM_CHECK(!with_color || (colors.dim() == 2 && colors.size(0) == points.size(0) && colors.size(1) == 3 &&
                              colors.scalar_type() == at::kByte),
              "write_ply ", path.string(), ": colors must be a uint8 [", points.size(0), ", 3] tensor");
  const at::Tensor xyz = points.detach().to(at::kCPU, at::kFloat).contiguous();
  const at::Tensor rgb = with_color ? colors.to(at::kCPU).contiguous() : at::Tensor();
  const at::Tensor finite = at::isfinite(xyz).all(1);
  if (!finite.all().item<bool>()) {
    const int64_t first_bad = at::logical_not(finite).nonzero()[0][0].item<int64_t>();
    throw Error("write_ply " + path.string() + ": vertex " + std::to_string(first_bad) + " is not finite");
  }
  const int64_t count = xyz.size(0);
  const bool ascii = encoding == PlyEncoding::kAscii;
  FSLAM_CHECK(ascii || little_endian_host(), "write_ply: binary output needs a little-endian host");

  std::string out = "ply\nformat ";
  out += ascii ? "ascii" : "binary_little_endian";
  out += " 1.0\ncomment written by fslam\nelement vertex " + std::to_string(count) +
         "\nproperty float x\nproperty float y\nproperty float z\n";
  if (with_color) out += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  out += "end_header\n";
  const float* p = xyz.data_ptr<float>();
  const uint8_t* c = with_color ? rgb.data_ptr<uint8_t>() : nullptr;
  if (ascii) {
    char line[128];
    for (int64_t v = 0; v < count; ++v) {
      // 9 significant digits read back as the same float.
      int n = std::snprintf(line, sizeof(line), "%.9g %.9g %.9g", p[3 * v], p[3 * v + 1], p[3 * v + 2]);
      if (with_color) {
        n += std::snprintf(line + n, sizeof(line) - n, " %u %u %u", c[3 * v], c[3 * v + 1], c[3 * v + 2]);
      }
      out.append(line, static_cast<size_t>(n));
      out += '\n';
    }
  } else {
    const size_t stride = with_color ? 15 : 12;
    const size_t header = out.size();
    out.resize(header + stride * static_cast<size_t>(count));
    char* dst = out.data() + header;
    for (int64_t v = 0; v < count; ++v, dst += stride) {
      std::memcpy(dst, p + 3 * v, 12);
      if (with_color) std::memcpy(dst + 12, c + 3 * v, 3);
    }
  }
  write_file_atomic(path, out);
}

}  // namespace fslam::io
