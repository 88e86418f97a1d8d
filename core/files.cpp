#include "core/files.h"

#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace cylpose {

void WriteFileAtomically(const std::filesystem::path& path, const std::string& text) {
  const std::filesystem::path temp = path.string() + ".tmp";
  {
    std::ofstream file(temp, std::ios::binary | std::ios::trunc);
    file << text;
    file.flush();
    if (!file) throw std::runtime_error(temp.string() + ": cannot write");
  }
  std::filesystem::rename(temp, path);
}

void WriteFileBytes(const std::filesystem::path& path, const void* data, size_t size) {
  std::FILE* file = std::fopen(path.c_str(), "wb");
  bool ok = file != nullptr && std::fwrite(data, 1, size, file) == size;
  if (file != nullptr) ok = std::fclose(file) == 0 && ok;
  if (!ok) throw std::runtime_error(path.string() + ": cannot write");
}

std::string ReadFileBytes(const std::filesystem::path& path) {
  std::ifstream file(path, std::ios::binary);
  std::ostringstream text;
  text << file.rdbuf();
  return text.str();
}

}  // namespace cylpose
