// util::OptionTable read through io::Config: the YAML it writes is a schema io::Config accepts and reads back to the
// same values, constraints and rules name the full key, nested tables keep their prefix.
#include "fslam/util/option_table.h"

#include <gtest/gtest.h>

#include <limits>

#include "fslam/io/config.h"
#include "fslam/util/check.h"
#include "test_support.h"

namespace fslam::util {
namespace {

enum class Mode { kFast, kExact };

struct Inner {
  int64_t steps = 2;
  double damping = 1e-4;
};

struct Outer {
  int64_t count = 3;
  double scale = 0.1 + 0.2;  // no short decimal is exactly this
  bool enabled = true;
  std::string name = "true";  // a string YAML would read as a boolean when written plain
  std::filesystem::path file;
  std::vector<int64_t> sizes = {1, 2};
  std::vector<double> weights = {0.5};
  std::optional<std::array<double, 2>> point;
  Mode mode = Mode::kExact;
  Inner inner;
  Inner other;
};

const OptionTable<Inner>& inner_table() {
  static const OptionTable<Inner> table = [] {
    OptionTable<Inner> t;
    t.add("steps", &Inner::steps, "steps per call", at_least(1))
        .add("damping", &Inner::damping, "constant damping", at_least(0.0))
        .add_rule([](const Inner& o, const auto& key) {
          return o.steps > 10 && o.damping == 0 ? key("damping") + " must be > 0 above 10 steps" : std::string();
        });
    return t;
  }();
  return table;
}

const OptionTable<Outer>& outer_table() {
  static const OptionTable<Outer> table = [] {
    OptionTable<Outer> t;
    t.add("count", &Outer::count, "how many", in_range<int64_t>(0, 10))
        .add("scale", &Outer::scale, "a factor", greater_than(0.0))
        .add("enabled", &Outer::enabled, "on or off")
        .add("name", &Outer::name, "a name")
        .add("file", &Outer::file, "a path")
        .add("sizes", &Outer::sizes, "sizes", each(at_least<int64_t>(1)))
        .add("weights", &Outer::weights, "weights")
        .add("point", &Outer::point, "an optional point")
        .add_enum("mode", &Outer::mode, {{"fast", Mode::kFast}, {"exact", Mode::kExact}}, "fast | exact")
        .add_table("solver.inner", &Outer::inner, inner_table())
        .add_table("solver.other", &Outer::other, inner_table(), {"steps"});
    return t;
  }();
  return table;
}

using testing::error_of;

TEST(OptionTable, NumbersAreWrittenExactlyAndTypedAsNumbers) {
  EXPECT_EQ(option_text(1e-5), "1.0e-05");
  EXPECT_EQ(option_text(2.0), "2.0");
  EXPECT_EQ(option_text(0.1 + 0.2), "0.30000000000000004");
  EXPECT_EQ(option_text(int64_t{-1}), "-1");
  EXPECT_EQ(option_text(std::string("")), "\"\"");
  EXPECT_EQ(option_text(std::string("1.5")), "\"1.5\"");
  EXPECT_EQ(option_text(std::string("runs/train")), "runs/train");
}

TEST(OptionTable, TheDefaultsDocumentReadsBackAsTheDefaults) {
  const std::string yaml = outer_table().yaml();
  EXPECT_NE(yaml.find("solver:\n  inner:\n    steps: 2"), std::string::npos) << yaml;
  EXPECT_NE(yaml.find("# steps per call"), std::string::npos) << yaml;
  EXPECT_EQ(yaml.find("other:\n    damping"), std::string::npos) << yaml;  // only `steps` of solver.other
  const io::Config config(yaml, "defaults");
  const Outer read = outer_table().read(config);
  EXPECT_EQ(outer_table().yaml(read), yaml);
  EXPECT_EQ(read.scale, 0.1 + 0.2);
  EXPECT_EQ(read.name, "true");
  EXPECT_FALSE(read.point.has_value());
}

TEST(OptionTable, EveryValueSurvivesTheRoundTrip) {
  Outer o;
  o.count = 7;
  o.scale = 1e-7;
  o.enabled = false;
  o.name = "a b: c";
  o.file = "/tmp/x y.txt";
  o.sizes = {4, 8, 16};
  o.weights = {};
  o.point = std::array<double, 2>{1.25, -3.0};
  o.mode = Mode::kFast;
  o.inner.steps = 5;
  o.inner.damping = 0.0;
  o.other.steps = 9;
  io::Config config(outer_table().yaml(), "defaults");
  config.merge_yaml(outer_table().yaml(o), "values");
  const Outer read = outer_table().read(config);
  EXPECT_EQ(read.count, 7);
  EXPECT_EQ(read.scale, 1e-7);
  EXPECT_FALSE(read.enabled);
  EXPECT_EQ(read.name, "a b: c");
  EXPECT_EQ(read.file, "/tmp/x y.txt");
  EXPECT_EQ(read.sizes, std::vector<int64_t>({4, 8, 16}));
  EXPECT_TRUE(read.weights.empty());
  ASSERT_TRUE(read.point.has_value());
  EXPECT_EQ((*read.point)[1], -3.0);
  EXPECT_EQ(read.mode, Mode::kFast);
  EXPECT_EQ(read.inner.steps, 5);
  EXPECT_EQ(read.inner.damping, 0.0);
  EXPECT_EQ(read.other.steps, 9);
  EXPECT_EQ(read.other.damping, Inner{}.damping);  // not a key of the table: untouched
}

TEST(OptionTable, BrokenConstraintsAndRulesNameTheFullKey) {
  Outer o;
  o.count = 11;
  EXPECT_EQ(error_of([&] { outer_table().check(o, "cfg"); }), "cfg.count must be in [0, 10], got 11");
  o.count = 3;
  o.sizes = {2, 0};
  EXPECT_EQ(error_of([&] { outer_table().check(o); }), "sizes must be a list of values >= 1, got [2, 0]");
  o.sizes = {2};
  o.other.steps = 0;
  EXPECT_EQ(error_of([&] { outer_table().check(o); }), "solver.other.steps must be >= 1, got 0");
  o.other.steps = 1;
  o.scale = std::numeric_limits<double>::infinity();  // set in code: io::Config refuses it at the key
  EXPECT_EQ(error_of([&] { outer_table().check(o); }), "scale must be > 0.0, got inf");
  o.scale = 1.0;
  o.inner.steps = 11;
  o.inner.damping = 0.0;
  EXPECT_EQ(error_of([&] { outer_table().check(o); }), "solver.inner.damping must be > 0 above 10 steps");

  io::Config config(outer_table().yaml(), "defaults");
  config.apply_override("mode=slow");
  EXPECT_EQ(error_of([&] { outer_table().read(config); }), "config key 'mode' must be fast | exact, got 'slow'");
  io::Config negative(outer_table().yaml(), "defaults");
  negative.apply_override("solver.inner.steps=-2");
  EXPECT_EQ(error_of([&] { outer_table().read(negative); }), "solver.inner.steps must be >= 1, got -2");
  io::Config point(outer_table().yaml(), "defaults");
  point.apply_override("point=[1, 2, 3]");
  EXPECT_NE(error_of([&] { outer_table().read(point); }).find("'point' must be [] or 2 numbers"), std::string::npos);
}

TEST(OptionTable, DescribeListsEveryKeyWithTypeDefaultAndConstraint) {
  const std::vector<OptionDoc> docs = outer_table().describe();
  ASSERT_EQ(docs.size(), 12u);
  EXPECT_EQ(docs[0].key, "count");
  EXPECT_EQ(docs[0].type, "integer");
  EXPECT_EQ(docs[0].default_value, "3");
  EXPECT_EQ(docs[0].constraint, "in [0, 10]");
  EXPECT_EQ(docs[8].type, "fast | exact");
  EXPECT_EQ(docs[8].default_value, "exact");
  EXPECT_EQ(docs[7].type, "[] or 2 numbers");
  EXPECT_EQ(docs[11].key, "solver.other.steps");
  EXPECT_EQ(docs[11].constraint, ">= 1");
}

TEST(OptionTable, RenamedKeysKeepTheirFieldsConstraintDocAndRules) {
  OptionTable<Outer> t;
  t.add("count", &Outer::count, "how many")
      .add_renamed(&Outer::inner, inner_table(), {{"run.iterations", "steps"}})
      .add_renamed(&Outer::inner, inner_table(), {{"run.damping", "damping"}})
      .add_renamed_rules(&Outer::inner, inner_table(), {{"run.damping", "damping"}});
  const std::vector<OptionDoc> docs = t.describe();
  ASSERT_EQ(docs.size(), 3u);
  EXPECT_EQ(docs[1].key, "run.iterations");
  EXPECT_EQ(docs[1].constraint, ">= 1");
  EXPECT_EQ(docs[1].doc, "steps per call");
  EXPECT_EQ(docs[2].key, "run.damping");

  io::Config config(t.yaml(), "defaults");
  config.apply_override("run.iterations=12");
  EXPECT_EQ(t.read(config).inner.steps, 12);
  config.apply_override("run.damping=0.0");
  EXPECT_EQ(error_of([&] { t.read(config); }), "run.damping must be > 0 above 10 steps");
  Outer o;
  o.inner.steps = 0;
  EXPECT_EQ(error_of([&] { t.check(o); }), "run.iterations must be >= 1, got 0");
  EXPECT_NE(error_of([&] {
              t.add_renamed(&Outer::inner, inner_table(), {{"run.stride", "stride"}});
            }).find("'stride'"),
            std::string::npos);
}

TEST(OptionTable, IntervalsSayWhichEndsTheyInclude) {
  EXPECT_EQ(above_and_at_most(0.0, 1.0).text, "in (0.0, 1.0]");
  EXPECT_FALSE(above_and_at_most(0.0, 1.0)(0.0));
  EXPECT_TRUE(above_and_at_most(0.0, 1.0)(1.0));
  EXPECT_EQ(at_least_and_below(0.0, 1.0).text, "in [0.0, 1.0)");
  EXPECT_TRUE(at_least_and_below(0.0, 1.0)(0.0));
  EXPECT_FALSE(at_least_and_below(0.0, 1.0)(1.0));
  EXPECT_EQ(strictly_between(0.0, 1.0).text, "in (0.0, 1.0)");
  EXPECT_FALSE(strictly_between(0.0, 1.0)(0.0));
  EXPECT_FALSE(strictly_between(0.0, 1.0)(1.0));
  EXPECT_FALSE(strictly_between(0.0, 1.0)(std::numeric_limits<double>::quiet_NaN()));
  EXPECT_EQ(positive_multiple_of(8).text, "a positive multiple of 8");
  EXPECT_TRUE(positive_multiple_of(8)(int64_t{16}));
  EXPECT_FALSE(positive_multiple_of(8)(int64_t{12}));
  EXPECT_FALSE(positive_multiple_of(8)(int64_t{0}));
}

TEST(OptionTable, MistakesInATableAreErrors) {
  OptionTable<Inner> twice;
  twice.add("steps", &Inner::steps, "");
  EXPECT_NE(error_of([&] { twice.add("steps", &Inner::steps, ""); }).find("key 'steps' twice"), std::string::npos);
  OptionTable<Outer> missing;
  EXPECT_NE(error_of([&] { missing.add_table("solver", &Outer::inner, inner_table(), {"stride"}); }).find("'stride'"),
            std::string::npos);
  OptionTable<Outer> apart;
  apart.add("a.x", &Outer::count, "").add("b", &Outer::scale, "").add("a.y", &Outer::enabled, "");
  EXPECT_NE(error_of([&] { apart.yaml(); }).find("the keys of 'a' are not together"), std::string::npos);
}

}  // namespace
}  // namespace fslam::util
