// .npy reader/writer against NumPy itself: NumPy writes fixtures we read, and reads back files we write.
#include "fslam/io/npy.h"

#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <iterator>

#include "fslam/util/check.h"
#include "test_support.h"

namespace fslam::io {
namespace {

namespace fs = std::filesystem;

// The project's venv Python with NumPy ($FSLAM_PYTHON or ~/.cache/fslam/venv/bin/python), or "" when absent.
std::string numpy_python() {
  std::string python;
  if (const char* env = std::getenv("FSLAM_PYTHON")) {
    python = env;
  } else if (const char* home = std::getenv("HOME")) {
    python = std::string(home) + "/.cache/fslam/venv/bin/python";
  }
  if (python.empty() || !fs::exists(python)) return "";
  if (std::system((python + " -c 'import numpy' >/dev/null 2>&1").c_str()) != 0) return "";
  return python;
}

// Runs a Python snippet (with `np` imported and `d` = the directory) and checks it succeeded.
void run_python(const std::string& python, const fs::path& dir, const std::string& code) {
  const fs::path script = dir / "script.py";
  std::ofstream(script) << "import numpy as np, sys\nd = sys.argv[1]\n" << code << "\n";
  const std::string command = python + " " + script.string() + " " + dir.string();
  ASSERT_EQ(std::system(command.c_str()), 0) << "python failed: " << code;
}

std::string read_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

TEST(Npy, ReadsNumpyFixturesOfEveryDtypeOrderAndVersion) {
  const std::string python = numpy_python();
  if (python.empty()) GTEST_SKIP() << "no Python with NumPy";
  const fs::path dir = testing::make_temp_dir("npy_read");
  // a[i, j, k] = 100 i + 10 j + k (+ 0.25 for floats): every element is distinct and exactly representable.
  run_python(python, dir, R"(
from numpy.lib import format as fmt
base = np.arange(2)[:, None, None] * 100 + np.arange(3)[None, :, None] * 10 + np.arange(4)[None, None, :]
for dt in ['<f4', '>f4', '<f8', '>f8', '<u2', '>u2', '|u1', '<i4', '>i4', '<i8', '>i8', '<i2', '|i1']:
    a = base.astype(dt)
    if dt[1] == 'f':
        a = a + np.array(0.25, dtype=dt)
        a = a.astype(dt)
    tag = dt.replace('<', 'le').replace('>', 'be').replace('|', 'na')
    np.save(f'{d}/{tag}_c.npy', np.ascontiguousarray(a))
    np.save(f'{d}/{tag}_f.npy', np.asfortranarray(a))
a = (base + 0.25).astype('<f4')
with open(f'{d}/v2.npy', 'wb') as f:
    fmt.write_array(f, a, version=(2, 0))
with open(f'{d}/v1.npy', 'wb') as f:
    fmt.write_array(f, a, version=(1, 0))
np.save(f'{d}/bool.npy', base % 3 == 0)
np.save(f'{d}/scalar.npy', np.float64(2.5))
np.save(f'{d}/empty.npy', np.zeros((0, 5), np.float32))
np.save(f'{d}/big.npy', np.arange(480 * 640, dtype=np.float32).reshape(480, 640) / 7)
)");
  const at::Tensor base =
      (at::arange(2).view({2, 1, 1}) * 100 + at::arange(3).view({1, 3, 1}) * 10 + at::arange(4).view({1, 1, 4}))
          .to(at::kDouble);
  const struct {
    const char* tag;
    at::ScalarType type;
    bool is_float;
  } cases[] = {{"lef4", at::kFloat, true},  {"bef4", at::kFloat, true},   {"lef8", at::kDouble, true},
               {"bef8", at::kDouble, true}, {"leu2", at::kUInt16, false}, {"beu2", at::kUInt16, false},
               {"nau1", at::kByte, false},  {"lei4", at::kInt, false},    {"bei4", at::kInt, false},
               {"lei8", at::kLong, false},  {"bei8", at::kLong, false},   {"lei2", at::kShort, false},
               {"nai1", at::kChar, false}};
  for (const auto& c : cases) {
    const at::Tensor expected = c.is_float ? base + 0.25 : base;
    for (const char* order : {"_c", "_f"}) {
      const fs::path path = dir / (std::string(c.tag) + order + ".npy");
      const NpyHeader header = read_npy_header(path);
      EXPECT_EQ(header.fortran_order, std::string(order) == "_f") << path;
      const at::Tensor t = read_npy(path);
      EXPECT_EQ(t.scalar_type(), c.type) << path;
      EXPECT_TRUE(t.is_contiguous()) << path;
      ASSERT_EQ(t.sizes(), at::IntArrayRef({2, 3, 4})) << path;
      EXPECT_TRUE(at::equal(t.to(at::kDouble), expected)) << path << "\n" << t;
    }
  }
  for (const char* name : {"v1.npy", "v2.npy"}) {
    const at::Tensor t = read_npy(dir / name);
    EXPECT_TRUE(at::equal(t, (base + 0.25).to(at::kFloat))) << name;
  }
  EXPECT_EQ(read_npy_header(dir / "v2.npy").major_version, 2);
  const at::Tensor b = read_npy(dir / "bool.npy");
  EXPECT_EQ(b.scalar_type(), at::kBool);
  EXPECT_TRUE(at::equal(b, at::remainder(base, 3) == 0));
  const at::Tensor s = read_npy(dir / "scalar.npy");
  EXPECT_EQ(s.dim(), 0);
  EXPECT_EQ(s.item<double>(), 2.5);
  EXPECT_EQ(read_npy(dir / "empty.npy").sizes(), at::IntArrayRef({0, 5}));
  const at::Tensor big = read_npy(dir / "big.npy");
  EXPECT_TRUE(at::equal(big, at::arange(480 * 640, at::kFloat).view({480, 640}) / 7));
  fs::remove_all(dir);
}

TEST(Npy, NumpyReadsWhatWeWrite) {
  const std::string python = numpy_python();
  if (python.empty()) GTEST_SKIP() << "no Python with NumPy";
  const fs::path dir = testing::make_temp_dir("npy_write");
  const at::Tensor f = at::arange(24, at::kFloat).view({2, 3, 4}) * 0.5 - 3;
  write_npy(dir / "f4_le_c.npy", f);
  write_npy(dir / "f4_be_f.npy", f, {/*big_endian=*/true, /*fortran_order=*/true});
  write_npy(dir / "f8_v2.npy", f.to(at::kDouble), {false, false, 2});
  write_npy(dir / "u2_be.npy", (at::arange(24, at::kInt).view({4, 6}) * 2000).to(at::kUInt16), {true, false});
  write_npy(dir / "i8_strided.npy", at::arange(12, at::kLong).view({3, 4}).t());  // non-contiguous input
  write_npy(dir / "vec.npy", at::arange(5, at::kByte));
  run_python(python, dir, R"(
f = (np.arange(24, dtype=np.float32).reshape(2, 3, 4) * 0.5 - 3)
a = np.load(f'{d}/f4_le_c.npy'); assert a.dtype == np.dtype('<f4') and not np.isfortran(a) and (a == f).all()
a = np.load(f'{d}/f4_be_f.npy'); assert a.dtype == np.dtype('>f4') and np.isfortran(a) and (a == f).all(), a
a = np.load(f'{d}/f8_v2.npy'); assert a.dtype == np.float64 and (a == f).all()
with open(f'{d}/f8_v2.npy', 'rb') as fh: assert fh.read(8)[6] == 2
a = np.load(f'{d}/u2_be.npy'); assert a.dtype == np.dtype('>u2') and (a == np.arange(24).reshape(4, 6) * 2000).all()
a = np.load(f'{d}/i8_strided.npy'); assert a.dtype == np.int64 and (a == np.arange(12).reshape(3, 4).T).all()
a = np.load(f'{d}/vec.npy'); assert a.shape == (5,) and a.dtype == np.uint8 and (a == np.arange(5)).all()
)");
  fs::remove_all(dir);
}

TEST(Npy, RoundTripsWithoutPython) {
  const fs::path dir = testing::make_temp_dir("npy_roundtrip");
  const at::Tensor types[] = {at::randn({3, 5}, at::kFloat), at::randn({2, 2, 3}, at::kDouble),
                              at::randint(0, 65535, {7, 3}, at::kInt).to(at::kUInt16),
                              at::randint(-1000, 1000, {4}, at::kLong), at::randint(0, 255, {2, 3}, at::kByte)};
  int k = 0;
  for (const at::Tensor& t : types) {
    for (bool big : {false, true}) {
      for (bool fortran : {false, true}) {
        for (int version : {1, 2}) {
          const fs::path path = dir / ("t" + std::to_string(k++) + ".npy");
          write_npy(path, t, {big, fortran, version});
          const std::string bytes = read_bytes(path);
          const NpyHeader header = read_npy_header(path);
          EXPECT_EQ(header.data_offset % 64, 0);  // NumPy aligns the data to 64 bytes
          EXPECT_EQ(static_cast<int64_t>(bytes.size()), header.data_offset + t.numel() * t.element_size());
          EXPECT_TRUE(at::equal(read_npy(path), t)) << path;
        }
      }
    }
  }
  fs::remove_all(dir);
}

TEST(Npy, ErrorsNameTheFile) {
  const fs::path dir = testing::make_temp_dir("npy_errors");
  const fs::path good = dir / "good.npy";
  write_npy(good, at::ones({10, 10}, at::kFloat));
  const std::string bytes = read_bytes(good);

  auto expect_error = [](const fs::path& path, const std::string& fragment) {
    try {
      read_npy(path);
      ADD_FAILURE() << "no error for " << path;
    } catch (const Error& error) {
      const std::string what = error.what();
      EXPECT_NE(what.find(path.string()), std::string::npos) << what;
      EXPECT_NE(what.find(fragment), std::string::npos) << what;
    }
  };
  const fs::path truncated = dir / "truncated.npy";
  std::ofstream(truncated, std::ios::binary) << bytes.substr(0, bytes.size() - 7);
  expect_error(truncated, "truncated");
  const fs::path header_cut = dir / "header_cut.npy";
  std::ofstream(header_cut, std::ios::binary) << bytes.substr(0, 30);
  expect_error(header_cut, "truncated");
  const fs::path not_npy = dir / "not.npy";
  std::ofstream(not_npy, std::ios::binary) << "hello world, not numpy";
  expect_error(not_npy, "not a .npy");
  expect_error(dir / "missing.npy", "cannot open");

  // Same bytes with the descr replaced by complex64 ('<c8') and by a structured dtype.
  std::string complex_bytes = bytes;
  complex_bytes.replace(complex_bytes.find("<f4"), 3, "<c8");
  const fs::path complex_path = dir / "complex.npy";
  std::ofstream(complex_path, std::ios::binary) << complex_bytes;
  expect_error(complex_path, "unsupported .npy dtype '<c8'");
  std::string u4_bytes = bytes;
  u4_bytes.replace(u4_bytes.find("<f4"), 3, "<u4");
  const fs::path u4_path = dir / "u4.npy";
  std::ofstream(u4_path, std::ios::binary) << u4_bytes;
  expect_error(u4_path, "unsupported .npy dtype '<u4'");
  std::string bad_header = bytes;
  bad_header.replace(bad_header.find("'shape'"), 7, "'shope'");
  const fs::path bad_path = dir / "bad_header.npy";
  std::ofstream(bad_path, std::ios::binary) << bad_header;
  expect_error(bad_path, "malformed .npy header");

  EXPECT_THROW(write_npy(dir / "c.npy", at::ones({2}, at::kComplexFloat)), Error);
  fs::remove_all(dir);
}

// Found by tests/fuzz (npy target): a shape whose product overflows int64, or that needs more memory than the
// machine has, was allocated before the data was checked.
TEST(Npy, AShapeBeyondTheFileIsAnErrorBeforeAnyAllocation) {
  const fs::path dir = testing::make_temp_dir("npy_huge_shape");
  const fs::path good = dir / "good.npy";
  write_npy(good, at::ones({10, 10}, at::kFloat));
  for (const std::string shape : {"(281474976710656, 281474976710656)", "(70368744177664, 4)"}) {
    std::string bytes = read_bytes(good);
    const size_t at = bytes.find("(10, 10)");
    bytes.replace(at, 8, shape);
    bytes.erase(bytes.find('\n', at) - (shape.size() - 8), shape.size() - 8);  // keep the header length
    const fs::path path = dir / "huge.npy";
    std::ofstream(path, std::ios::binary) << bytes;
    try {
      read_npy(path);
      ADD_FAILURE() << "no error for shape " << shape;
    } catch (const Error& error) {
      const std::string what = error.what();
      EXPECT_NE(what.find(path.string()), std::string::npos) << what;
      EXPECT_NE(what.find("needs more data than the 400 bytes the file holds"), std::string::npos) << what;
    }
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace fslam::io
