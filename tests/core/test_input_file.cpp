#include "teach/core/input_file.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <thread>

#include "errors.h"
#include "teach/core/mapped_file.h"
#include "test_util.h"

namespace fs = std::filesystem;
using namespace std::string_literals;
using teach::InputKind;
using teach::read_input;
using teach::test::error_of;
using teach::test::TempDir;
using teach::test::write_text;

namespace {

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

// Standard input replaced by the read end of a pipe for the life of the object.
struct PipeAsStdin {
  int saved = ::dup(STDIN_FILENO);
  int fds[2] = {-1, -1};
  PipeAsStdin() {
    EXPECT_EQ(::pipe(fds), 0);
    ::dup2(fds[0], STDIN_FILENO);
    ::close(fds[0]);
  }
  void write_all(const std::string& s) const {
    for (size_t done = 0; done < s.size();) {
      const ssize_t n = ::write(fds[1], s.data() + done, s.size() - done);
      if (n <= 0) return;  // the reader stopped early
      done += size_t(n);
    }
  }
  void close_writer() {
    if (fds[1] >= 0) ::close(fds[1]);
    fds[1] = -1;
  }
  ~PipeAsStdin() {
    close_writer();
    ::dup2(saved, STDIN_FILENO);
    ::close(saved);
  }
};

}  // namespace

TEST(InputFile, ReadsARegularFileWhole) {
  TempDir dir;
  write_text(dir / "a.txt", "walk # 2\ncaf\xc3\xa9 \xe2\x9c\x93 \xf0\x9f\x98\x80 # 1\n");
  EXPECT_EQ(read_input(dir / "a.txt", InputKind::prompts), "walk # 2\ncaf\xc3\xa9 \xe2\x9c\x93 \xf0\x9f\x98\x80 # 1\n");
  write_text(dir / "empty.txt", "");
  EXPECT_EQ(read_input(dir / "empty.txt", InputKind::prompts), "");
}

TEST(InputFile, RefusesWhatIsNotARegularFile) {
  TempDir dir;
  // A FIFO without a writer: a blocking open would wait for ever.
  ASSERT_EQ(::mkfifo((dir / "fifo").c_str(), 0600), 0);
  EXPECT_EQ(error_of([&] { read_input(dir / "fifo", InputKind::prompts); }),
            "prompt file " + (dir / "fifo").string() + ": a FIFO, not a regular file");
  // With a writer that never writes: a read would wait for ever.
  const int w = ::open((dir / "fifo").c_str(), O_RDWR);
  ASSERT_GE(w, 0);
  EXPECT_TRUE(contains(error_of([&] { read_input(dir / "fifo", InputKind::config); }), "a FIFO, not a regular file"));
  ::close(w);
  EXPECT_EQ(error_of([&] { read_input("/dev/zero", InputKind::bvh); }),
            "BVH file /dev/zero: a character device, not a regular file");
  EXPECT_TRUE(
      contains(error_of([&] { read_input(dir.path(), InputKind::rig_map); }), "a directory, not a regular file"));
  EXPECT_TRUE(contains(error_of([&] { teach::MappedFile::open("/dev/zero", InputKind::model); }),
                       "model file /dev/zero: a character device"));
  EXPECT_TRUE(contains(error_of([&] { teach::check_input_file(dir / "fifo", InputKind::numpy); }), "a FIFO"));
  EXPECT_EQ(error_of([&] { read_input(dir / "none.txt", InputKind::prompts); }),
            "prompt file " + (dir / "none.txt").string() + ": cannot open (No such file or directory)");
}

TEST(InputFile, ChecksTheSizeBeforeReading) {
  TempDir dir;
  // Sparse: 4 GiB claimed, nothing allocated; the limit stops it before a byte is read.
  {
    const int fd = ::open((dir / "big").c_str(), O_CREAT | O_WRONLY, 0600);
    ASSERT_GE(fd, 0);
    ASSERT_EQ(::ftruncate(fd, off_t(4) << 30), 0);
    ::close(fd);
  }
  EXPECT_EQ(error_of([&] { read_input(dir / "big", InputKind::prompts); }),
            "prompt file " + (dir / "big").string() + ": 4294967296 bytes, over the 4 MiB limit for a prompt file");
  EXPECT_TRUE(contains(error_of([&] { teach::MappedFile::open(dir / "big", InputKind::model); }),
                       "over the 2 GiB limit for a model file"));
  // Exactly at the limit is accepted.
  write_text(dir / "limit.tsv", std::string(4 << 20, 'a'));
  EXPECT_EQ(read_input(dir / "limit.tsv", InputKind::statistics).size(), size_t(4) << 20);
  write_text(dir / "over.tsv", std::string((4 << 20) + 1, 'a'));
  EXPECT_TRUE(contains(error_of([&] { read_input(dir / "over.tsv", InputKind::statistics); }), "4194305 bytes, over"));
}

TEST(InputFile, TextStopsAtTheFirstBadByteWithItsLine) {
  TempDir dir;
  auto err = [&](const std::string& content) {
    write_text(dir / "t.txt", content);
    return error_of([&] { read_input(dir / "t.txt", InputKind::prompts); });
  };
  const std::string at = "prompt file " + (dir / "t.txt").string() + ": ";
  EXPECT_EQ(err("walk # 2\nrun # 1\nju\0mp # 1\n"s), at + "line 3: a NUL byte (not a text file?)");
  EXPECT_EQ(err("walk # 2\n\xff # 1\n"), at + "line 2: invalid UTF-8 (byte 0xff; not a text file?)");
  EXPECT_TRUE(contains(err("\xc0\x80"), "line 1: invalid UTF-8 (byte 0xc0"));       // overlong NUL
  EXPECT_TRUE(contains(err("a\xed\xa0\x80"), "line 1: invalid UTF-8 (byte 0xed"));  // a UTF-16 surrogate
  EXPECT_TRUE(contains(err("\xf4\x90\x80\x80"), "invalid UTF-8 (byte 0xf4"));       // beyond U+10FFFF
  EXPECT_TRUE(contains(err("ok\n\xe2\x9c"), "line 2: invalid UTF-8 (byte 0xe2"));   // cut off by the end
  EXPECT_TRUE(contains(err("\x80"), "invalid UTF-8 (byte 0x80"));                   // a lone continuation
  // A character split across the 1 MiB read chunks is whole.
  const std::string split = std::string((1 << 20) - 1, 'a') + "\xe2\x9c\x93\n";
  write_text(dir / "split.txt", split);
  EXPECT_EQ(read_input(dir / "split.txt", InputKind::prompts), split);
  // Binary kinds take any byte.
  write_text(dir / "b.npy", "\x93NUMPY\0\xff"s);
  EXPECT_EQ(read_input(dir / "b.npy", InputKind::numpy), "\x93NUMPY\0\xff"s);
}

TEST(InputFile, StandardInputIsReadWithTheCap) {
  {
    PipeAsStdin in;
    in.write_all("walk # 2\n");
    in.close_writer();
    EXPECT_EQ(read_input("-", InputKind::prompts), "walk # 2\n");
  }
  {
    // An endless writer (like /dev/zero): the reader stops at the limit.
    PipeAsStdin in;
    std::thread writer([&] {
      in.write_all(std::string(6 << 20, 'a'));
      in.close_writer();
    });
    EXPECT_EQ(error_of([&] { read_input("-", InputKind::prompts); }),
              "prompt file on standard input: over the 4 MiB limit for a prompt file");
    // Drain what the writer still sends, up to its end of file.
    char buf[65536];
    while (::read(STDIN_FILENO, buf, sizeof buf) > 0) {
    }
    writer.join();
  }
}
