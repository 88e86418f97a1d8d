#pragma once
// Running the real cylpose binary from a test (CYLPOSE_BINARY is defined by tests/CMakeLists).

#include <sys/wait.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace cylpose::testing {

struct CommandResult {
  int exit_code;
  std::string err;
};

// Runs build/cylpose with `args` (a shell command line), stderr captured into `dir`.
inline CommandResult Cylpose(const std::string& args, const std::filesystem::path& dir) {
  const std::filesystem::path err = dir / "stderr.txt";
  const std::string command = std::string(CYLPOSE_BINARY) + " " + args + " 2> " + err.string();
  const int status = std::system(command.c_str());
  std::ifstream file(err);
  std::ostringstream text;
  text << file.rdbuf();
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, text.str()};
}

// A CSV file as rows of fields (a trailing comma gives an empty last field).
inline std::vector<std::vector<std::string>> ReadCsv(const std::filesystem::path& path) {
  std::ifstream file(path);
  std::vector<std::vector<std::string>> rows;
  std::string line;
  while (std::getline(file, line)) {
    std::vector<std::string> fields;
    std::stringstream s(line);
    std::string field;
    while (std::getline(s, field, ',')) fields.push_back(field);
    if (!line.empty() && line.back() == ',') fields.push_back("");
    rows.push_back(fields);
  }
  return rows;
}

// CSV rows without the column the header names "ms" (timing differs run to run).
inline std::vector<std::vector<std::string>> WithoutMs(std::vector<std::vector<std::string>> rows) {
  const size_t ms = std::find(rows[0].begin(), rows[0].end(), "ms") - rows[0].begin();
  for (auto& row : rows) row.erase(row.begin() + static_cast<long>(ms));
  return rows;
}

}  // namespace cylpose::testing
