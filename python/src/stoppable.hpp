#pragma once
// Long engine calls that Python can stop: Ctrl-C raises KeyboardInterrupt and a timeout raises
// TimeoutError, within a fraction of a second, however long the call would have run.
//
// The work runs on a thread of its own without the GIL. The calling thread waits in slices and
// looks at Python's signals in between (a Python handler runs only on the main thread, and only
// when it is back in the interpreter). A stop makes the work's progress callbacks throw, so the
// engine ends at its next report and leaves nothing half-built behind.

#include <pybind11/pybind11.h>

#include <atomic>
#include <chrono>
#include <future>
#include <optional>
#include <sstream>
#include <string>

#include "qsc/synth/model/progress.hpp"

namespace qsc::python {

namespace py = pybind11;

/// What the work polls: Check() throws once a stop is asked for or the deadline has passed.
class StopCheck {
 public:
  struct Stopped {};

  explicit StopCheck(std::optional<double> timeout_seconds)
      : deadline_(timeout_seconds ? std::optional(std::chrono::steady_clock::now() +
                                                  std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                                      std::chrono::duration<double>(*timeout_seconds)))
                                  : std::nullopt) {}

  void Check() const {
    if (asked_ || (deadline_ && std::chrono::steady_clock::now() >= *deadline_)) throw Stopped{};
  }
  void Ask() { asked_ = true; }

  /// A StepProgress that only checks.
  synth::StepProgress Progress() const {
    return [this](std::string_view, std::string_view, std::uint64_t, std::uint64_t) { Check(); };
  }

 private:
  std::optional<std::chrono::steady_clock::time_point> deadline_;
  std::atomic<bool> asked_{false};
};

/// Throws ValueError unless `timeout` is None or a positive number of seconds.
inline std::optional<double> TimeoutSeconds(const std::optional<double>& timeout) {
  if (timeout && !(*timeout > 0)) {
    std::ostringstream text;
    text << "timeout " << *timeout << ": expected a positive number of seconds, or None";
    throw py::value_error(text.str());
  }
  return timeout;
}

/// Runs work(check) (it must not touch Python objects) and returns what it returns; KeyboardInterrupt
/// (or whatever a Python signal handler raised) on Ctrl-C, TimeoutError naming `what` at the timeout.
template <class Work>
auto RunStoppably(const std::string& what, const std::optional<double>& timeout, Work work) {
  StopCheck check(TimeoutSeconds(timeout));
  auto done = std::async(std::launch::async, [&] { return work(check); });
  for (;;) {
    {
      py::gil_scoped_release release;
      if (done.wait_for(std::chrono::milliseconds(50)) == std::future_status::ready) break;
    }
    if (PyErr_CheckSignals() != 0) {
      py::error_already_set raised;  // fetched: the work is waited for without it pending
      check.Ask();
      {
        py::gil_scoped_release release;
        done.wait();
      }
      throw raised;
    }
  }
  try {
    return done.get();
  } catch (const StopCheck::Stopped&) {
    std::ostringstream text;
    text << what << ": stopped: the time limit (timeout=" << *timeout << " s) was reached";
    PyErr_SetString(PyExc_TimeoutError, text.str().c_str());
    throw py::error_already_set();
  }
}

}  // namespace qsc::python
