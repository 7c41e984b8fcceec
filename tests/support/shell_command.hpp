#pragma once
// Runs a shell command line for the end-to-end tests of the commands.

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <string>

namespace qsc::testing {

struct CommandResult {
  int status;          // the exit status, -1 when the command did not exit normally
  std::string output;  // what it wrote, as the command line redirects it
};

/// Runs `command` with /bin/sh and collects its standard output.
inline CommandResult RunShell(const std::string& command) {
  FILE* pipe = popen(command.c_str(), "r");
  std::string output;
  std::array<char, 4096> buffer;
  while (std::size_t n = fread(buffer.data(), 1, buffer.size(), pipe)) output.append(buffer.data(), n);
  const int status = pclose(pipe);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, output};
}

}  // namespace qsc::testing
