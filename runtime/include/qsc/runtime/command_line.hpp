#pragma once
/// Command-line parsing shared by qsc-synth and qsc-run: help ends the run with 0, a usage error
/// with CLI11's message and the documented exit code 64.

#include <CLI/CLI.hpp>

#include <optional>

#include "qsc/runtime/exit_codes.hpp"

namespace qsc::runtime {

/// Parses the arguments, then runs `check` (rules CLI11 cannot express; it may throw
/// CLI::ParseError). Returns the exit code when the run ends here, else nullopt.
template <class Check>
std::optional<int> ParseCommandLine(CLI::App& app, int argc, char** argv, Check&& check) {
  try {
    app.parse(argc, argv);
    check();
  } catch (const CLI::ParseError& e) {  // also --help, whose exit code is 0
    return app.exit(e) == 0 ? exit_code::kOk : exit_code::kUsage;
  }
  return std::nullopt;
}

inline std::optional<int> ParseCommandLine(CLI::App& app, int argc, char** argv) {
  return ParseCommandLine(app, argc, argv, [] {});
}

}  // namespace qsc::runtime
