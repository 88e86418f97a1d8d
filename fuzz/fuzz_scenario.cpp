// The scenario loader on arbitrary bytes: it must accept them or throw InputError, nothing
// else (no crash, no other exception, no hang). Seed corpus: scenarios/*.yaml.
#include <cstdint>

#include "core/error.h"
#include "fuzz/fuzz_support.h"
#include "scenarios/scenario.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, size_t size) {
  const auto path = cylpose::fuzz::WriteInput("scenario.yaml", data, size);
  try {
    const cylpose::scenarios::Scenario s = cylpose::scenarios::LoadScenario(path);
    (void)s.num_frames();
  } catch (const cylpose::InputError&) {
  }
  return 0;
}
