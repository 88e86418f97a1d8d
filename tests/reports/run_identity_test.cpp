#include "reports/run_identity.h"

#include <gtest/gtest.h>

namespace cylpose::reports {
namespace {

TEST(FirstJsonDifference, NamesThePathOfTheFirstDifferenceInKeyOrder) {
  auto describe = [](const std::string& a, const std::string& b) {
    return FirstJsonDifference(a, b).Describe();
  };
  const std::string a = R"({"b": {"x": [1, 2, {"y": true}]}, "a": 1})";
  EXPECT_FALSE(FirstJsonDifference(a, a).differs);
  // Key order and spacing are not differences; 1 and 1.0 are the same number.
  EXPECT_EQ(describe(a, R"({"a":1.0,"b":{"x":[1,2,{"y":true}]}})"), "");
  EXPECT_EQ(describe(a, R"({"a": 1, "b": {"x": [1, 2, {"y": false}]}})"),
            "b.x[2].y is true, not false");
  // "a" comes before "b": the first difference in key order is named, not the last.
  EXPECT_EQ(describe(a, R"({"a": 2, "b": {"x": [1, 3]}})"), "a is 1, not 2");
  EXPECT_EQ(describe(a, R"({"a": 1, "b": {"x": [1, 2]}})"), R"(b.x[2] is {"y":true}, not nothing)");
  const JsonDifference added =
      FirstJsonDifference(a, R"({"a": 1, "b": {"x": [1, 2, {"y": true}]}, "c": "new"})");
  EXPECT_TRUE(added.differs);
  EXPECT_EQ(added.path, "c");
  EXPECT_EQ(added.here, "nothing");
  EXPECT_EQ(added.there, "\"new\"");
  EXPECT_FALSE(FirstJsonDifference("", "").differs);
  EXPECT_EQ(describe("{}", "not json"), "the run is \"{}\", not \"not json\"");
}

}  // namespace
}  // namespace cylpose::reports
