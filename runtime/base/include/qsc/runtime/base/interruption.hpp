#pragma once
/// Clean stops: SIGINT, SIGTERM and a deadline end a run at once, with the files it was writing
/// removed and the outputs already in place untouched.

#include <filesystem>
#include <optional>
#include <string>
#include <sys/types.h>

namespace qsc::runtime {

/// Blocks SIGINT and SIGTERM in the calling thread (so in every thread it starts later) and
/// starts a watcher thread. On either signal, or when `timeout_seconds` have passed, the watcher
/// removes the paths registered with RemoveOnStop, sends the signal (SIGTERM at the deadline) to
/// the processes registered with StopWithMe, says why on stderr as "`program`: ..." and ends the
/// process with exit code 130 (SIGINT), 143 (SIGTERM) or 124 (the deadline). Call it first in
/// main, before any thread starts; again in a forked child (without the parent's registrations).
void StopCleanlyOnSignals(const std::string& program, std::optional<double> timeout_seconds = std::nullopt);

/// While one is alive the watcher waits before it stops the process: around steps that must not
/// be cut in two, such as putting a set of outputs in place.
class StopDeferred {
 public:
  StopDeferred();
  ~StopDeferred();
  StopDeferred(const StopDeferred&) = delete;
  StopDeferred& operator=(const StopDeferred&) = delete;
};

/// A file (removed) or a directory (removed if empty) that a stop removes, in the reverse order
/// of registration. Register before creating it, inside a StopDeferred.
void RemoveOnStop(const std::filesystem::path& path);
/// Forgets a path registered with RemoveOnStop (it was put in place or removed).
void KeepOnStop(const std::filesystem::path& path);

/// A child process that a stop passes its signal on to; ForgetChild once it has been waited for.
void StopWithMe(pid_t child);
void ForgetChild(pid_t child);

}  // namespace qsc::runtime
