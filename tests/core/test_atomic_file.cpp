#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <fstream>

#include "teach/core/atomic_file.h"
#include "teach/core/error.h"
#include "test_util.h"

namespace fs = std::filesystem;
using teach::test::read_text;
using teach::test::TempDir;
using teach::test::write_text;

namespace {

size_t entries(const fs::path& dir) {
  size_t n = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++n;
  return n;
}

// The pid of a process that has exited (and been reaped), so no process has it right now.
pid_t dead_pid() {
  const pid_t pid = ::fork();
  if (pid == 0) ::_exit(0);
  int st = 0;
  ::waitpid(pid, &st, 0);
  return pid;
}

}  // namespace

TEST(AtomicFile, WritesAndReplaces) {
  TempDir dir;
  teach::write_file_atomic(dir / "a.txt", "first");
  EXPECT_EQ(read_text(dir / "a.txt"), "first");
  teach::write_file_atomic(dir / "a.txt", "second");
  EXPECT_EQ(read_text(dir / "a.txt"), "second");
  EXPECT_EQ(entries(dir.path()), 1u);  // no temp file left
}

TEST(AtomicFile, AFailedFillKeepsThePreviousFileAndRemovesItsTemp) {
  TempDir dir;
  write_text(dir / "a.txt", "old");
  EXPECT_THROW(teach::write_file_atomic_via(dir / "a.txt",
                                            [](const fs::path& tmp) {
                                              write_text(tmp, "half");
                                              throw teach::Error("fill failed");
                                            }),
               teach::Error);
  EXPECT_EQ(read_text(dir / "a.txt"), "old");
  EXPECT_EQ(entries(dir.path()), 1u);
}

TEST(AtomicFile, TempNameIsHiddenInTheSameFolder) {
  const auto tmp = teach::temp_path_for("/x/y/model.pt");
  EXPECT_EQ(tmp.parent_path(), fs::path("/x/y"));
  const std::string prefix = ".model.pt.tmp." + std::to_string(::getpid()) + ".";
  EXPECT_EQ(tmp.filename().string().rfind(prefix, 0), 0u) << tmp;
}

TEST(AtomicFile, NextWriteRemovesTheTempsOfDeadWritersOnly) {
  TempDir dir;
  const pid_t dead = dead_pid();
  const auto stale = dir / (".a.txt.tmp." + std::to_string(dead) + ".0");
  const auto live = dir / (".a.txt.tmp." + std::to_string(::getppid()) + ".3");  // our parent is alive
  const auto other = dir / (".b.txt.tmp." + std::to_string(dead) + ".0");        // another target's
  const auto unrelated = dir / ".a.txt.tmp.notes";
  for (const auto& p : {stale, live, other, unrelated}) write_text(p, "partial");
  teach::write_file_atomic(dir / "a.txt", "new");
  EXPECT_EQ(read_text(dir / "a.txt"), "new");
  EXPECT_FALSE(fs::exists(stale));
  EXPECT_TRUE(fs::exists(live));
  EXPECT_TRUE(fs::exists(other));
  EXPECT_TRUE(fs::exists(unrelated));
  EXPECT_EQ(teach::remove_stale_temps(dir / "b.txt"), 1);
  EXPECT_FALSE(fs::exists(other));
}

TEST(AtomicFile, RefusesADirectoryPath) {
  TempDir dir;
  EXPECT_THROW(teach::write_file_atomic(dir.path() / "", "x"), teach::Error);
}
