#include "qsc/runtime/base/interruption.hpp"

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <ctime>
#include <future>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "qsc/runtime/base/exit_codes.hpp"

namespace qsc::runtime {
namespace {

// What a stop cleans up. Recursive: a deferred step (a commit) registers and forgets paths.
struct Registry {
  std::recursive_mutex mutex;
  std::vector<std::filesystem::path> paths;
  std::vector<pid_t> children;
};

Registry& TheRegistry() {
  static Registry* registry = new Registry;  // never destroyed: the watcher may outlive main
  return *registry;
}

void Say(const std::string& text) {
  for (std::size_t done = 0; done < text.size();) {
    const ssize_t n = ::write(STDERR_FILENO, text.data() + done, text.size() - done);
    if (n <= 0 && errno != EINTR) return;
    if (n > 0) done += static_cast<std::size_t>(n);
  }
}

[[noreturn]] void Stop(const std::string& program, int signal, bool deadline) {
  Registry& registry = TheRegistry();
  registry.mutex.lock();  // held until the end: nothing registers or commits any more
  for (pid_t child : registry.children) ::kill(child, signal);
  for (auto p = registry.paths.rbegin(); p != registry.paths.rend(); ++p)
    if (::unlink(p->c_str()) != 0 && errno == EISDIR) ::rmdir(p->c_str());
  const std::string erase = ::isatty(STDERR_FILENO) ? "\r\033[K" : "";  // a progress line may be showing
  Say(erase + program + (deadline ? ": stopped: the time limit (--timeout) was reached; no outputs written\n"
                          : std::string(": stopped by ") + (signal == SIGINT ? "SIGINT" : "SIGTERM") +
                                "; no outputs written\n"));
  ::_exit(deadline ? exit_code::kTimedOut : signal == SIGINT ? exit_code::kInterrupted : exit_code::kTerminated);
}

// `started` is set once the thread has done all its setting up (the allocations of a new thread
// among it): from then on it only waits, so that a fork() (bench forks a child per spec) never
// catches it holding the allocator's lock, which the child would then wait on forever.
// The thread holds `started` for its life, so the shared state outlives its set_value().
void Watch(std::string program, std::optional<double> timeout_seconds, std::shared_ptr<std::promise<void>> started) {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  const auto deadline = timeout_seconds ? std::optional(std::chrono::steady_clock::now() +
                                                        std::chrono::duration<double>(*timeout_seconds))
                                        : std::nullopt;
  started->set_value();
  for (;;) {
    int signal = -1;
    if (!deadline) {
      if (::sigwait(&set, &signal) != 0) continue;
    } else {
      const double left = std::chrono::duration<double>(*deadline - std::chrono::steady_clock::now()).count();
      if (left <= 0) Stop(program, SIGTERM, true);
      timespec wait{};
      wait.tv_sec = static_cast<time_t>(left);
      wait.tv_nsec = static_cast<long>((left - std::floor(left)) * 1e9);
      signal = ::sigtimedwait(&set, nullptr, &wait);
      if (signal < 0) continue;  // EAGAIN at the deadline (checked above), or EINTR
    }
    Stop(program, signal, false);
  }
}

}  // namespace

void StopCleanlyOnSignals(const std::string& program, std::optional<double> timeout_seconds) {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  ::pthread_sigmask(SIG_BLOCK, &set, nullptr);
  {
    Registry& registry = TheRegistry();
    std::lock_guard lock(registry.mutex);
    registry.paths.clear();  // a forked child stops only for its own files
    registry.children.clear();
  }
  auto started = std::make_shared<std::promise<void>>();
  std::future<void> ready = started->get_future();
  std::thread(Watch, program, timeout_seconds, std::move(started)).detach();
  ready.wait();
}

StopDeferred::StopDeferred() { TheRegistry().mutex.lock(); }
StopDeferred::~StopDeferred() { TheRegistry().mutex.unlock(); }

void RemoveOnStop(const std::filesystem::path& path) {
  Registry& registry = TheRegistry();
  std::lock_guard lock(registry.mutex);
  registry.paths.push_back(path);
}

void KeepOnStop(const std::filesystem::path& path) {
  Registry& registry = TheRegistry();
  std::lock_guard lock(registry.mutex);
  const auto it = std::find(registry.paths.rbegin(), registry.paths.rend(), path);
  if (it != registry.paths.rend()) registry.paths.erase(std::next(it).base());
}

void StopWithMe(pid_t child) {
  Registry& registry = TheRegistry();
  std::lock_guard lock(registry.mutex);
  registry.children.push_back(child);
}

void ForgetChild(pid_t child) {
  Registry& registry = TheRegistry();
  std::lock_guard lock(registry.mutex);
  registry.children.erase(std::remove(registry.children.begin(), registry.children.end(), child),
                          registry.children.end());
}

}  // namespace qsc::runtime
