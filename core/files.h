#pragma once
// Writing output files so that a reader never sees half of one, and reading one whole.

#include <cstddef>
#include <filesystem>
#include <string>

namespace cylpose {

// Writes `text` to `path` atomically: a temporary file "<path>.tmp" in the same folder, then a
// rename. Throws std::runtime_error naming the file when it cannot be written.
void WriteFileAtomically(const std::filesystem::path& path, const std::string& text);

// Writes `size` bytes to `path` in one call (no temporary: for files inside a folder that is
// itself renamed into place once whole). Throws std::runtime_error "<path>: cannot write".
void WriteFileBytes(const std::filesystem::path& path, const void* data, size_t size);

// The file's bytes; empty when it cannot be read.
std::string ReadFileBytes(const std::filesystem::path& path);

}  // namespace cylpose
