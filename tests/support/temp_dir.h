#pragma once
// A fresh, empty folder for the running test: ctest runs tests in parallel, so each gets its own.

#include <filesystem>
#include <string>

#include <gtest/gtest.h>

namespace cylpose::testing {

inline std::filesystem::path TestDir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "cylpose_tests" /
                                    (std::string(info->test_suite_name()) + "." + info->name());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

}  // namespace cylpose::testing
