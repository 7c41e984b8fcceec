#include "qsc/runtime/base/atomic_write.hpp"

#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <fstream>
#include <future>
#include <optional>
#include <set>
#include <sstream>
#include <thread>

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

std::ptrdiff_t Entries(const fs::path& dir) { return std::distance(fs::directory_iterator(dir), fs::directory_iterator()); }

std::set<std::string> Names(const fs::path& dir) {
  std::set<std::string> names;
  for (const auto& entry : fs::directory_iterator(dir)) names.insert(entry.path().filename().string());
  return names;
}

void NoWaiting(const std::string& message) { ADD_FAILURE() << "unexpected: " << message; }

TEST(WriteFilesAtomically, ReplacesAllFiles) {
  const fs::path dir = Fresh("replace");
  WriteFilesAtomically(dir, {{"a.txt", "old a"}, {"b.txt", "old b"}});
  WriteFilesAtomically(dir, {{"a.txt", "new a"}, {"b.txt", "new b"}});
  EXPECT_EQ(Slurp(dir / "a.txt"), "new a");
  EXPECT_EQ(Slurp(dir / "b.txt"), "new b");
  EXPECT_EQ(Entries(dir), 2);  // no leftovers
  fs::remove_all(dir);
}

TEST(WriteFilesAtomically, AFailureLeavesThePreviousFilesInPlace) {
  const fs::path dir = Fresh("fail");
  WriteFilesAtomically(dir, {{"a.txt", "old a"}});
  fs::create_directories(dir / "b.txt");  // cannot be replaced by a file
  EXPECT_THROW(WriteFilesAtomically(dir, {{"a.txt", "new a"}, {"b.txt", "new b"}}), OutputError);
  EXPECT_EQ(Slurp(dir / "a.txt"), "old a");
  EXPECT_TRUE(fs::is_directory(dir / "b.txt"));
  EXPECT_EQ(Entries(dir), 2);
  fs::remove_all(dir);
}

// A producer writes in pieces; one that throws half-way (after a file was fully written) leaves
// the previous outputs and no temporaries, and its exception comes through.
TEST(WriteFilesAtomically, ProducersWriteInPiecesAndAThrowingOneChangesNothing) {
  const fs::path dir = Fresh("produce");
  WriteFilesAtomically(dir, std::vector<OutputFile>{{"a.txt", [](const ByteSink& write) {
                                                       for (int i = 0; i < 3; ++i) write("piece" + std::to_string(i) + ";");
                                                     }}});
  EXPECT_EQ(Slurp(dir / "a.txt"), "piece0;piece1;piece2;");
  const std::vector<OutputFile> failing{
      {"a.txt", [](const ByteSink& write) { write("new a"); }},
      {"b.txt", [](const ByteSink& write) {
         write("half of b");
         throw std::runtime_error("producer failed");
       }}};
  EXPECT_THROW(WriteFilesAtomically(dir, failing), std::runtime_error);
  EXPECT_EQ(Slurp(dir / "a.txt"), "piece0;piece1;piece2;");
  EXPECT_FALSE(fs::exists(dir / "b.txt"));
  EXPECT_EQ(Entries(dir), 1);
  fs::remove_all(dir);
}

std::vector<OutputFile> Files(const std::vector<std::pair<std::string, std::string>>& contents) {
  std::vector<OutputFile> files;
  for (const auto& [name, text] : contents)
    files.push_back({name, [text = text](const ByteSink& write) { write(text); }});
  return files;
}

// Stages written one after the other go in place together at the commit, and only then.
TEST(AtomicOutputs, StagesGoInPlaceTogetherAtTheCommit) {
  const fs::path dir = Fresh("stages");
  WriteFilesAtomically(dir, {{"a.txt", "old a"}});
  {
    AtomicOutputs outputs(dir);
    outputs.Stage(Files({{"a.txt", "new a"}}));
    outputs.Stage(Files({{"b.txt", "new b"}}));
    EXPECT_EQ(Slurp(dir / "a.txt"), "old a");  // nothing in place before the commit
    EXPECT_FALSE(fs::exists(dir / "b.txt"));
    outputs.Commit();
  }
  EXPECT_EQ(Slurp(dir / "a.txt"), "new a");
  EXPECT_EQ(Slurp(dir / "b.txt"), "new b");
  EXPECT_EQ(Entries(dir), 2);
  fs::remove_all(dir);
}

// Without a commit (a later stage failed, or the caller gave up) the directory is as it was.
TEST(AtomicOutputs, WithoutACommitNothingChanges) {
  const fs::path dir = Fresh("uncommitted");
  WriteFilesAtomically(dir, {{"a.txt", "old a"}});
  {
    AtomicOutputs outputs(dir);
    outputs.Stage(Files({{"a.txt", "new a"}, {"c.txt", "new c"}}));
    std::vector<OutputFile> failing{{"b.txt", [](const ByteSink& write) {
                                       write("half of b");
                                       throw std::runtime_error("producer failed");
                                     }}};
    EXPECT_THROW(outputs.Stage(failing), std::runtime_error);
    EXPECT_EQ(Entries(dir), 3);  // the first stage's temporaries wait for the destructor
  }
  EXPECT_EQ(Slurp(dir / "a.txt"), "old a");
  EXPECT_EQ(Entries(dir), 1);
  fs::remove_all(dir);
}

// A target that turned into a directory after its stage fails the commit part-way: the files
// already moved aside come back.
TEST(AtomicOutputs, AFailedCommitPutsThePreviousFilesBack) {
  const fs::path dir = Fresh("commit");
  WriteFilesAtomically(dir, {{"a.txt", "old a"}});
  {
    AtomicOutputs outputs(dir);
    outputs.Stage(Files({{"a.txt", "new a"}, {"b.txt", "new b"}}));
    fs::create_directories(dir / "b.txt");
    EXPECT_THROW(outputs.Commit(), OutputError);
  }
  EXPECT_EQ(Slurp(dir / "a.txt"), "old a");
  EXPECT_TRUE(fs::is_directory(dir / "b.txt"));
  EXPECT_EQ(Entries(dir), 2);
  fs::remove_all(dir);
}

TEST(WriteFilesAtomically, RefusesADirectoryBelowAFile) {
  const fs::path file = Fresh("file");
  std::ofstream(file) << "x";
  EXPECT_THROW(WriteFilesAtomically(file / "sub", {{"a.txt", "a"}}), OutputError);
  fs::remove(file);
}

// The directories a run creates go again if it wrote nothing there; a directory it wrote to
// stays, without the lock file.
TEST(OutputDirectoryLock, CreatesTheDirectoryAndRemovesItIfLeftEmpty) {
  const fs::path top = Fresh("lock_create");
  {
    const OutputDirectoryLock lock(top / "a" / "b", NoWaiting);
    EXPECT_TRUE(fs::is_directory(top / "a" / "b"));
    EXPECT_TRUE(fs::exists(top / "a" / "b" / OutputDirectoryLock::kLockName));
  }
  EXPECT_FALSE(fs::exists(top));
  {
    const OutputDirectoryLock lock(top / "a", NoWaiting);
    WriteFilesAtomically(top / "a", {{"x.txt", "x"}});
  }
  EXPECT_EQ(Names(top / "a"), std::set<std::string>{"x.txt"});
  fs::remove_all(top);
}

// A file, or a path below one, is refused at once (tests may run as root, where permission bits
// would not stop a write); the file is left as it was.
TEST(OutputDirectoryLock, RefusesAFileAndAPathBelowAFile) {
  const fs::path file = Fresh("lock_file");
  std::ofstream(file) << "x";
  EXPECT_THROW(OutputDirectoryLock(file, NoWaiting), OutputError);
  EXPECT_THROW(OutputDirectoryLock(file / "sub", NoWaiting), OutputError);
  EXPECT_EQ(Slurp(file), "x");
  fs::remove(file);
}

// A lock file that cannot be created in a directory that exists is an error, not a reason to
// try again (a dangling link at its name used to make the run spin forever).
TEST(OutputDirectoryLock, RefusesALockNameThatCannotBeCreated) {
  const fs::path dir = Fresh("lock_dangling");
  fs::create_directories(dir);
  fs::create_symlink("missing/lock", dir / OutputDirectoryLock::kLockName);
  // In a child, so that a lock spinning for ever fails the test instead of hanging it.
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    try {
      OutputDirectoryLock lock(dir, nullptr);
    } catch (const OutputError&) {
      ::_exit(0);
    }
    ::_exit(1);
  }
  int status = 0;
  pid_t done = 0;
  for (int waited = 0; waited < 300 && (done = ::waitpid(child, &status, WNOHANG)) == 0; ++waited)
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  if (done == 0) {
    ::kill(child, SIGKILL);
    ::waitpid(child, &status, 0);
    FAIL() << "the lock spins";
  }
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "no OutputError";
  EXPECT_TRUE(fs::is_symlink(dir / OutputDirectoryLock::kLockName));
  fs::remove_all(dir);
}

// While one run holds the directory a second waits, says so once, and gets it when the first
// lets go.
TEST(OutputDirectoryLock, ASecondRunWaitsForTheFirst) {
  const fs::path dir = Fresh("lock_wait");
  std::optional<OutputDirectoryLock> first;
  first.emplace(dir, NoWaiting);
  std::promise<std::string> told;
  std::atomic<bool> acquired{false};
  std::thread second([&] {
    int messages = 0;
    const OutputDirectoryLock lock(dir, [&](const std::string& message) {
      if (messages++ == 0) told.set_value(message);
    });
    acquired = true;
    EXPECT_EQ(messages, 1);
  });
  std::future<std::string> message = told.get_future();
  // A bound, not a timing: the message comes before the second run blocks.
  const bool said = message.wait_for(std::chrono::minutes(2)) == std::future_status::ready;
  EXPECT_FALSE(acquired);
  first.reset();
  second.join();
  EXPECT_TRUE(acquired);
  ASSERT_TRUE(said);
  EXPECT_EQ(message.get(), "waiting for another qsc run writing " + dir.string());
  EXPECT_FALSE(fs::exists(dir));  // neither run wrote anything
}

// Taking the directory removes the temporaries interrupted runs left (".name.tmp.pid"), and
// nothing else, not even names that only look alike.
TEST(OutputDirectoryLock, RemovesStaleTemporariesAndNothingElse) {
  const fs::path dir = Fresh("lock_stale");
  fs::create_directories(dir / ".sub.tmp.7");
  const std::set<std::string> kept{"controller.json", ".controller.json.old.4242", "notes.tmp.5", ".x.tmp.",
                                   ".x.tmp.12a", "my.tmp.txt", ".tmp.5", ".sub.tmp.7"};
  for (const std::string& name : kept)
    if (name != ".sub.tmp.7") std::ofstream(dir / name) << name;
  for (const char* stale : {".controller.json.tmp.4242", ".report.html.tmp.1", ".a.tmp.b.tmp.99"})
    std::ofstream(dir / stale) << "stale";
  {
    const OutputDirectoryLock lock(dir, NoWaiting);
    std::set<std::string> expected = kept;
    expected.insert(OutputDirectoryLock::kLockName);
    EXPECT_EQ(Names(dir), expected);
  }
  EXPECT_EQ(Names(dir), kept);
  EXPECT_EQ(Slurp(dir / "controller.json"), "controller.json");
  fs::remove_all(dir);
}

}  // namespace
}  // namespace qsc::runtime
