#pragma once
/// One line on a terminal for a long run: the phase, a bar of its fraction done when the phase
/// knows it, and the time since the phase began.

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <thread>

namespace qsc::runtime {

/// The line for a phase: "abstraction  [########            ]  40%  (4 / 10 cells)  1.2 s", or
/// without a fraction "fixed points  1.2 s". `unit` names what `done` and `total` count.
std::string ProgressText(std::string_view phase, std::optional<std::pair<std::uint64_t, std::uint64_t>> fraction,
                         std::string_view unit, double seconds);

/// Draws ProgressText on standard error while it is a terminal (else does nothing), redrawn five
/// times a second from its own thread so that the elapsed time moves even without updates.
class ProgressLine {
 public:
  ProgressLine();
  /// Tests: draws on `fd` whatever it is.
  explicit ProgressLine(int fd);
  ProgressLine(const ProgressLine&) = delete;
  ProgressLine& operator=(const ProgressLine&) = delete;
  /// Finish().
  ~ProgressLine();
  /// Stops the redraws and erases the line for good (before the run prints its result).
  void Finish();

  bool active() const { return fd_ >= 0; }
  /// A new phase: its clock starts at 0, no fraction until Update.
  void Phase(std::string name, std::string unit = "");
  /// From any thread.
  void Update(std::uint64_t done, std::uint64_t total);
  /// A step of the phase, shown as "phase: detail", with its own count; the phase's clock runs on.
  void Update(std::string_view detail, std::string_view unit, std::uint64_t done, std::uint64_t total);
  /// Erases the line; the next redraw brings it back.
  void Clear();

 private:
  void Draw();  // with mutex_ held
  void Run();

  int fd_ = -1;
  std::mutex mutex_;
  std::condition_variable wake_;
  bool stopping_ = false;
  std::string phase_, detail_, unit_;
  std::optional<std::pair<std::uint64_t, std::uint64_t>> fraction_;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
  std::thread ticker_;
};

}  // namespace qsc::runtime
