#include "fslam/io/npy.h"

#include <ATen/ATen.h>

#include <algorithm>
#include <cctype>
#include <cstring>
#include <fstream>
#include <sstream>

#include "fslam/base/atomic_file.h"
#include "fslam/util/check.h"

namespace fslam::io {
namespace {

constexpr char kMagic[] = "\x93NUMPY";
constexpr size_t kMagicSize = 6;

bool machine_is_little_endian() {
  const uint16_t probe = 1;
  uint8_t first = 0;
  std::memcpy(&first, &probe, 1);
  return first == 1;
}

struct DtypeInfo {
  at::ScalarType type;
  int64_t item_size;
  char kind;  // the NumPy kind letter: b, u, i, f
};

// Maps a descr ("<f4", ">u2", "|u1", "?", ...) to a tensor dtype; sets `big_endian` for multi-byte types.
DtypeInfo parse_descr(const std::string& descr, const std::filesystem::path& path, bool& big_endian) {
  FSLAM_CHECK(!descr.empty(), path.string(), ": .npy header has an empty 'descr'");
  std::string body = descr;
  char order = '=';
  if (body[0] == '<' || body[0] == '>' || body[0] == '|' || body[0] == '=') {
    order = body[0];
    body = body.substr(1);
  }
  big_endian = order == '>' || (order == '=' && !machine_is_little_endian());
  static const struct {
    const char* name;
    DtypeInfo info;
  } kTable[] = {
      {"?", {at::kBool, 1, 'b'}},    {"b1", {at::kBool, 1, 'b'}},   {"u1", {at::kByte, 1, 'u'}},
      {"i1", {at::kChar, 1, 'i'}},   {"u2", {at::kUInt16, 2, 'u'}}, {"i2", {at::kShort, 2, 'i'}},
      {"i4", {at::kInt, 4, 'i'}},    {"i8", {at::kLong, 8, 'i'}},   {"f4", {at::kFloat, 4, 'f'}},
      {"f8", {at::kDouble, 8, 'f'}},
  };
  for (const auto& entry : kTable) {
    if (body == entry.name) return entry.info;
  }
  throw Error(detail::concat(path.string(), ": unsupported .npy dtype '", descr,
                             "' (supported: bool, u1, i1, u2, i2, i4, i8, f4, f8 in either byte order)"));
}

std::string descr_for(at::ScalarType type, bool big_endian) {
  const char order = big_endian ? '>' : '<';
  switch (type) {
    case at::kBool:
      return "|b1";
    case at::kByte:
      return "|u1";
    case at::kChar:
      return "|i1";
    case at::kUInt16:
      return std::string(1, order) + "u2";
    case at::kShort:
      return std::string(1, order) + "i2";
    case at::kInt:
      return std::string(1, order) + "i4";
    case at::kLong:
      return std::string(1, order) + "i8";
    case at::kFloat:
      return std::string(1, order) + "f4";
    case at::kDouble:
      return std::string(1, order) + "f8";
    default:
      throw Error(detail::concat("write_npy: unsupported tensor dtype ", c10::toString(type),
                                 " (supported: bool, uint8, int8, uint16, int16, int32, int64, float32, float64)"));
  }
}

void byte_swap(uint8_t* data, int64_t count, int64_t item_size) {
  if (item_size == 1) return;
  for (int64_t i = 0; i < count; ++i) std::reverse(data + i * item_size, data + (i + 1) * item_size);
}

// A tiny parser for the Python-literal dict of the header: keys 'descr', 'fortran_order', 'shape'.
class HeaderParser {
 public:
  HeaderParser(std::string text, const std::filesystem::path& path) : text_(std::move(text)), path_(path) {}

  void parse(NpyHeader& header) {
    skip_space();
    expect('{');
    bool have_descr = false, have_order = false, have_shape = false;
    while (true) {
      skip_space();
      if (peek() == '}') {
        ++pos_;
        break;
      }
      const std::string key = parse_string();
      skip_space();
      expect(':');
      skip_space();
      if (key == "descr") {
        FSLAM_CHECK(peek() == '\'' || peek() == '"', path_.string(),
                    ": .npy 'descr' is not a simple dtype string (structured dtypes are not supported)");
        header.descr = parse_string();
        have_descr = true;
      } else if (key == "fortran_order") {
        header.fortran_order = parse_bool();
        have_order = true;
      } else if (key == "shape") {
        header.shape = parse_shape();
        have_shape = true;
      } else {
        fail("unexpected key '" + key + "'");
      }
      skip_space();
      if (peek() == ',') {
        ++pos_;
        continue;
      }
      skip_space();
      expect('}');
      break;
    }
    FSLAM_CHECK(have_descr && have_order && have_shape, path_.string(),
                ": .npy header lacks one of 'descr', 'fortran_order', 'shape': ", text_);
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw Error(detail::concat(path_.string(), ": malformed .npy header (", what, " at offset ", pos_, "): ", text_));
  }
  char peek() const { return pos_ < text_.size() ? text_[pos_] : '\0'; }
  void skip_space() {
    while (pos_ < text_.size() && std::isspace(static_cast<unsigned char>(text_[pos_]))) ++pos_;
  }
  void expect(char c) {
    if (peek() != c) fail(std::string("expected '") + c + "'");
    ++pos_;
  }
  std::string parse_string() {
    const char quote = peek();
    if (quote != '\'' && quote != '"') fail("expected a string");
    ++pos_;
    const size_t end = text_.find(quote, pos_);
    if (end == std::string::npos) fail("unterminated string");
    std::string value = text_.substr(pos_, end - pos_);
    pos_ = end + 1;
    return value;
  }
  bool parse_bool() {
    if (text_.compare(pos_, 4, "True") == 0) {
      pos_ += 4;
      return true;
    }
    if (text_.compare(pos_, 5, "False") == 0) {
      pos_ += 5;
      return false;
    }
    fail("expected True or False");
  }
  std::vector<int64_t> parse_shape() {
    expect('(');
    std::vector<int64_t> shape;
    while (true) {
      skip_space();
      if (peek() == ')') {
        ++pos_;
        return shape;
      }
      if (!std::isdigit(static_cast<unsigned char>(peek()))) fail("expected a dimension");
      int64_t value = 0;
      while (std::isdigit(static_cast<unsigned char>(peek()))) {
        value = value * 10 + (text_[pos_] - '0');
        if (value > (int64_t{1} << 48)) fail("dimension too large");
        ++pos_;
      }
      if (peek() == 'L') ++pos_;  // Python 2 long literal
      shape.push_back(value);
      skip_space();
      if (peek() == ',') ++pos_;
    }
  }

  std::string text_;
  const std::filesystem::path& path_;
  size_t pos_ = 0;
};

NpyHeader parse_header(std::istream& in, const std::filesystem::path& path) {
  char prefix[kMagicSize + 2] = {};
  in.read(prefix, sizeof(prefix));
  FSLAM_CHECK(
      in.gcount() == static_cast<std::streamsize>(sizeof(prefix)) && std::memcmp(prefix, kMagic, kMagicSize) == 0,
      path.string(), ": not a .npy file (bad magic or truncated before the version)");
  NpyHeader header;
  header.major_version = static_cast<uint8_t>(prefix[6]);
  header.minor_version = static_cast<uint8_t>(prefix[7]);
  FSLAM_CHECK(header.major_version >= 1 && header.major_version <= 3, path.string(),
              ": unsupported .npy format version ", header.major_version, ".", header.minor_version);
  const int length_bytes = header.major_version == 1 ? 2 : 4;
  uint8_t length_raw[4] = {};
  in.read(reinterpret_cast<char*>(length_raw), length_bytes);
  FSLAM_CHECK(in.gcount() == length_bytes, path.string(), ": truncated .npy file (inside the header length)");
  uint64_t header_length = 0;
  for (int b = length_bytes - 1; b >= 0; --b) header_length = (header_length << 8) | length_raw[b];
  FSLAM_CHECK(header_length < (uint64_t{1} << 26), path.string(), ": implausible .npy header length ", header_length);
  std::string text(header_length, '\0');
  in.read(text.data(), static_cast<std::streamsize>(header_length));
  FSLAM_CHECK(in.gcount() == static_cast<std::streamsize>(header_length), path.string(),
              ": truncated .npy file (header of ", header_length, " bytes incomplete)");
  HeaderParser(text, path).parse(header);
  header.data_offset = static_cast<int64_t>(kMagicSize + 2 + length_bytes + header_length);
  return header;
}

}  // namespace

NpyHeader read_npy_header(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  FSLAM_CHECK(in.good(), path.string(), ": cannot open .npy file");
  return parse_header(in, path);
}

at::Tensor read_npy(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  FSLAM_CHECK(in.good(), path.string(), ": cannot open .npy file");
  const NpyHeader header = parse_header(in, path);
  bool big_endian = false;
  const DtypeInfo info = parse_descr(header.descr, path, big_endian);
  // The shape must fit in the data the file holds before anything is allocated for it: each dimension is bounded
  // by the header parser, but their product may overflow or ask for more memory than the machine has.
  const auto file_bytes = static_cast<int64_t>(std::filesystem::file_size(path));
  const int64_t data_bytes = std::max<int64_t>(0, file_bytes - header.data_offset);
  const bool empty = std::find(header.shape.begin(), header.shape.end(), 0) != header.shape.end();
  int64_t count = empty ? 0 : 1;
  for (const int64_t d : header.shape) {
    if (empty) break;
    FSLAM_CHECK(count <= data_bytes / info.item_size / d, path.string(), ": truncated .npy file: shape ",
                at::IntArrayRef(header.shape), " of ", header.descr, " needs more data than the ", data_bytes,
                " bytes the file holds");
    count *= d;
  }
  const int64_t bytes = count * info.item_size;

  // Fortran order: the data is the C-order array of the reversed shape; transpose back afterwards.
  std::vector<int64_t> storage_shape = header.shape;
  if (header.fortran_order) std::reverse(storage_shape.begin(), storage_shape.end());
  at::Tensor tensor = at::empty(storage_shape, at::TensorOptions().dtype(info.type));
  auto* data = static_cast<uint8_t*>(tensor.data_ptr());
  in.read(reinterpret_cast<char*>(data), static_cast<std::streamsize>(bytes));
  FSLAM_CHECK(in.gcount() == static_cast<std::streamsize>(bytes), path.string(), ": truncated .npy file: shape ",
              at::IntArrayRef(header.shape), " of ", header.descr, " needs ", bytes, " data bytes, found ",
              in.gcount());
  if (big_endian == machine_is_little_endian()) byte_swap(data, count, info.item_size);
  if (info.type == at::kBool) {
    for (int64_t i = 0; i < count; ++i) data[i] = data[i] != 0;
  }
  if (header.fortran_order && storage_shape.size() > 1) {
    std::vector<int64_t> reversed(storage_shape.size());
    for (size_t i = 0; i < reversed.size(); ++i) reversed[i] = static_cast<int64_t>(reversed.size() - 1 - i);
    tensor = tensor.permute(reversed).contiguous();
  }
  return tensor;
}

void write_npy(const std::filesystem::path& path, const at::Tensor& tensor, const NpyWriteOptions& options) {
  FSLAM_CHECK(tensor.defined(), "write_npy(", path.string(), "): undefined tensor");
  FSLAM_CHECK(options.major_version == 1 || options.major_version == 2, "write_npy(", path.string(),
              "): major_version must be 1 or 2, got ", options.major_version);
  const std::string descr = descr_for(tensor.scalar_type(), options.big_endian);
  const int64_t item_size = tensor.element_size();

  at::Tensor cpu = tensor.detach().to(at::kCPU);
  if (options.fortran_order && cpu.dim() > 1) {
    std::vector<int64_t> reversed(cpu.dim());
    for (int64_t i = 0; i < cpu.dim(); ++i) reversed[i] = cpu.dim() - 1 - i;
    cpu = cpu.permute(reversed);
  }
  cpu = cpu.contiguous();

  std::ostringstream dict;
  dict << "{'descr': '" << descr << "', 'fortran_order': " << (options.fortran_order ? "True" : "False")
       << ", 'shape': (";
  for (int64_t i = 0; i < tensor.dim(); ++i) {
    dict << tensor.size(i);
    if (tensor.dim() == 1 || i + 1 < tensor.dim()) dict << ",";
    if (i + 1 < tensor.dim()) dict << " ";
  }
  dict << "), }";
  std::string text = dict.str();

  int version = options.major_version;
  auto padded_total = [&](int v) {
    const size_t prefix = kMagicSize + 2 + (v == 1 ? 2 : 4);
    const size_t unpadded = prefix + text.size() + 1;  // + '\n'
    return (unpadded + 63) / 64 * 64;
  };
  if (version == 1 && padded_total(1) - (kMagicSize + 4) > 65535) version = 2;
  const size_t prefix = kMagicSize + 2 + (version == 1 ? 2 : 4);
  const size_t total = padded_total(version);
  text.append(total - prefix - text.size() - 1, ' ');
  text.push_back('\n');
  const uint64_t header_length = text.size();

  std::string out;
  const int64_t bytes = cpu.numel() * item_size;
  out.reserve(total + static_cast<size_t>(bytes));
  out.append(kMagic, kMagicSize);
  out.push_back(static_cast<char>(version));
  out.push_back('\0');
  for (size_t b = 0; b < prefix - kMagicSize - 2; ++b)
    out.push_back(static_cast<char>((header_length >> (8 * b)) & 0xff));
  out += text;
  const size_t data_start = out.size();
  out.append(reinterpret_cast<const char*>(cpu.data_ptr()), static_cast<size_t>(bytes));
  if (options.big_endian == machine_is_little_endian()) {
    byte_swap(reinterpret_cast<uint8_t*>(out.data() + data_start), cpu.numel(), item_size);
  }
  base::write_file_atomic(path, out);
}

}  // namespace fslam::io
