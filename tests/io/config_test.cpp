#include "fslam/io/config.h"

#include <gtest/gtest.h>

#include <fstream>

#include "fslam/util/check.h"
#include "test_support.h"

namespace fslam::io {
namespace {

const char* kDefaults = R"(
model:
  prior: foundationstereo
  iterations: 15
  lr: 3.5e-4
  use_cam: false
  levels: [1, 2, 3]
  names: [a, b]
data:
  root: ~
)";

using testing::error_of;

std::filesystem::path write_text(const std::filesystem::path& path, const std::string& text) {
  std::ofstream(path) << text;
  return path;
}

TEST(Config, DefaultsAreReadable) {
  const Config config(kDefaults, "test defaults");
  EXPECT_EQ(config.get_string("model.prior"), "foundationstereo");
  EXPECT_EQ(config.get_int("model.iterations"), 15);
  EXPECT_DOUBLE_EQ(config.get_double("model.lr"), 3.5e-4);
  EXPECT_FALSE(config.get_bool("model.use_cam"));
  EXPECT_EQ(config.get_ints("model.levels"), (std::vector<int64_t>{1, 2, 3}));
  EXPECT_EQ(config.get_string("data.root"), "");
  EXPECT_EQ(config.keys("model").size(), 6u);
}

TEST(Config, FileThenOverridesWin) {
  const auto dir = testing::make_temp_dir("config");
  Config config(kDefaults, "test defaults");
  config.merge_file(write_text(dir / "a.yaml", "model:\n  iterations: 7\ndata:\n  root: /data\n"));
  config.apply_overrides({"model.lr=1e-3", "model.levels=[4, 5]", "model.prior=none"});
  EXPECT_EQ(config.get_int("model.iterations"), 7);
  EXPECT_EQ(config.get_string("data.root"), "/data");
  EXPECT_DOUBLE_EQ(config.get_double("model.lr"), 1e-3);
  EXPECT_EQ(config.get_ints("model.levels"), (std::vector<int64_t>{4, 5}));
  EXPECT_EQ(config.get_string("model.prior"), "none");
  EXPECT_FALSE(config.get_bool("model.use_cam"));  // untouched keys keep their defaults
}

TEST(Config, IntegerIsAcceptedWhereANumberIsExpected) {
  Config config(kDefaults, "test defaults");
  config.apply_override("model.lr=1");
  EXPECT_DOUBLE_EQ(config.get_double("model.lr"), 1.0);
}

TEST(Config, UnknownKeysAreRejectedWithTheirName) {
  const auto dir = testing::make_temp_dir("config");
  Config config(kDefaults, "test defaults");
  const auto path = write_text(dir / "bad.yaml", "model:\n  iteration: 7\n");
  const std::string message = error_of([&] { config.merge_file(path); });
  EXPECT_NE(message.find("model.iteration"), std::string::npos) << message;
  EXPECT_NE(message.find("bad.yaml"), std::string::npos) << message;
  const std::string top = error_of([&] { config.apply_override("trainer.steps=3"); });
  EXPECT_NE(top.find("trainer"), std::string::npos) << top;
  EXPECT_NE(top.find("command line"), std::string::npos) << top;
}

TEST(Config, WrongTypesAreRejectedWithTheKey) {
  Config config(kDefaults, "test defaults");
  const std::string message = error_of([&] { config.apply_override("model.iterations=fast"); });
  EXPECT_NE(message.find("model.iterations"), std::string::npos) << message;
  EXPECT_NE(message.find("integer"), std::string::npos) << message;
  EXPECT_THROW(config.apply_override("model.iterations=1.5"), fslam::Error);
  EXPECT_THROW(config.apply_override("model.use_cam=maybe"), fslam::Error);
  EXPECT_THROW(config.apply_override("model.levels=3"), fslam::Error);
  EXPECT_THROW(config.apply_override("model=3"), fslam::Error);
  EXPECT_THROW(config.apply_override("model.levels=[1, x]"), fslam::Error);
}

TEST(Config, NonFiniteNumbersAreRejectedWithTheKey) {
  for (const std::string value : {".inf", "-.inf", ".nan"}) {
    Config config(kDefaults, "test defaults");
    config.apply_override("model.lr=" + value);
    const std::string message = error_of([&] { config.get_double("model.lr"); });
    EXPECT_NE(message.find("'model.lr' must be a finite number"), std::string::npos) << value << ": " << message;
  }
  Config config(kDefaults, "test defaults");
  EXPECT_THROW(config.apply_override("model.lr=1e400"), fslam::Error);  // out of range as a double
}

TEST(Config, MalformedYamlNamesFileAndLine) {
  const auto dir = testing::make_temp_dir("config");
  Config config(kDefaults, "test defaults");
  const auto path = write_text(dir / "broken.yaml", "model:\n  iterations: 7\n  lr: [1, 2\n");
  const std::string message = error_of([&] { config.merge_file(path); });
  EXPECT_NE(message.find("broken.yaml"), std::string::npos) << message;
  EXPECT_NE(message.find("line"), std::string::npos) << message;
}

// A key that is a map or a list ("? [a]: 1") threw yaml-cpp's bare "bad conversion" (tests/fuzz, config target).
TEST(Config, AKeyThatIsNotANameIsRejectedWithTheOrigin) {
  Config config(kDefaults, "test defaults");
  const std::string message = error_of([&] { config.merge_yaml("model:\n  ? [a, b]\n  : 3\n", "text 'complex'"); });
  EXPECT_NE(message.find("text 'complex'"), std::string::npos) << message;
  EXPECT_NE(message.find("line 2"), std::string::npos) << message;
}

TEST(Config, MissingFileIsNamed) {
  Config config(kDefaults, "test defaults");
  const std::string message = error_of([&] { config.merge_file("/nonexistent/x.yaml"); });
  EXPECT_NE(message.find("/nonexistent/x.yaml"), std::string::npos) << message;
}

TEST(Config, MalformedOverrides) {
  Config config(kDefaults, "test defaults");
  EXPECT_THROW(config.apply_override("model.iterations"), fslam::Error);
  EXPECT_THROW(config.apply_override("=3"), fslam::Error);
  EXPECT_THROW(config.apply_override("model..iterations=3"), fslam::Error);
}

TEST(Config, MissingKeyOnReadIsNamed) {
  const Config config(kDefaults, "test defaults");
  const std::string message = error_of([&] { config.get_int("model.nothing"); });
  EXPECT_NE(message.find("model.nothing"), std::string::npos) << message;
  EXPECT_THROW(config.get_int("model.prior"), fslam::Error);
}

TEST(Config, WrittenConfigReloadsToTheSameValues) {
  const auto dir = testing::make_temp_dir("config");
  Config config(kDefaults, "test defaults");
  config.apply_overrides({"model.iterations=9", "model.names=[x, y, z]"});
  config.write(dir / "resolved.yaml");
  Config reloaded(kDefaults, "test defaults");
  reloaded.merge_file(dir / "resolved.yaml");
  EXPECT_EQ(reloaded.dump(), config.dump());
  EXPECT_EQ(reloaded.get_strings("model.names"), (std::vector<std::string>{"x", "y", "z"}));
}

TEST(Config, CopiesAreIndependent) {
  Config a(kDefaults, "test defaults");
  Config b = a;
  b.apply_override("model.iterations=1");
  EXPECT_EQ(a.get_int("model.iterations"), 15);
  a = b;
  EXPECT_EQ(a.get_int("model.iterations"), 1);
}

}  // namespace
}  // namespace fslam::io
