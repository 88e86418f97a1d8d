#include "reports/shard.h"

#include <gtest/gtest.h>

#include "core/error.h"

namespace cylpose::reports {
namespace {

TEST(Shard, ParsesIOverNAndRejectsTheRest) {
  const Shard s = ParseShard("2/5", "--shard");
  EXPECT_EQ(s.index, 2);
  EXPECT_EQ(s.count, 5);
  EXPECT_TRUE(s.Contains(7));
  EXPECT_FALSE(s.Contains(8));
  for (const char* bad : {"5/5", "-1/3", "1/0", "1", "1/2x", "a/b", ""}) {
    EXPECT_THROW(ParseShard(bad, "--shard"), InputError) << bad;
  }
}

}  // namespace
}  // namespace cylpose::reports
