#include "qsc/runtime/base/progress.hpp"

#include <unistd.h>

#include <cmath>
#include <cstdio>

namespace qsc::runtime {

std::string ProgressText(std::string_view phase, std::optional<std::pair<std::uint64_t, std::uint64_t>> fraction,
                         std::string_view unit, double seconds) {
  char time[32];
  std::snprintf(time, sizeof time, "%.1f s", seconds);
  std::string line(phase);
  if (fraction) {
    const auto [done, total] = *fraction;
    const double f = total ? std::min(1.0, static_cast<double>(done) / static_cast<double>(total)) : 1.0;
    constexpr int kWidth = 20;
    const int filled = static_cast<int>(std::floor(f * kWidth));
    char percent[16];
    std::snprintf(percent, sizeof percent, "%3d%%", static_cast<int>(std::floor(f * 100)));
    line += "  [" + std::string(filled, '#') + std::string(kWidth - filled, ' ') + "] " + percent + "  (" +
            std::to_string(done) + " / " + std::to_string(total) + (unit.empty() ? "" : " ") + std::string(unit) + ")";
  }
  return line + "  " + time;
}

ProgressLine::ProgressLine() : ProgressLine(::isatty(STDERR_FILENO) ? STDERR_FILENO : -1) {}

ProgressLine::ProgressLine(int fd) : fd_(fd) {
  if (fd_ >= 0) ticker_ = std::thread([this] { Run(); });
}

ProgressLine::~ProgressLine() { Finish(); }

void ProgressLine::Finish() {
  if (fd_ < 0) return;
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
  ticker_.join();
  Clear();
  fd_ = -1;
}

void ProgressLine::Phase(std::string name, std::string unit) {
  if (fd_ < 0) return;
  std::lock_guard lock(mutex_);
  phase_ = std::move(name);
  detail_.clear();
  unit_ = std::move(unit);
  fraction_.reset();
  start_ = std::chrono::steady_clock::now();
  Draw();
}

void ProgressLine::Update(std::uint64_t done, std::uint64_t total) {
  if (fd_ < 0) return;
  std::lock_guard lock(mutex_);
  fraction_ = std::make_pair(done, total);
}

void ProgressLine::Update(std::string_view detail, std::string_view unit, std::uint64_t done, std::uint64_t total) {
  if (fd_ < 0) return;
  std::lock_guard lock(mutex_);
  detail_ = detail;
  unit_ = unit;
  fraction_ = std::make_pair(done, total);
}

void ProgressLine::Clear() {
  if (fd_ < 0) return;
  static constexpr char kErase[] = "\r\033[K";
  [[maybe_unused]] const ssize_t written = ::write(fd_, kErase, sizeof kErase - 1);
}

void ProgressLine::Draw() {
  if (phase_.empty()) return;
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const std::string line = "\r\033[K" + ProgressText(detail_.empty() ? phase_ : phase_ + ": " + detail_, fraction_, unit_, seconds);
  [[maybe_unused]] const ssize_t written = ::write(fd_, line.data(), line.size());
}

void ProgressLine::Run() {
  std::unique_lock lock(mutex_);
  while (!wake_.wait_for(lock, std::chrono::milliseconds(200), [this] { return stopping_; })) Draw();
}

}  // namespace qsc::runtime
