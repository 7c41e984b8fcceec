#pragma once
/// Writing a set of output files all-or-nothing: a failed run leaves the previous files in place.

#include <filesystem>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace qsc::runtime {

class OutputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Creates `dir` if needed, writes (and fsyncs) every file under a temporary name beside its
/// target, then renames them all into place; on any failure puts back what was there, removes the
/// temporaries and throws OutputError.
void WriteFilesAtomically(const std::filesystem::path& dir,
                          const std::vector<std::pair<std::string, std::string>>& files);

}  // namespace qsc::runtime
