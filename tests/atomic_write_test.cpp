#include "qsc/runtime/atomic_write.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

namespace qsc::runtime {
namespace {

namespace fs = std::filesystem;

std::string Slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

fs::path Fresh(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("qsc_atomic_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(dir);
  return dir;
}

TEST(WriteFilesAtomically, ReplacesAllFiles) {
  const fs::path dir = Fresh("replace");
  WriteFilesAtomically(dir, {{"a.txt", "old a"}, {"b.txt", "old b"}});
  WriteFilesAtomically(dir, {{"a.txt", "new a"}, {"b.txt", "new b"}});
  EXPECT_EQ(Slurp(dir / "a.txt"), "new a");
  EXPECT_EQ(Slurp(dir / "b.txt"), "new b");
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 2);  // no leftovers
  fs::remove_all(dir);
}

TEST(WriteFilesAtomically, AFailureLeavesThePreviousFilesInPlace) {
  const fs::path dir = Fresh("fail");
  WriteFilesAtomically(dir, {{"a.txt", "old a"}});
  fs::create_directories(dir / "b.txt");  // cannot be replaced by a file
  EXPECT_THROW(WriteFilesAtomically(dir, {{"a.txt", "new a"}, {"b.txt", "new b"}}), OutputError);
  EXPECT_EQ(Slurp(dir / "a.txt"), "old a");
  EXPECT_TRUE(fs::is_directory(dir / "b.txt"));
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 2);
  fs::remove_all(dir);
}

TEST(WriteFilesAtomically, RefusesADirectoryBelowAFile) {
  const fs::path file = Fresh("file");
  std::ofstream(file) << "x";
  EXPECT_THROW(WriteFilesAtomically(file / "sub", {{"a.txt", "a"}}), OutputError);
  fs::remove(file);
}

}  // namespace
}  // namespace qsc::runtime
