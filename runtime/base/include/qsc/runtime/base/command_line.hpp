#pragma once
/// Command-line parsing shared by qsc-synth and qsc-run: help ends the run with 0, a usage error
/// with CLI11's message and the documented exit code 64.

#include <CLI/CLI.hpp>

#include <iostream>
#include <optional>
#include <string>

#include "qsc/runtime/base/exit_codes.hpp"

namespace qsc::runtime {

/// Parses the arguments, then runs `check` (rules CLI11 cannot express; it may throw
/// CLI::ParseError). Returns the exit code when the run ends here, else nullopt.
template <class Check>
std::optional<int> ParseCommandLine(CLI::App& app, int argc, char** argv, Check&& check) {
  // The commands take no options before their subcommand, so a first word that is not one is a
  // mistyped command (CLI11 would only say that a subcommand is required).
  if (argc > 1 && argv[1][0] != '-' && !app.get_subcommands({}).empty()) {
    const std::string word = argv[1];
    std::string names;
    bool known = false;
    for (const CLI::App* sub : app.get_subcommands({})) {
      known = known || sub->check_name(word);
      names += (names.empty() ? "" : ", ") + sub->get_name();
    }
    if (!known) {
      std::cerr << app.get_name() << ": unknown command \"" << word << "\" (commands: " << names << ")\n";
      return exit_code::kUsage;
    }
  }
  try {
    app.parse(argc, argv);
    check();
  } catch (const CLI::ParseError& e) {  // also --help, whose exit code is 0
    return app.exit(e) == 0 ? exit_code::kOk : exit_code::kUsage;
  }
  return std::nullopt;
}

/// `--version`: prints "<command> <version> (<build options>)" and ends the run with 0.
inline void AddVersionFlag(CLI::App& app, const std::string& version, const std::string& build_options) {
  app.set_version_flag("--version", app.get_name() + " " + version + " (" + build_options + ")",
                       "Print the version and the build's options and exit");
}

inline std::optional<int> ParseCommandLine(CLI::App& app, int argc, char** argv) {
  return ParseCommandLine(app, argc, argv, [] {});
}

}  // namespace qsc::runtime
