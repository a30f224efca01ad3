// writeFileAtomically (atomic_file.hpp): the whole content arrives, an existing file is replaced
// as a whole, no temporary file is left behind, and a target that cannot be written gives the
// reason and leaves nothing behind.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "swarm_teleop/sim/atomic_file.hpp"

namespace fs = std::filesystem;
using swarm_teleop::sim::writeFileAtomically;

namespace {

std::string readAll(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

struct TempDir {
  fs::path dir = fs::temp_directory_path() / ("atomic_file_test_" + std::to_string(::getpid()));
  TempDir() { fs::create_directories(dir); }
  ~TempDir() { fs::remove_all(dir); }
  std::size_t entries() const { return static_cast<std::size_t>(std::distance(fs::directory_iterator(dir), {})); }
};

}  // namespace

TEST(AtomicFile, WritesTheWholeContentAndLeavesNoTemporary) {
  TempDir t;
  const std::string content(1 << 20, 'x');
  ASSERT_EQ(writeFileAtomically((t.dir / "truth.json").string(), content), "");
  EXPECT_EQ(readAll(t.dir / "truth.json"), content);
  EXPECT_EQ(t.entries(), 1u);
}

TEST(AtomicFile, ReplacesAnExistingFileAsAWhole) {
  TempDir t;
  const fs::path p = t.dir / "summary.json";
  ASSERT_EQ(writeFileAtomically(p.string(), std::string(5000, 'a')), "");
  ASSERT_EQ(writeFileAtomically(p.string(), "{}"), "");
  EXPECT_EQ(readAll(p), "{}");
  EXPECT_EQ(t.entries(), 1u);
}

TEST(AtomicFile, AnUnwritableTargetGivesTheReasonAndLeavesNothing) {
  TempDir t;
  const std::string err = writeFileAtomically((t.dir / "no_such_dir" / "x.json").string(), "{}");
  EXPECT_NE(err.find("cannot create"), std::string::npos) << err;
  EXPECT_NE(err.find("No such file"), std::string::npos) << err;
  // A directory in the way of the rename: the reason, and the temporary removed.
  fs::create_directories(t.dir / "taken");
  fs::create_directories(t.dir / "taken" / "inner");
  const std::string err2 = writeFileAtomically((t.dir / "taken").string(), "{}");
  EXPECT_NE(err2.find("cannot rename"), std::string::npos) << err2;
  EXPECT_EQ(t.entries(), 1u);
}
