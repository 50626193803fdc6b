// core/atomic_file: whole replacement or nothing, no temp file left behind,
// and errors that name the file.
#include "core/atomic_file.h"

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

namespace mtq {
namespace {

namespace fs = std::filesystem;

std::string Slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

class AtomicFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("mtq_atomic_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  // Every file of the directory, so a leftover temp file shows.
  std::vector<std::string> Files() const {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(dir_)) names.push_back(e.path().filename());
    return names;
  }
  fs::path dir_;
};

TEST_F(AtomicFileTest, WritesThePartsInOrderAndReplacesTheOldFile) {
  const std::string path = (dir_ / "state").string();
  const std::string binary("\0\1\2", 3);
  ASSERT_EQ(WriteFileAtomically(path, {"head|", binary, "|tail"}), "");
  EXPECT_EQ(Slurp(path), "head|" + binary + "|tail");
  ASSERT_EQ(WriteFileAtomically(path, {"new"}, Durability::kKillSafe), "");
  EXPECT_EQ(Slurp(path), "new");
  ASSERT_EQ(WriteFileAtomically(path, {}), "");
  EXPECT_EQ(Slurp(path), "");
  EXPECT_EQ(Files(), std::vector<std::string>{"state"});
}

TEST_F(AtomicFileTest, AFailedRenameLeavesTheOldFileAndNoTempFile) {
  // A directory in the way: the temp file is written, the rename fails.
  const fs::path path = dir_ / "taken";
  fs::create_directories(path / "child");
  const std::string error = WriteFileAtomically(path.string(), {"data"});
  EXPECT_NE(error.find("rename " + path.string() + ".tmp."), std::string::npos) << error;
  EXPECT_NE(error.find(" to " + path.string() + ": "), std::string::npos) << error;
  EXPECT_TRUE(fs::is_directory(path / "child"));
  EXPECT_EQ(Files(), std::vector<std::string>{"taken"});
}

TEST_F(AtomicFileTest, AMissingDirectoryIsAnErrorNamingTheTempFile) {
  const std::string path = (dir_ / "no" / "such" / "file").string();
  const std::string error = WriteFileAtomically(path, {"data"});
  EXPECT_EQ(error.rfind("create " + path + ".tmp.", 0), 0u) << error;
  EXPECT_NE(error.find("No such file or directory"), std::string::npos) << error;
  EXPECT_FALSE(fs::exists(path));
}

TEST_F(AtomicFileTest, AbandonedTempFilesOfDeadWritersAreRemoved) {
  const pid_t child = ::fork();
  if (child == 0) ::_exit(0);
  ASSERT_GT(child, 0);
  ASSERT_EQ(::waitpid(child, nullptr, 0), child);  // reaped: the pid names no process now
  const std::string dead = "ckpt.bin.tmp." + std::to_string(child);
  const std::string mine = "state.tmp." + std::to_string(::getpid());
  for (const std::string& name : {dead, mine, std::string("init.tmp.1"),
                                  std::string("notes.tmp.abc"), std::string("wal-1.seg")}) {
    std::ofstream(dir_ / name) << "x";
  }
  EXPECT_EQ(RemoveAbandonedTempFiles(dir_.string()), 1);
  auto names = Files();
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"init.tmp.1", "notes.tmp.abc", mine, "wal-1.seg"}));
  EXPECT_EQ(RemoveAbandonedTempFiles((dir_ / "missing").string()), 0);
}

}  // namespace
}  // namespace mtq
