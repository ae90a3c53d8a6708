#include "fslam/base/json_value.h"

#include <gtest/gtest.h>

#include "fslam/util/check.h"

namespace fslam::base {
namespace {

TEST(JsonValue, ReadsNestedValuesAndNamesTheFirstError) {
  const JsonValue v = parse_json(R"( {"a": [1, -2.5e1, "x\"y\u0041"], "b": true, "c": null, "d": {"e": false}} )");
  ASSERT_EQ(v.at("a").array.size(), 3u);
  EXPECT_EQ(v.at("a").array[1].as_number(), -25.0);
  EXPECT_EQ(v.at("a").array[2].as_string(), "x\"yA");
  EXPECT_TRUE(v.at("b").boolean);
  EXPECT_EQ(v.at("c").type, JsonValue::Type::kNull);
  EXPECT_FALSE(v.at("d").at("e").boolean);
  EXPECT_TRUE(v.has("d"));
  EXPECT_FALSE(v.has("z"));
  EXPECT_THROW(v.at("z"), Error);
  EXPECT_THROW(v.at("b").as_number("b"), Error);
  try {
    parse_json(R"({"a": [1, 2,]})", "t.json");
    ADD_FAILURE() << "a trailing comma was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("t.json: malformed JSON at byte 12"), std::string::npos) << e.what();
  }
  EXPECT_THROW(parse_json(R"({"a": 1} x)"), Error);
  EXPECT_THROW(parse_json(R"("open)"), Error);
}

}  // namespace
}  // namespace fslam::base
