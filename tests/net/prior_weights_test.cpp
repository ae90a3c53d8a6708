// tools/convert_foundationstereo.py and the C++ loader: an official-layout checkpoint with random values (written by
// the project's PyTorch) converts, loads, and every tensor arrives bit-identical; broken inputs give clear errors.
#include "fslam/net/prior/prior_weights.h"

#include <gtest/gtest.h>
#include <torch/serialize.h>

#include <cstdlib>
#include <fstream>
#include <iterator>
#include <sstream>

#include "fslam/net/prior/prior_branch.h"
#include "fslam/util/check.h"
#include "prior_test_support.h"
#include "test_support.h"

#ifndef FSLAM_SOURCE_DIR_DEFAULT
#define FSLAM_SOURCE_DIR_DEFAULT ""
#endif

namespace fslam {
namespace {

namespace fs = std::filesystem;
using net::prior::PriorBranch;

fs::path source_dir() {
  if (const char* env = std::getenv("FSLAM_SOURCE_DIR")) return env;
  return FSLAM_SOURCE_DIR_DEFAULT;
}

// Writes (1) an official-layout checkpoint {'model': OrderedDict, 'global_step', 'epoch'} with random values
// (aliases sharing storage, plus entries of other modules) and the state dict itself as the reference; (2) small
// broken checkpoints: one lacking an entry, one with a wrong shape (the converter stops at the first bad key, in
// the list's order, so the entries before it suffice). argv: keys, aliases, output directory, full | small
// (small: only the broken checkpoints).
constexpr const char* kMakeCheckpoints = R"(
import collections, os, sys, torch
keys_path, aliases_path, out, mode = sys.argv[1:5]
keys = []
for line in open(keys_path):
    line = line.rstrip('\n')
    if not line or line.startswith('#'): continue
    n, d, s = line.split('\t')
    keys.append((n, d, tuple(int(x) for x in s.split(',')) if s else ()))
aliases = dict(l.rstrip('\n').split('\t') for l in open(aliases_path) if l.strip() and not l.startswith('#'))
g = torch.Generator().manual_seed(7)
sd = collections.OrderedDict()
sd['update_block.encoder.convc1.weight'] = torch.randn(4, 3, generator=g)
for n, d, s in keys if mode == 'full' else keys[:40]:
    if n in aliases:
        sd[n] = sd[aliases[n]]
    elif d == 'int64':
        sd[n] = torch.randint(0, 10**6, s, dtype=torch.int64, generator=g)
    else:
        sd[n] = torch.randn(s, generator=g)
sd['cost_agg.conv1.0.conv.weight'] = torch.randn(2, 2, generator=g)
if mode == 'full':
    torch.save(dict(sd), os.path.join(out, 'ok_ref.pt'))
    torch.save({'model': sd, 'global_step': 1000, 'epoch': 3}, os.path.join(out, 'ok.pth'))
names = [n for n, _, _ in keys]
cut = names.index('cnet.layer1.1.conv2.bias')
missing = collections.OrderedDict((n, sd[n]) for n in names[:cut])
torch.save({'model': missing}, os.path.join(out, 'missing.pth'))
shape = collections.OrderedDict((n, sd[n]) for n in names[:names.index('cnet.conv1.bias')])
shape['cnet.conv1.weight'] = torch.randn(64, 3, 5, 5, generator=g)
torch.save({'model': shape}, os.path.join(out, 'shape.pth'))
)";

// Runs a command, returns its exit status; its output (stdout and stderr) goes to `log`.
int run_command(const std::string& command, const fs::path& log_path, std::string* log) {
  const int status = std::system((command + " > '" + log_path.string() + "' 2>&1").c_str());
  std::ifstream in(log_path);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (log != nullptr) *log = text;
  return status;
}

class PriorWeightsTest : public ::testing::Test {
 protected:
  // One Python run writes the checkpoints (and, with `full`, one converter run converts the good one).
  static void prepare(bool full) {
    python_ = testing::project_python();
    if (python_.empty()) return;
    converter_ = source_dir() / "tools" / "convert_foundationstereo.py";
    dir_ = testing::make_temp_dir("prior_weights");
    std::ofstream(dir_ / "make_checkpoints.py") << kMakeCheckpoints;
    const fs::path ref = testing::prior_reference_dir();
    made_ = run_command("'" + python_ + "' '" + (dir_ / "make_checkpoints.py").string() + "' '" +
                            (ref / "foundationstereo_vits_keys.txt").string() + "' '" +
                            (ref / "foundationstereo_vits_key_aliases.txt").string() + "' '" + dir_.string() + "' " +
                            (full ? "full" : "small"),
                        dir_ / "make.log", &make_log_);
    converted_ = 0;
    if (made_ == 0 && full) converted_ = convert("ok", &convert_log_);
  }
  static void TearDownTestSuite() {
    if (!dir_.empty()) fs::remove_all(dir_);  // some 500 MB of checkpoints
  }
  void SetUp() override {
    FSLAM_SKIP_WITHOUT_PRIOR_REFERENCE();
    if (python_.empty()) GTEST_SKIP() << "no Python with torch (set FSLAM_PYTHON)";
    ASSERT_TRUE(fs::exists(converter_)) << converter_;
    ASSERT_EQ(made_, 0) << make_log_;
    ASSERT_EQ(converted_, 0) << convert_log_;
  }
  static int convert(const std::string& stem, std::string* log) {
    return run_command("'" + python_ + "' '" + converter_.string() + "' --input '" + (dir_ / (stem + ".pth")).string() +
                           "' --output '" + (dir_ / (stem + "_prior.pt")).string() + "'",
                       dir_ / (stem + ".log"), log);
  }
  static std::string python_, make_log_, convert_log_;
  static fs::path converter_, dir_;
  static int made_, converted_;
};
std::string PriorWeightsTest::python_, PriorWeightsTest::make_log_, PriorWeightsTest::convert_log_;
fs::path PriorWeightsTest::converter_, PriorWeightsTest::dir_;
int PriorWeightsTest::made_ = -1, PriorWeightsTest::converted_ = -1;

// A full-size random checkpoint (some 160 MB): converted once, loaded, compared, then broken in memory and on disk.
class PriorWeightsRoundTrip : public PriorWeightsTest {
 protected:
  static void SetUpTestSuite() { prepare(true); }
};

// Small broken checkpoints for the converter's errors.
class PriorConverterErrors : public PriorWeightsTest {
 protected:
  static void SetUpTestSuite() { prepare(false); }
};

TEST_F(PriorWeightsRoundTrip, BitIdenticalAndLoaderErrors) {
  const auto file = net::prior::read_prior_weights(dir_ / "ok_prior.pt");
  EXPECT_EQ(file.size(), 751u - 20u);  // aliases written once
  EXPECT_FALSE(file.count("update_block.encoder.convc1.weight"));

  net::prior::PriorBranchOptions options;
  options.attention = true;
  PriorBranch branch(options);
  net::prior::load_prior_weights(branch, file);
  const auto reference = testing::load_tensor_dict(dir_ / "ok_ref.pt");
  size_t compared = 0;
  auto check = [&](const std::string& name, const at::Tensor& t) {
    auto it = reference.find(name);
    ASSERT_NE(it, reference.end()) << name;
    EXPECT_EQ(t.scalar_type(), it->second.scalar_type()) << name;
    EXPECT_TRUE(t.equal(it->second)) << name;  // exact equality, bit for bit
    ++compared;
  };
  for (const auto& p : branch.named_parameters()) check(p.key(), p.value());
  for (const auto& b : branch.named_buffers()) check(b.key(), b.value());
  EXPECT_EQ(compared, 751u);

  // Without attention the cam/sam entries of the file are ignored.
  PriorBranch plain;
  EXPECT_NO_THROW(net::prior::load_prior_weights(plain, file));
  EXPECT_TRUE(
      plain.named_parameters()["cnet.layer2.0.downsample.1.weight"].equal(reference.at("cnet.layer2.0.norm3.weight")));

  // Loader errors name the key or the file.
  auto weights = file;
  auto expect_error = [&](const std::map<std::string, at::Tensor>& w, const std::string& needle) {
    try {
      net::prior::load_prior_weights(branch, w);
      ADD_FAILURE() << "no error for " << needle;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  auto missing = weights;
  missing.erase("feature.conv4.1.conv2.bias");
  expect_error(missing, "missing entry 'feature.conv4.1.conv2.bias'");
  auto wrong = weights;
  wrong["cnet.conv1.weight"] = at::zeros({64, 3, 5, 5});
  expect_error(wrong, "'cnet.conv1.weight' has shape");
  auto extra = weights;
  extra["feature.bogus.weight"] = at::zeros({1});
  expect_error(extra, "unexpected entry 'feature.bogus.weight'");

  // A truncated file, a missing file, and a torch file without the format marker.
  const fs::path truncated = dir_ / "truncated_prior.pt";
  fs::copy_file(dir_ / "ok_prior.pt", truncated, fs::copy_options::overwrite_existing);
  fs::resize_file(truncated, fs::file_size(truncated) / 3);
  try {
    net::prior::read_prior_weights(truncated);
    ADD_FAILURE() << "truncated file accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("truncated_prior.pt"), std::string::npos) << e.what();
  }
  EXPECT_THROW(net::prior::read_prior_weights(dir_ / "does_not_exist.pt"), Error);
  try {
    net::prior::read_prior_weights(dir_ / "ok_ref.pt");
    ADD_FAILURE() << "file without format accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("format"), std::string::npos) << e.what();
  }
}

TEST_F(PriorConverterErrors, NameTheKeyOrFile) {
  std::string log;
  EXPECT_NE(convert("missing", &log), 0);
  EXPECT_NE(log.find("lacks the entry 'cnet.layer1.1.conv2.bias'"), std::string::npos) << log;
  EXPECT_NE(convert("shape", &log), 0);
  EXPECT_NE(log.find("'cnet.conv1.weight' has shape (64, 3, 5, 5), expected (64, 3, 7, 7)"), std::string::npos) << log;
  // A truncated checkpoint.
  fs::copy_file(dir_ / "missing.pth", dir_ / "trunc.pth", fs::copy_options::overwrite_existing);
  fs::resize_file(dir_ / "trunc.pth", fs::file_size(dir_ / "trunc.pth") / 2);
  EXPECT_NE(convert("trunc", &log), 0);
  EXPECT_NE(log.find("trunc.pth"), std::string::npos) << log;
  EXPECT_NE(log.find("truncated"), std::string::npos) << log;
  EXPECT_NE(convert("does_not_exist", &log), 0);
  EXPECT_NE(log.find("does_not_exist.pth' does not exist"), std::string::npos) << log;
}

// Found by tests/fuzz (prior_weights): torch::jit::pickle_load's in-memory reader did not bound its reads, so an
// archive whose central directory lies beyond the data overflowed the buffer; the file is now read through
// LibTorch's file reader, and the archive is an error naming it.
TEST(PriorWeightsFile, AnArchiveWhoseDirectoryLiesBeyondTheDataIsAnError) {
  c10::impl::GenericDict entries(c10::StringType::get(), c10::AnyType::get());
  entries.insert("__format__", std::string(net::prior::kPriorWeightFormat));
  entries.insert("feature.stem.weight", at::ones({64}));
  std::vector<char> bytes = torch::pickle_save(c10::IValue(entries));
  const fs::path dir = testing::make_temp_dir("prior_cut_archive");
  const fs::path whole = dir / "whole.pt";
  std::ofstream(whole, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  EXPECT_EQ(net::prior::read_prior_weights(whole).size(), 1u);
  bytes.erase(bytes.begin() + 64, bytes.begin() + 264);  // the directory's recorded offset now reaches past the end
  const fs::path cut = dir / "cut.pt";
  std::ofstream(cut, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  try {
    net::prior::read_prior_weights(cut);
    ADD_FAILURE() << "no error for " << cut;
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find(cut.string()), std::string::npos) << error.what();
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace fslam
