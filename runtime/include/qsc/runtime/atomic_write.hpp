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

/// Creates `dir` if needed, writes (and fsyncs) every file under a temporary name beside its
/// target, then renames them all into place; on any failure (including an exception from a
/// producer, rethrown) puts back what was there, removes the temporaries and throws OutputError.
void WriteFilesAtomically(const std::filesystem::path& dir, const std::vector<OutputFile>& files);
/// The same for contents already at hand.
void WriteFilesAtomically(const std::filesystem::path& dir,
                          const std::vector<std::pair<std::string, std::string>>& files);

}  // namespace qsc::runtime
