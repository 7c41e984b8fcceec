#pragma once
// The fuzz targets' bodies, shared by the libFuzzer harnesses (tools/fuzz NAME SECONDS) and the
// regression test that replays every kept input (tests/fuzz/fuzz_targets_test.cpp). Each takes any
// bytes; a broken property prints what broke and aborts, which both runners report as a failure.

#include <string>
#include <string_view>
#include <vector>

namespace qsc::fuzz {

/// Any bytes: a valid spec, or a SpecError / UnreadableInput naming the problem.
void Spec(std::string_view data);
/// Any bytes: a valid testbed config, or a ConfigError naming the JSON path.
void TestbedConfig(std::string_view data);
/// Any bytes as controller.json (memoryless or memory): a table that writes back to a text that
/// reads as the same table, or a TableError.
void ControllerJson(std::string_view data);
/// The same for controller.qsct (versions 1 and 2).
void ControllerBinary(std::string_view data);
/// Bytes as edits of a certified table of a small 2-D spec (inputs, steps, entries removed or
/// added): the certificate never accepts a table that the exact abstraction shows unsound.
void Certify(std::string_view data);

/// What Certify decided of an edited table, and what the exact abstraction says of it.
struct CertifyOutcome {
  bool certified = false;
  bool sound = false;
};
CertifyOutcome CertifyEdited(std::string_view edits);

/// The targets by name, for the tools and the regression test.
struct Target {
  const char* name;
  void (*run)(std::string_view);
};
const std::vector<Target>& Targets();

}  // namespace qsc::fuzz
