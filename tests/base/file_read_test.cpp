#include "core/base/file_read.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

namespace qs {
namespace {

namespace fs = std::filesystem;

class FileReadTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("qs_file_read_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Write(const std::string& name, const std::string& text) {
    const std::string p = (dir_ / name).string();
    std::ofstream(p, std::ios::binary) << text;
    return p;
  }
  std::string Error(const std::string& path, std::size_t max = kMaxTextFileBytes) {
    try {
      ReadInputFile(path, max, "config");
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  }
  fs::path dir_;
};

TEST_F(FileReadTest, ReadsARegularFileWhole) {
  std::string text(200000, 'x');
  text[123456] = 'y';
  const std::string p = Write("a.txt", text);
  EXPECT_EQ(ReadInputFile(p, kMaxTextFileBytes, "config"), text);
  EXPECT_EQ(CheckInputFile(p, kMaxTextFileBytes, "config"), text.size());
  EXPECT_EQ(ReadInputFile(Write("empty", ""), 10, "x"), "");
}

TEST_F(FileReadTest, RefusesWhatIsNotARegularFile) {
  EXPECT_EQ(Error(dir_.string()), "config " + dir_.string() + ": expected a regular file, got a directory");
  EXPECT_EQ(Error("/dev/zero"), "config /dev/zero: expected a regular file, got a character device");
  EXPECT_EQ(Error((dir_ / "missing").string()), "config " + (dir_ / "missing").string() + ": no such file");
  const std::string fifo = (dir_ / "fifo").string();
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_EQ(Error(fifo), "config " + fifo + ": expected a regular file, got a pipe");  // and does not block
  EXPECT_NE(Error(""), "");
}

TEST_F(FileReadTest, RefusesAFileOverItsBudget) {
  const std::string p = Write("big", std::string(1001, 'a'));
  EXPECT_EQ(Error(p, 1000), "config " + p + ": expected at most 1000 bytes, got 1001");
  EXPECT_EQ(ReadInputFile(p, 1001, "config").size(), 1001u);
}

TEST_F(FileReadTest, RefusesAnUnreadableFile) {
  if (::geteuid() == 0) GTEST_SKIP() << "root reads every file";
  const std::string p = Write("locked", "a: 1\n");
  fs::permissions(p, fs::perms::none);
  EXPECT_EQ(Error(p), "config " + p + ": permission denied");
}

}  // namespace
}  // namespace qs
