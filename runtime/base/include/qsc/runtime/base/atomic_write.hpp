#pragma once
/// Writing a set of output files all-or-nothing: a failed run leaves the previous files in place.

#include <filesystem>
#include <functional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace qsc::runtime {

class OutputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Receives a file's bytes piece by piece.
using ByteSink = std::function<void(std::string_view)>;

/// One output file: its name and what produces its bytes, in as many pieces as it likes, so that
/// a large file is never held whole and each file exists only while it is written.
struct OutputFile {
  std::string name;
  std::function<void(const ByteSink&)> produce;
};

/// Output files of one directory written in stages and put in place together. Stage() writes
/// (and fsyncs) files under temporary names beside their targets; Commit() renames every staged
/// file into place, all or nothing. Destroying the set without a commit removes the temporaries,
/// so the previous files stay as they were. Stage() and Commit() throw OutputError (or rethrow
/// a producer's exception, after removing that stage's temporaries). One thread at a time.
class AtomicOutputs {
 public:
  /// Creates `dir` if needed.
  explicit AtomicOutputs(std::filesystem::path dir);
  ~AtomicOutputs();
  AtomicOutputs(const AtomicOutputs&) = delete;
  AtomicOutputs& operator=(const AtomicOutputs&) = delete;

  void Stage(const std::vector<OutputFile>& files);
  void Commit();

 private:
  std::filesystem::path dir_;
  std::vector<std::string> names_;
  std::vector<std::filesystem::path> temporaries_;
};

/// Exclusive use of an output directory by one run, from before its work until its outputs are
/// committed, so that two runs into one directory never mix their files. Creates the directory if
/// needed, checks that it is a writable directory, then takes an flock on its lock file, waiting
/// while another run holds it (`waiting` is called once first, with a message saying so). Once
/// held, removes the temporaries that interrupted earlier runs left. On release, removes the lock
/// file, and the directories it created if the run left them empty. Throws OutputError.
class OutputDirectoryLock {
 public:
  OutputDirectoryLock(std::filesystem::path dir, const std::function<void(const std::string&)>& waiting);
  ~OutputDirectoryLock();
  OutputDirectoryLock(const OutputDirectoryLock&) = delete;
  OutputDirectoryLock& operator=(const OutputDirectoryLock&) = delete;

  /// The lock file's name in the directory.
  static constexpr const char* kLockName = ".qsc.lock";

 private:
  std::filesystem::path dir_;
  std::vector<std::filesystem::path> created_;  // outermost first
  int fd_ = -1;
};

/// Stages and commits `files` at once.
void WriteFilesAtomically(const std::filesystem::path& dir, const std::vector<OutputFile>& files);
/// The same for contents already at hand.
void WriteFilesAtomically(const std::filesystem::path& dir,
                          const std::vector<std::pair<std::string, std::string>>& files);

}  // namespace qsc::runtime
