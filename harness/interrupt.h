#pragma once
// SIGINT and SIGTERM ask a long command to stop between frames: the frame in hand is finished,
// the outputs are left whole, and the command exits with 128 + the signal (130, 143). A second
// signal ends the process at once (the default action, restored after the first).

namespace cylpose::harness {

void InstallInterruptHandlers();

// The signal received since InstallInterruptHandlers(), 0 if none.
int InterruptSignal();

}  // namespace cylpose::harness
