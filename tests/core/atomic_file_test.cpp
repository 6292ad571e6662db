#include "toolframe/core/atomic_file.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "common/test_util.h"
#include "toolframe/core/error.h"

namespace toolframe {
namespace {
namespace fs = std::filesystem;

class AtomicFileTest : public ::testing::Test {
 protected:
  toolframe::testing::TempDir tmp_;
  const fs::path& dir_ = tmp_.path();
};

TEST_F(AtomicFileTest, WritesAndReplacesLeavingNoTemporary) {
  const fs::path p = dir_ / "out.json";
  WriteFileAtomic(p, "first");
  WriteFileAtomic(p, "second");
  EXPECT_EQ(ReadFileLimited(p, 100), "second");
  int files = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir_)) ++files;
  EXPECT_EQ(files, 1);
}

TEST_F(AtomicFileTest, FailureLeavesTheOldFileIntact) {
  const fs::path p = dir_ / "out.json";
  WriteFileAtomic(p, "old");
  fs::create_directories(dir_ / "blocked");
  // Renaming a file over a non-empty directory fails: the target must stay as it was.
  std::ofstream(dir_ / "blocked" / "x") << "x";
  EXPECT_THROW(WriteFileAtomic(dir_ / "blocked", "new"), InputError);
  EXPECT_EQ(ReadFileLimited(p, 100), "old");
  int files = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir_)) ++files;
  EXPECT_EQ(files, 2);  // out.json and blocked/, no temporary left behind
}

TEST_F(AtomicFileTest, MissingDirectoryIsAnInputError) {
  EXPECT_THROW(WriteFileAtomic(dir_ / "no" / "such" / "out.json", "x"), InputError);
}

TEST_F(AtomicFileTest, ReadRefusesOversizedAndMissingFiles) {
  const fs::path p = dir_ / "big";
  WriteFileAtomic(p, std::string(1000, 'x'));
  try {
    ReadFileLimited(p, 999);
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(e.reason().find("limit"), std::string::npos);
  }
  EXPECT_THROW(ReadFileLimited(dir_ / "absent", 10), InputError);
  EXPECT_THROW(ReadFileLimited(dir_, 10), InputError);  // a directory
}

}  // namespace
}  // namespace toolframe
