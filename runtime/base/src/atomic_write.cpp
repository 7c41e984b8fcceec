#include "qsc/runtime/base/atomic_write.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "qsc/runtime/base/interruption.hpp"

namespace qsc::runtime {
namespace {

// Writes one file and starts its writeback (the fsync comes after all files, so the disk works
// while the next file is produced); the open descriptor, or -1 on an error. Exceptions of the
// producer pass through (the file is closed first).
int WriteStartingWriteback(const std::filesystem::path& path, const OutputFile& file) {
  int fd = -1;
  {
    const StopDeferred creating;  // a stop finds the file registered, or not yet created
    RemoveOnStop(path);
    fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  }
  if (fd < 0) {
    KeepOnStop(path);
    return -1;
  }
  bool written = true;
  const ByteSink sink = [&](std::string_view piece) {
    while (written && !piece.empty()) {
      const ssize_t n = ::write(fd, piece.data(), piece.size());
      if (n <= 0) {
        written = false;
        break;
      }
      piece.remove_prefix(static_cast<std::size_t>(n));
    }
  };
  try {
    file.produce(sink);
  } catch (...) {
    ::close(fd);
    throw;
  }
  if (!written) {
    ::close(fd);
    return -1;
  }
  ::sync_file_range(fd, 0, 0, SYNC_FILE_RANGE_WRITE);  // only a hint: the fsync decides
  return fd;
}

constexpr std::string_view kTemporary = ".tmp.";

// ".name.kind.pid": hidden beside its target. (Appended piecewise: GCC 12 warns falsely about
// "." + name.)
std::string SideName(const std::string& name, std::string_view kind) {
  std::string side = ".";
  side += name;
  side += kind;
  side += std::to_string(::getpid());
  return side;
}

// Whether `file` is named as SideName(name, kTemporary) names a staged file.
bool IsTemporaryName(std::string_view file) {
  const std::size_t at = file.rfind(kTemporary);
  if (file.size() < 2 || file[0] != '.' || at == std::string_view::npos || at < 2) return false;
  const std::string_view pid = file.substr(at + kTemporary.size());
  return !pid.empty() && pid.find_first_not_of("0123456789") == std::string_view::npos;
}

// Removes the staged files of runs that never committed (interrupted, killed): while the lock is
// held no other run is staging, so every temporary is stale.
void RemoveStaleTemporaries(const std::filesystem::path& dir) {
  namespace fs = std::filesystem;
  std::error_code error;
  std::vector<fs::path> stale;
  for (fs::directory_iterator it(dir, error), end; !error && it != end; it.increment(error))
    if (IsTemporaryName(it->path().filename().string()) && it->is_regular_file(error)) stale.push_back(it->path());
  for (const fs::path& path : stale) fs::remove(path, error);
}

std::string ErrnoText() { return std::strerror(errno); }

// Throws unless `target` is absent or a regular file (which a rename may replace); whether it
// exists.
bool ExistsReplaceable(const std::filesystem::path& target) {
  namespace fs = std::filesystem;
  std::error_code error;
  const fs::file_status status = fs::symlink_status(target, error);
  if (status.type() == fs::file_type::not_found) return false;
  if (error) throw OutputError("cannot write " + target.string() + ": " + error.message());
  if (!fs::is_regular_file(status)) throw OutputError("cannot write " + target.string() + ": exists and is not a regular file");
  return true;
}

}  // namespace

void WriteFilesAtomically(const std::filesystem::path& dir,
                          const std::vector<std::pair<std::string, std::string>>& files) {
  std::vector<OutputFile> outputs;
  for (const auto& [name, content] : files)
    outputs.push_back({name, [&content = content](const ByteSink& write) { write(content); }});
  WriteFilesAtomically(dir, outputs);
}

AtomicOutputs::AtomicOutputs(std::filesystem::path dir) : dir_(std::move(dir)) {
  namespace fs = std::filesystem;
  std::error_code error;
  fs::create_directories(dir_, error);
  if (error || !fs::is_directory(dir_))
    throw OutputError("cannot create output directory " + dir_.string() +
                      (error ? ": " + error.message() : std::string()));
}

AtomicOutputs::~AtomicOutputs() {
  std::error_code error;
  for (const std::filesystem::path& t : temporaries_) {
    std::filesystem::remove(t, error);
    KeepOnStop(t);
  }
}

void AtomicOutputs::Stage(const std::vector<OutputFile>& files) {
  namespace fs = std::filesystem;
  for (const OutputFile& file : files) ExistsReplaceable(dir_ / file.name);
  const std::size_t first = temporaries_.size();
  std::vector<int> open_files;
  // On a failure this stage's temporaries go at once; earlier stages' at destruction.
  auto fail = [&] {
    for (int fd : open_files)
      if (fd >= 0) ::close(fd);
    std::error_code error;
    for (std::size_t i = first; i < temporaries_.size(); ++i) {
      fs::remove(temporaries_[i], error);
      KeepOnStop(temporaries_[i]);
    }
    temporaries_.resize(first);
    names_.resize(first);
  };
  for (const OutputFile& file : files) {
    temporaries_.push_back(dir_ / SideName(file.name, kTemporary));
    names_.push_back(file.name);
    int fd = -1;
    try {
      fd = WriteStartingWriteback(temporaries_.back(), file);
    } catch (...) {
      fail();
      throw;
    }
    if (fd < 0) {
      fail();
      throw OutputError("cannot write " + (dir_ / file.name).string());
    }
    open_files.push_back(fd);
  }
  for (std::size_t i = 0; i < open_files.size(); ++i) {
    const bool synced = ::fsync(open_files[i]) == 0;
    const bool closed = ::close(open_files[i]) == 0;
    open_files[i] = -1;
    if (!synced || !closed) {
      const std::string name = files[i].name;
      fail();
      throw OutputError("cannot write " + (dir_ / name).string());
    }
  }
}

void AtomicOutputs::Commit() {
  namespace fs = std::filesystem;
  const StopDeferred whole;  // a stop comes before or after, never between two renames
  std::error_code error;
  std::vector<fs::path> backups(names_.size()), placed;
  auto roll_back = [&] {
    for (const fs::path& p : placed) fs::remove(p, error);
    for (std::size_t i = 0; i < names_.size(); ++i)
      if (!backups[i].empty()) fs::rename(backups[i], dir_ / names_[i], error);
  };
  // Existing outputs step aside first, so a failure part-way can put every one of them back.
  for (std::size_t i = 0; i < names_.size(); ++i) {
    const fs::path target = dir_ / names_[i];
    bool exists = false;
    try {
      exists = ExistsReplaceable(target);  // again: the stage may have been long ago
    } catch (...) {
      roll_back();
      throw;
    }
    if (!exists) continue;
    const fs::path backup = dir_ / SideName(names_[i], ".old.");
    fs::rename(target, backup, error);
    if (error) {
      roll_back();
      throw OutputError("cannot replace " + target.string() + ": " + error.message());
    }
    backups[i] = backup;
  }
  for (std::size_t i = 0; i < names_.size(); ++i) {
    const fs::path target = dir_ / names_[i];
    fs::rename(temporaries_[i], target, error);
    if (error) {
      roll_back();
      throw OutputError("cannot write " + target.string() + ": " + error.message());
    }
    placed.push_back(target);
  }
  for (const fs::path& t : temporaries_) KeepOnStop(t);
  temporaries_.clear();
  names_.clear();
  for (const fs::path& b : backups)
    if (!b.empty()) fs::remove(b, error);
  const int dir_fd = ::open(dir_.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir_fd >= 0) {
    ::fsync(dir_fd);
    ::close(dir_fd);
  }
}

OutputDirectoryLock::OutputDirectoryLock(std::filesystem::path dir,
                                         const std::function<void(const std::string&)>& waiting)
    : dir_(std::move(dir)) {
  namespace fs = std::filesystem;
  const fs::path lock_path = dir_ / kLockName;
  bool told = false;
  for (;;) {
    // Outermost first, remembering which ones this run made (a waiting run may find the
    // directory gone: its previous holder created it and left it empty).
    std::vector<fs::path> missing;
    std::error_code error;
    for (fs::path p = dir_; !p.empty() && fs::symlink_status(p, error).type() == fs::file_type::not_found;
         p = p.parent_path()) {
      missing.push_back(p);
      if (p == p.parent_path()) break;
    }
    for (auto p = missing.rbegin(); p != missing.rend(); ++p) {
      const StopDeferred creating;
      RemoveOnStop(*p);  // removed by a stop if still empty
      if (fs::create_directory(*p, error))
        created_.push_back(*p);
      else
        KeepOnStop(*p);
      if (error) throw OutputError("cannot create output directory " + dir_.string() + ": " + error.message());
    }
    if (!fs::is_directory(dir_, error))
      throw OutputError("cannot write to " + dir_.string() + ": it exists and is not a directory");
    if (::access(dir_.c_str(), W_OK | X_OK) != 0)
      throw OutputError("cannot write to output directory " + dir_.string() + ": " + ErrnoText());
    const int fd = ::open(lock_path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd < 0) {
      const int error_number = errno;
      const std::string reason = ErrnoText();
      // ENOENT with the directory gone: it went between the check and the open, start over. With
      // the directory still there (a dangling link at the lock's name, a file system such as /proc
      // that creates nothing) starting over would never end.
      if (error_number == ENOENT && fs::symlink_status(dir_, error).type() == fs::file_type::not_found) continue;
      throw OutputError("cannot create " + lock_path.string() + ": " + reason);
    }
    int locked = ::flock(fd, LOCK_EX | LOCK_NB);
    if (locked != 0 && errno == EWOULDBLOCK) {
      if (!told && waiting) waiting("waiting for another qsc run writing " + dir_.string());
      told = true;
      while ((locked = ::flock(fd, LOCK_EX)) != 0 && errno == EINTR) {
      }
    }
    if (locked != 0) {
      const std::string reason = ErrnoText();
      ::close(fd);
      throw OutputError("cannot lock " + lock_path.string() + ": " + reason);
    }
    // A holder removes the lock file before it unlocks: a lock taken on a file no longer under
    // that name excludes no one, so start over.
    struct stat held {}, named {};
    if (::fstat(fd, &held) == 0 && ::stat(lock_path.c_str(), &named) == 0 && held.st_dev == named.st_dev &&
        held.st_ino == named.st_ino) {
      fd_ = fd;
      RemoveOnStop(lock_path);  // only once held: a waiting run must not remove its holder's
      break;
    }
    ::close(fd);
  }
  RemoveStaleTemporaries(dir_);
}

OutputDirectoryLock::~OutputDirectoryLock() {
  const StopDeferred releasing;
  ::unlink((dir_ / kLockName).c_str());
  KeepOnStop(dir_ / kLockName);
  // The directories go while the lock is still held: a waiting run, woken by the unlock, then
  // finds them gone and makes (and later removes) its own, instead of putting its lock file in
  // one this run is about to remove.
  for (const std::filesystem::path& p : created_) KeepOnStop(p);
  for (auto p = created_.rbegin(); p != created_.rend(); ++p)
    if (::rmdir(p->c_str()) != 0) break;  // not empty: the run wrote there
  ::close(fd_);
}

void WriteFilesAtomically(const std::filesystem::path& dir, const std::vector<OutputFile>& files) {
  AtomicOutputs outputs(dir);
  outputs.Stage(files);
  outputs.Commit();
}

}  // namespace qsc::runtime
