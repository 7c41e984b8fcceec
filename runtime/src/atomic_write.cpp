#include "qsc/runtime/atomic_write.hpp"

#include <fcntl.h>
#include <unistd.h>

namespace qsc::runtime {
namespace {

// Writes and flushes one file to disk; false on any error.
bool WriteDurably(const std::filesystem::path& path, const std::string& content) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return false;
  std::size_t done = 0;
  while (done < content.size()) {
    const ssize_t n = ::write(fd, content.data() + done, content.size() - done);
    if (n <= 0) {
      ::close(fd);
      return false;
    }
    done += static_cast<std::size_t>(n);
  }
  const bool synced = ::fsync(fd) == 0;
  return ::close(fd) == 0 && synced;
}

}  // namespace

void WriteFilesAtomically(const std::filesystem::path& dir,
                          const std::vector<std::pair<std::string, std::string>>& files) {
  namespace fs = std::filesystem;
  std::error_code error;
  fs::create_directories(dir, error);
  if (error || !fs::is_directory(dir))
    throw OutputError("cannot create output directory " + dir.string() +
                      (error ? ": " + error.message() : std::string()));
  for (const auto& [name, content] : files) {
    const fs::path target = dir / name;
    if (fs::exists(fs::symlink_status(target)) && !fs::is_regular_file(fs::symlink_status(target)))
      throw OutputError("cannot write " + target.string() + ": exists and is not a regular file");
  }
  const std::string suffix = "." + std::to_string(::getpid());
  std::vector<fs::path> temporaries, backups(files.size()), placed;
  auto roll_back = [&] {
    for (const fs::path& p : placed) fs::remove(p, error);
    for (std::size_t i = 0; i < files.size(); ++i)
      if (!backups[i].empty()) fs::rename(backups[i], dir / files[i].first, error);
    for (const fs::path& t : temporaries) fs::remove(t, error);
  };
  for (const auto& [name, content] : files) {
    temporaries.push_back(dir / ("." + name + ".tmp" + suffix));
    if (!WriteDurably(temporaries.back(), content)) {
      roll_back();
      throw OutputError("cannot write " + (dir / name).string());
    }
  }
  // Existing outputs step aside first, so a failure part-way can put every one of them back.
  for (std::size_t i = 0; i < files.size(); ++i) {
    const fs::path target = dir / files[i].first;
    if (!fs::exists(target)) continue;
    const fs::path backup = dir / ("." + files[i].first + ".old" + suffix);
    fs::rename(target, backup, error);
    if (error) {
      roll_back();
      throw OutputError("cannot replace " + target.string() + ": " + error.message());
    }
    backups[i] = backup;
  }
  for (std::size_t i = 0; i < files.size(); ++i) {
    const fs::path target = dir / files[i].first;
    fs::rename(temporaries[i], target, error);
    if (error) {
      roll_back();
      throw OutputError("cannot write " + target.string() + ": " + error.message());
    }
    placed.push_back(target);
  }
  for (const fs::path& b : backups)
    if (!b.empty()) fs::remove(b, error);
  const int dir_fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir_fd >= 0) {
    ::fsync(dir_fd);
    ::close(dir_fd);
  }
}

}  // namespace qsc::runtime
