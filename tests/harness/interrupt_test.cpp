#include "harness/interrupt.h"

#include <csignal>

#include <gtest/gtest.h>

namespace cylpose::harness {
namespace {

// The first SIGTERM is recorded (the run stops between frames) instead of ending the process.
// Last in this binary's order would not matter: nothing else here reads the signal.
TEST(Interrupt, TheFirstSignalIsRecordedNotFatal) {
  InstallInterruptHandlers();
  EXPECT_EQ(InterruptSignal(), 0);
  std::raise(SIGTERM);
  EXPECT_EQ(InterruptSignal(), SIGTERM);
  // SA_RESETHAND: the second would take the default action; put a handler back for the rest of
  // the binary's tests, and leave no signal recorded (an occlusion plan stops at one: a later
  // test in this process would see an unfinished plan).
  InstallInterruptHandlers();
  EXPECT_EQ(InterruptSignal(), 0);
}

}  // namespace
}  // namespace cylpose::harness
