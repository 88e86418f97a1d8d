#pragma once
// A fresh, empty folder for the running test: ctest runs tests in parallel, so each gets its own.
// The folder is named by the test and by the test binary's own path, so that two builds' suites
// (a release and a sanitizer build, or two clones) running at once never share one, while a
// run of the same binary finds, and clears, what its last run left.

#include <filesystem>
#include <functional>
#include <string>
#include <system_error>

#include <gtest/gtest.h>

namespace cylpose::testing {

inline std::filesystem::path TestDir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::error_code error;
  const std::string binary = std::filesystem::read_symlink("/proc/self/exe", error).string();
  const std::string build = std::to_string(std::hash<std::string>{}(binary) % 1000000007);
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "cylpose_tests" /
                                    build /
                                    (std::string(info->test_suite_name()) + "." + info->name());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

}  // namespace cylpose::testing
