#include "core/base/atomic_file.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

namespace qs {
namespace {

namespace fs = std::filesystem;

class AtomicFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("qs_atomic_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string P(const std::string& name) const { return (dir_ / name).string(); }
  static std::string Read(const std::string& p) {
    std::ifstream in(p, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
  }
  std::size_t Entries() const {
    return static_cast<std::size_t>(std::distance(fs::directory_iterator(dir_), fs::directory_iterator()));
  }
  fs::path dir_;
};

TEST_F(AtomicFileTest, TheFinalNameAppearsOnlyOnCommit) {
  std::ofstream(P("out.csv")) << "old,complete\n";
  {
    AtomicFile f(P("out.csv"));
    f.stream() << "new,";
    EXPECT_EQ(Read(P("out.csv")), "old,complete\n");  // the earlier good file is untouched
    f.stream() << "complete\n";
    f.Commit();
    EXPECT_TRUE(f.committed());
  }
  EXPECT_EQ(Read(P("out.csv")), "new,complete\n");
  EXPECT_EQ(Entries(), 1u);  // no temporary left
}

TEST_F(AtomicFileTest, WithoutCommitNothingChangesAndNoTemporaryIsLeft) {
  std::ofstream(P("out.csv")) << "old\n";
  {
    AtomicFile f(P("out.csv"));
    f.stream() << "partial, cut mid-num";
  }  // an error unwinds here
  EXPECT_EQ(Read(P("out.csv")), "old\n");
  EXPECT_EQ(Entries(), 1u);
  { AtomicFile g(P("fresh.csv")); }
  EXPECT_FALSE(fs::exists(P("fresh.csv")));
  EXPECT_EQ(Entries(), 1u);
}

TEST_F(AtomicFileTest, AGroupIsCommittedTogetherOrNotAtAll) {
  std::ofstream(P("left.png")) << "L0";
  std::ofstream(P("right.png")) << "R0";
  {
    AtomicFile l(P("left.png")), r(P("right.png"));
    l.stream() << "L1";
    // The right image fails to encode: the group is never committed.
  }
  EXPECT_EQ(Read(P("left.png")), "L0");
  EXPECT_EQ(Read(P("right.png")), "R0");
  AtomicFile l(P("left.png")), r(P("right.png"));
  l.stream() << "L1";
  r.stream() << "R1";
  CommitAll({&l, &r});
  EXPECT_EQ(Read(P("left.png")), "L1");
  EXPECT_EQ(Read(P("right.png")), "R1");
}

TEST_F(AtomicFileTest, AnUnwritableOutputNamesTheFile) {
  try {
    AtomicFile f(P("no/such/dir/out.csv"));
    FAIL() << "opened an output in a missing directory";
  } catch (const OutputError& e) {
    EXPECT_NE(std::string(e.what()).find(P("no/such/dir/out.csv")), std::string::npos) << e.what();
  }
  EXPECT_THROW(AtomicFile f(dir_.string()), OutputError);  // a directory as the output
  try {
    WriteFileAtomically("/dev/full", "x");  // a full disk: the write fails and says so
  } catch (const OutputError& e) {
    EXPECT_NE(std::string(e.what()).find("/dev/full"), std::string::npos) << e.what();
  }
}

TEST_F(AtomicFileTest, WriteFileAtomicallyWritesTheBytes) {
  const std::string bytes("a\0b\n", 4);
  WriteFileAtomically(P("bin"), bytes);
  EXPECT_EQ(Read(P("bin")), bytes);
}

}  // namespace
}  // namespace qs
