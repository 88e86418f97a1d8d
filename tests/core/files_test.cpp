#include "core/files.h"

#include <fstream>

#include <gtest/gtest.h>

#include "tests/support/temp_dir.h"

namespace cylpose {
namespace {
namespace fs = std::filesystem;

TEST(WriteFileAtomically, ReplacesTheFileWholeAndLeavesNoTemporary) {
  const fs::path dir = testing::TestDir();
  const std::string binary("a\0b\n\xff", 5);
  WriteFileAtomically(dir / "f.bin", "old contents, longer than the new");
  WriteFileAtomically(dir / "f.bin", binary);
  EXPECT_EQ(ReadFileBytes(dir / "f.bin"), binary);
  EXPECT_FALSE(fs::exists(dir / "f.bin.tmp"));
}

TEST(WriteFileAtomically, NamesTheFileItCannotWrite) {
  const fs::path dir = testing::TestDir();
  try {
    WriteFileAtomically(dir / "no_such_folder" / "f.txt", "x");
    FAIL() << "wrote into a folder that does not exist";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("no_such_folder/f.txt"), std::string::npos) << e.what();
  }
}

TEST(ReadFileBytes, IsEmptyForAMissingFile) {
  EXPECT_EQ(ReadFileBytes(testing::TestDir() / "missing"), "");
}

}  // namespace
}  // namespace cylpose
