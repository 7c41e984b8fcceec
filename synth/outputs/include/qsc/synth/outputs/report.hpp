#pragma once
/// report.json and report.html.

#include <filesystem>
#include <stdexcept>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "qsc/runtime/base/atomic_write.hpp"
#include "qsc/synth/pipeline/synthesis.hpp"

namespace qsc::synth {

/// The report.json text (the keys listed in the README, plus details).
std::string ReportJson(const Spec& spec, const SynthesisResult& result);

/// report.html: a self-contained page (inline SVG) with the numbers, the certificate verdict and
/// the cell map (n > 2: slices through the origin) with a few closed-loop trajectories.
std::string ReportHtml(const Spec& spec, const SynthesisResult& result);

/// The theory block (report.json → theory, and `qsc-synth analyze`), as JSON text.
std::string TheoryJson(const Theory& theory);

/// The report's status: "realizable" (every J cell in the basin) or "unrealizable".
std::string Status(const SynthesisResult& result);

/// One sentence on what was established: whether the spec is realizable, whether the emitted table
/// solves it, and what the certificate says of the table, e.g. "unrealizable: 40 of 169 J cells
/// have no entry (first [-6, -6]); the controller on its basin of 193 cells is certified".
std::string Verdict(const SynthesisResult& result);

/// A note when J's outer cells reach beyond K's cells (then no table can solve the spec), with
/// the bounds every J box inside K's cells satisfies; nullopt when J fits.
std::optional<std::string> JOutsideKNote(const Spec& spec);

}  // namespace qsc::synth
