#pragma once
/// The files `synth` writes for a result: the controller files and the reports.

#include <filesystem>
#include <vector>

#include "qsc/runtime/base/atomic_write.hpp"
#include "qsc/synth/model/spec.hpp"
#include "qsc/synth/pipeline/synthesis.hpp"

namespace qsc::synth {

/// controller.json (streamed), controller.qsct and controller.h, memoryless or memory L.
std::vector<runtime::OutputFile> ControllerFiles(const SynthesisResult& result);

/// report.json and report.html.
std::vector<runtime::OutputFile> ReportFiles(const Spec& spec, const SynthesisResult& result);

/// Whether the controller files may go out: the certificate passed, or it was not run.
bool ControllerMayBeWritten(const SynthesisResult& result);

/// Writes into `dir`, all or nothing, the reports and, when ControllerMayBeWritten, the controller
/// files, holding the directory's lock (waiting for another run); returns the names written.
/// Throws runtime::OutputError.
std::vector<std::string> WriteOutputs(const Spec& spec, const SynthesisResult& result, const std::filesystem::path& dir);

}  // namespace qsc::synth
