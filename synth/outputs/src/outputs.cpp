#include "qsc/synth/outputs/outputs.hpp"

#include "qsc/runtime/tables/memory_table_binary.hpp"
#include "qsc/runtime/tables/table_binary.hpp"
#include "qsc/synth/outputs/c_header.hpp"
#include "qsc/synth/outputs/report.hpp"

namespace qsc::synth {
namespace {

using runtime::ByteSink;
using runtime::OutputFile;

OutputFile Whole(std::string name, std::function<std::string()> text) {
  return OutputFile{std::move(name), [text = std::move(text)](const ByteSink& write) { write(text()); }};
}

}  // namespace

std::vector<OutputFile> ControllerFiles(const SynthesisResult& result) {
  if (result.memory > 1)  // the finite-state machine
    return {Whole("controller.json", [&] { return runtime::MemoryControllerJson(result.memory_table); }),
            Whole("controller.qsct", [&] { return runtime::MemoryControllerBinary(result.memory_table); }),
            Whole("controller.h", [&] { return MemoryControllerHeader(result.memory_table, "controller.qsct"); })};
  // controller.json is streamed a megabyte at a time; each file exists only while written.
  return {{"controller.json", [&](const ByteSink& write) { runtime::WriteControllerJson(result.table, write); }},
          Whole("controller.qsct", [&] { return runtime::ControllerBinary(result.table); }),
          Whole("controller.h", [&] { return ControllerHeader(result.table, "controller.qsct"); })};
}

std::vector<OutputFile> ReportFiles(const Spec& spec, const SynthesisResult& result) {
  return {Whole("report.json", [&] { return ReportJson(spec, result); }),
          Whole("report.html", [&] { return ReportHtml(spec, result); })};
}

bool ControllerMayBeWritten(const SynthesisResult& result) {
  return !result.certificate_checked || result.certificate.ok;
}

std::vector<std::string> WriteOutputs(const Spec& spec, const SynthesisResult& result, const std::filesystem::path& dir) {
  std::vector<OutputFile> files = ReportFiles(spec, result);
  if (ControllerMayBeWritten(result))
    for (OutputFile& file : ControllerFiles(result)) files.push_back(std::move(file));
  const runtime::OutputDirectoryLock lock(dir, nullptr);  // as qsc-synth: one run per directory
  runtime::WriteFilesAtomically(dir, files);
  std::vector<std::string> names;
  for (const OutputFile& file : files) names.push_back(file.name);
  return names;
}

}  // namespace qsc::synth
