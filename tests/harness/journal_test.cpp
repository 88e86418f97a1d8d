#include "harness/journal.h"

#include <fstream>

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/files.h"
#include "tests/support/temp_dir.h"

namespace cylpose::harness {
namespace {
namespace fs = std::filesystem;

reports::ErrorRow Row(int frame, const std::string& method) {
  JointEstimate e;
  e.q_deg[0] = frame;
  e.status[0] = JointStatus::kMeasured;
  return reports::MakeErrorRow(frame, method, {frame + 0.5, 0, 0, 0, 0, 0}, e, 100, 0);
}

TEST(Journal, KeepsWholeFramesOfTheSameRunAndRefusesAnotherRun) {
  const fs::path dir = testing::TestDir();
  {
    Journal journal(dir, "{\"run\":1}", 2, false);
    EXPECT_TRUE(journal.finished().empty());
    journal.Append({Row(0, "a"), Row(0, "b")});
    journal.Append({Row(3, "a"), Row(3, "b")});
    journal.Append({Row(5, "a")});  // a frame cut short: one method of two
  }
  // A kill mid-line leaves a cut last line.
  std::ofstream(dir / ".resume" / "errors.csv", std::ios::app) << "7,a,1.0";
  {
    Journal resumed(dir, "{\"run\":1}", 2, true);
    ASSERT_EQ(resumed.finished().size(), 2u);
    EXPECT_EQ(resumed.finished().at(3).size(), 2u);
    EXPECT_EQ(resumed.finished().at(3)[1].method, "b");
    EXPECT_DOUBLE_EQ(resumed.finished().at(3)[0].truth_deg[0], 3.5);
    EXPECT_FALSE(resumed.finished().count(5));
  }
  EXPECT_THROW(Journal(dir, "{\"run\":2}", 2, true), InputError);
  // Without --resume the old journal is discarded.
  Journal fresh(dir, "{\"run\":2}", 2, false);
  EXPECT_TRUE(fresh.finished().empty());
  fresh.Remove();
  EXPECT_FALSE(fs::exists(dir / ".resume"));
}

}  // namespace
}  // namespace cylpose::harness
