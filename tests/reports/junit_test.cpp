#include "reports/junit.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace cylpose::reports {
namespace {
using ::testing::HasSubstr;

TEST(JUnit, EachGateIsATestCaseAndAFailedOneAFailureWithItsLine) {
  GateResult pass{{"q1 accuracy", "proposed", "q1.mae_deg", "<=", 1.0, {}}, 0.25, 60, true};
  GateResult fail{
      {"speed <fast>", "proposed", "speedup", ">=", 5, "proposed/pcl_reference"}, 3.5, 20, false};
  GateResult none{{"nothing", "model_fit", "all.mae_deg", "<=", 1, {}}, kNaN, 0, false};
  const std::string xml = JUnitXml("smoke & co", {pass, fail, none});
  EXPECT_THAT(xml, HasSubstr("<testsuite name=\"smoke &amp; co\" tests=\"3\" failures=\"2\""));
  EXPECT_THAT(xml, HasSubstr("<testcase classname=\"smoke &amp; co.proposed\" "
                             "name=\"q1 accuracy\">"));
  EXPECT_THAT(xml, HasSubstr("<property name=\"value\" value=\"0.25\"/>"));
  EXPECT_THAT(xml, HasSubstr("<property name=\"op\" value=\"&lt;=\"/>"));
  EXPECT_THAT(xml, HasSubstr("name=\"speed &lt;fast&gt;\""));
  EXPECT_THAT(xml, HasSubstr("<property name=\"speedup_vs\" value=\"proposed/pcl_reference\"/>"));
  EXPECT_THAT(xml, HasSubstr("<failure message=\"FAIL speed &lt;fast&gt;: proposed speedup vs "
                             "proposed/pcl_reference = 3.5 &gt;= 5\""));
  EXPECT_THAT(xml, HasSubstr("<property name=\"value\" value=\"none\"/>"));
  // One failure element per failed gate, none for the passed one.
  size_t failures = 0;
  for (size_t at = xml.find("<failure"); at != std::string::npos; at = xml.find("<failure", at + 1))
    ++failures;
  EXPECT_EQ(failures, 2u);
}

}  // namespace
}  // namespace cylpose::reports
