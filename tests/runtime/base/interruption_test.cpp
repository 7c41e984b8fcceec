// Clean stops, each in a forked child: a signal while a file is being staged removes it and
// leaves the existing output alone; a stop waits for a deferred step; the deadline stops an idle
// run; a stopped parent passes its signal on to its child.

#include "qsc/runtime/base/interruption.hpp"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <thread>

#include "qsc/runtime/base/atomic_write.hpp"
#include "qsc/runtime/base/exit_codes.hpp"

namespace qsc::runtime {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

fs::path Scratch() {
  const fs::path dir = fs::temp_directory_path() /
                       ("qsc_stop_" + std::to_string(::getpid()) + "_" +
                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string Slurp(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<std::string> Names(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(dir)) names.push_back(entry.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

[[noreturn]] void SleepForever() {
  for (;;) std::this_thread::sleep_for(std::chrono::seconds(1));
}

// A child running `body` (which reports readiness by writing a byte to `ready`); its pid once
// the byte has arrived.
pid_t StartChild(const std::function<void(int ready)>& body) {
  int ends[2];
  if (::pipe(ends) != 0) throw std::runtime_error("pipe");
  const pid_t child = ::fork();
  if (child == 0) {
    ::close(ends[0]);
    body(ends[1]);
    ::_exit(99);
  }
  ::close(ends[1]);
  char byte = 0;
  EXPECT_EQ(::read(ends[0], &byte, 1), 1);
  ::close(ends[0]);
  return child;
}

int ExitCode(pid_t child) {
  int status = 0;
  ::waitpid(child, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// Polls `done` for up to five seconds; its last answer.
bool WaitFor(const std::function<bool()>& done) {
  for (const auto start = Clock::now(); Clock::now() - start < std::chrono::seconds(5);) {
    if (done()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return done();
}

void Ready(int fd) { (void)!::write(fd, "r", 1); }

TEST(Interruption, SignalWhileStagingRemovesTheTemporaryAndKeepsTheOldOutput) {
  for (const int signal : {SIGINT, SIGTERM}) {
    SCOPED_TRACE(signal);
    const fs::path dir = Scratch();
    std::ofstream(dir / "report.json") << "old";
    const pid_t child = StartChild([&](int ready) {
      StopCleanlyOnSignals("test");
      AtomicOutputs outputs(dir);
      outputs.Stage({{"report.json", [&](const ByteSink& write) {
                        write("new, half written");
                        Ready(ready);
                        SleepForever();
                      }}});
    });
    EXPECT_EQ(Names(dir).size(), 2u);  // the old output and the staged temporary
    const auto sent = Clock::now();
    ::kill(child, signal);
    EXPECT_EQ(ExitCode(child), signal == SIGINT ? exit_code::kInterrupted : exit_code::kTerminated);
    EXPECT_LT(std::chrono::duration<double>(Clock::now() - sent).count(), 1.0);
    EXPECT_EQ(Names(dir), std::vector<std::string>{"report.json"});
    EXPECT_EQ(Slurp(dir / "report.json"), "old");
    fs::remove_all(dir);
  }
}

TEST(Interruption, LockAndCreatedDirectoriesGoWithTheRun) {
  const fs::path dir = Scratch();
  const pid_t child = StartChild([&](int ready) {
    StopCleanlyOnSignals("test");
    const OutputDirectoryLock lock(dir / "a" / "b", nullptr);
    Ready(ready);
    SleepForever();
  });
  EXPECT_TRUE(fs::exists(dir / "a" / "b" / OutputDirectoryLock::kLockName));
  ::kill(child, SIGTERM);
  EXPECT_EQ(ExitCode(child), exit_code::kTerminated);
  EXPECT_TRUE(Names(dir).empty());
  fs::remove_all(dir);
}

TEST(Interruption, StopWaitsForADeferredStep) {
  const fs::path dir = Scratch();
  const pid_t child = StartChild([&](int ready) {
    StopCleanlyOnSignals("test");
    {
      const StopDeferred deferred;
      Ready(ready);
      std::this_thread::sleep_for(std::chrono::milliseconds(300));
      std::ofstream(dir / "done") << "1";
    }
    SleepForever();
  });
  ::kill(child, SIGINT);
  EXPECT_EQ(ExitCode(child), exit_code::kInterrupted);
  EXPECT_TRUE(fs::exists(dir / "done"));
  fs::remove_all(dir);
}

TEST(Interruption, DeadlineStopsTheRun) {
  const auto start = Clock::now();
  const pid_t child = StartChild([&](int ready) {
    StopCleanlyOnSignals("test", 0.2);
    Ready(ready);
    SleepForever();
  });
  EXPECT_EQ(ExitCode(child), exit_code::kTimedOut);
  const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
  EXPECT_GE(seconds, 0.2);
  EXPECT_LT(seconds, 5.0);
}

TEST(Interruption, StoppedParentStopsItsChild) {
  const fs::path dir = Scratch();
  const pid_t parent = StartChild([&](int ready) {
    StopCleanlyOnSignals("parent");
    int ends[2];
    if (::pipe(ends) != 0) ::_exit(98);
    const pid_t grandchild = ::fork();
    if (grandchild == 0) {
      StopCleanlyOnSignals("child");
      AtomicOutputs outputs(dir);
      outputs.Stage({{"controller.json", [&](const ByteSink& write) {
                        write("{");
                        (void)!::write(ends[1], "g", 1);
                        SleepForever();
                      }}});
    }
    StopWithMe(grandchild);
    char byte = 0;
    if (::read(ends[0], &byte, 1) != 1) ::_exit(97);
    std::ofstream(dir / "child.pid") << grandchild;
    Ready(ready);
    int status = 0;
    ::waitpid(grandchild, &status, 0);
    SleepForever();
  });
  pid_t grandchild = 0;
  std::ifstream(dir / "child.pid") >> grandchild;
  ::kill(parent, SIGTERM);
  EXPECT_EQ(ExitCode(parent), exit_code::kTerminated);
  // The grandchild is not ours to wait for: it has ended when it is gone, or a zombie where
  // nothing reaps orphans.
  auto ended = [&] {
    std::ifstream stat("/proc/" + std::to_string(grandchild) + "/stat");
    std::string pid, name, state;
    return !(stat >> pid >> name >> state) || state == "Z";
  };
  EXPECT_TRUE(WaitFor(ended));
  EXPECT_EQ(Names(dir), std::vector<std::string>{"child.pid"});
  fs::remove_all(dir);
}

}  // namespace
}  // namespace qsc::runtime
