// NumPy `.npy` files (format versions 1.0, 2.0 and 3.0) to and from tensors.
//
// A `.npy` file is the magic "\x93NUMPY", a major/minor version byte pair, a little-endian header length (2 bytes
// in 1.0, 4 bytes in 2.0/3.0), an ASCII Python-dict header {'descr': '<f4', 'fortran_order': False,
// 'shape': (480, 640), } padded with spaces to a multiple of 64 bytes and ended by '\n', then the raw array data.
//
// Supported dtypes (either byte order, '<', '>', '|' or '='): bool '?'/'b1', uint8 'u1', int8 'i1', uint16 'u2',
// int16 'i2', int32 'i4', int64 'i8', float32 'f4', float64 'f8'. Anything else (complex, strings, structured
// dtypes, objects, uint32/uint64) is rejected with an error naming the file and the descr. Fortran-order arrays are
// transposed on read, so the returned tensor is always C-contiguous with NumPy's logical shape.
#pragma once

#include <ATen/core/Tensor.h>

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace fslam::io {

// What the header of a `.npy` file says.
struct NpyHeader {
  int major_version = 1;  // 1, 2 or 3
  int minor_version = 0;
  std::string descr;  // e.g. "<f4"
  bool fortran_order = false;
  std::vector<int64_t> shape;  // empty for a 0-d array
  int64_t data_offset = 0;     // byte offset of the array data in the file
};

// Parses only the header. Throws fslam::Error naming `path` when the file is missing, not a `.npy` file, or its
// header is malformed.
NpyHeader read_npy_header(const std::filesystem::path& path);

// Reads the whole array into a C-contiguous CPU tensor of the matching dtype (uint16 → at::kUInt16, bool → kBool),
// converted to the machine's byte order. Throws fslam::Error naming `path` on a truncated file (fewer data bytes
// than the shape needs), an unsupported dtype or a malformed header.
at::Tensor read_npy(const std::filesystem::path& path);

struct NpyWriteOptions {
  bool big_endian = false;     // write the data (and descr) big-endian instead of little-endian
  bool fortran_order = false;  // write column-major data with 'fortran_order': True
  int major_version = 1;       // 1 (header ≤ 65535 bytes) or 2; 1 is promoted to 2 when the header does not fit
};

// Writes `tensor` (any CPU/CUDA tensor of a supported dtype, any strides) to `path` atomically (temporary file +
// rename). Throws fslam::Error for an unsupported dtype or an unwritable path.
void write_npy(const std::filesystem::path& path, const at::Tensor& tensor, const NpyWriteOptions& options = {});

}  // namespace fslam::io
