#pragma once
/// report.json, and writing a set of output files atomically.

#include <filesystem>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "qsc/synth/synthesis.hpp"

namespace qsc::synth {

/// The report.json text (keys of DESIGN.md §3, plus details).
std::string ReportJson(const Spec& spec, const SynthesisResult& result);

/// The theory block (report.json → theory, and `qsc-synth analyze`), as JSON text.
std::string TheoryJson(const Theory& theory);

/// The report's status: "realizable" (every J cell in the basin) or "unrealizable".
std::string Status(const SynthesisResult& result);

class OutputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Creates `dir` if needed, writes (and fsyncs) every file under a temporary name beside its
/// target, then renames them all into place; on any failure puts back what was there, removes the
/// temporaries and throws OutputError.
void WriteFilesAtomically(const std::filesystem::path& dir,
                          const std::vector<std::pair<std::string, std::string>>& files);

}  // namespace qsc::synth
