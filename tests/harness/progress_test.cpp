#include "harness/progress.h"

#include <gtest/gtest.h>

namespace cylpose::harness {
namespace {

// Under ctest stderr is a pipe or file, as in CI: progress must print nothing there.
TEST(Progress, IsSilentWhenStderrIsNotATerminal) {
  ::testing::internal::CaptureStderr();
  {
    const Progress progress(10);
    progress.Update(3);
    progress.Update(10);
  }
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "");
}

}  // namespace
}  // namespace cylpose::harness
