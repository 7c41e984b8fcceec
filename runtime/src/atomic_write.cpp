#include "qsc/runtime/atomic_write.hpp"

#include <fcntl.h>
#include <unistd.h>

namespace qsc::runtime {
namespace {

// Writes one file and starts its writeback (the fsync comes after all files, so the disk works
// while the next file is produced); the open descriptor, or -1 on an error. Exceptions of the
// producer pass through (the file is closed first).
int WriteStartingWriteback(const std::filesystem::path& path, const OutputFile& file) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return -1;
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

}  // namespace

void WriteFilesAtomically(const std::filesystem::path& dir,
                          const std::vector<std::pair<std::string, std::string>>& files) {
  std::vector<OutputFile> outputs;
  for (const auto& [name, content] : files)
    outputs.push_back({name, [&content = content](const ByteSink& write) { write(content); }});
  WriteFilesAtomically(dir, outputs);
}

void WriteFilesAtomically(const std::filesystem::path& dir, const std::vector<OutputFile>& files) {
  namespace fs = std::filesystem;
  std::error_code error;
  fs::create_directories(dir, error);
  if (error || !fs::is_directory(dir))
    throw OutputError("cannot create output directory " + dir.string() +
                      (error ? ": " + error.message() : std::string()));
  for (const OutputFile& file : files) {
    const fs::path target = dir / file.name;
    if (fs::exists(fs::symlink_status(target)) && !fs::is_regular_file(fs::symlink_status(target)))
      throw OutputError("cannot write " + target.string() + ": exists and is not a regular file");
  }
  const std::string suffix = "." + std::to_string(::getpid());
  std::vector<fs::path> temporaries, backups(files.size()), placed;
  auto roll_back = [&] {
    for (const fs::path& p : placed) fs::remove(p, error);
    for (std::size_t i = 0; i < files.size(); ++i)
      if (!backups[i].empty()) fs::rename(backups[i], dir / files[i].name, error);
    for (const fs::path& t : temporaries) fs::remove(t, error);
  };
  std::vector<int> open_files;
  auto close_all = [&] {
    for (int fd : open_files) ::close(fd);
    open_files.clear();
  };
  for (const OutputFile& file : files) {
    temporaries.push_back(dir / ("." + file.name + ".tmp" + suffix));
    int fd = -1;
    try {
      fd = WriteStartingWriteback(temporaries.back(), file);
    } catch (...) {
      close_all();
      roll_back();
      throw;
    }
    if (fd < 0) {
      close_all();
      roll_back();
      throw OutputError("cannot write " + (dir / file.name).string());
    }
    open_files.push_back(fd);
  }
  for (std::size_t i = 0; i < open_files.size(); ++i) {
    const bool synced = ::fsync(open_files[i]) == 0;
    const bool closed = ::close(open_files[i]) == 0;
    open_files[i] = -1;
    if (!synced || !closed) {
      for (int fd : open_files)
        if (fd >= 0) ::close(fd);
      open_files.clear();
      roll_back();
      throw OutputError("cannot write " + (dir / files[i].name).string());
    }
  }
  open_files.clear();
  // Existing outputs step aside first, so a failure part-way can put every one of them back.
  for (std::size_t i = 0; i < files.size(); ++i) {
    const fs::path target = dir / files[i].name;
    if (!fs::exists(target)) continue;
    const fs::path backup = dir / ("." + files[i].name + ".old" + suffix);
    fs::rename(target, backup, error);
    if (error) {
      roll_back();
      throw OutputError("cannot replace " + target.string() + ": " + error.message());
    }
    backups[i] = backup;
  }
  for (std::size_t i = 0; i < files.size(); ++i) {
    const fs::path target = dir / files[i].name;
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
