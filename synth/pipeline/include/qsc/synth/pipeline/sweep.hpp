#pragma once
/// Re-solving one abstraction for a range of centred hypercubes H_h (and J_j): the smallest
/// controlled-invariant hypercube and the largest practically stabilizable J per H, beside theory.

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "qsc/synth/abstraction/abstraction.hpp"
#include "qsc/synth/model/spec.hpp"
#include "qsc/synth/theory/theory.hpp"

namespace qsc::synth {

/// "FROM:TO:STEP" with exact numbers (STEP > 0, FROM <= TO); throws std::invalid_argument.
std::vector<Rational> ParseRange(const std::string& text);

struct SweepRow {
  Rational h;
  std::uint64_t h_cells = 0, invariant_cells = 0, basin_cells = 0;
  bool h_invariant = false;           // every cell of H_h is in the invariant set
  bool realizable = false;            // every cell of the spec's J is in the basin
  std::optional<Rational> largest_j;  // largest tested j with every J_j cell in the basin
};

/// The spec (its J and objective) with H = H_h at one memory L, for every tested h.
struct MemorySweep {
  unsigned memory = 1;
  std::uint64_t nodes = 0;       // of its abstraction (the K cells at memory 1)
  std::vector<bool> realizable;  // per tested h: the start cell of every J cell is in the basin
  std::optional<Rational> smallest_realizable_h;
  double seconds = 0;
};

struct SweepResult {
  std::vector<SweepRow> rows;
  std::vector<MemorySweep> memories;  // one per requested memory, in their order
  std::vector<Rational> j_values;
  std::optional<Rational> smallest_invariant_h;   // smallest tested h with H_h controlled invariant
  std::optional<Rational> smallest_realizable_h;  // smallest tested h whose basin holds the spec's J
  Theory theory;
  double abstraction_seconds = 0, solve_seconds = 0;
};

/// `h_values` must give boxes inside K; `j_values` empty: multiples of the first output step.
/// Each of `memories` (1 to kMaxMemory) adds its MemorySweep: one abstraction per memory (the
/// window abstraction at L > 1, a node safe in H_h when its knowledge lies in it), re-solved per h.
/// A sweep's phases as they go: (name, done, total); "fixed points per H" and "memory L" count H values.
using SweepProgress = std::function<void(const std::string& phase, std::uint64_t done, std::uint64_t total)>;

SweepResult Sweep(const Spec& spec, const std::vector<Rational>& h_values, std::vector<Rational> j_values,
                  const AbstractionOptions& options = {}, const std::vector<unsigned>& memories = {},
                  const SweepProgress& progress = {});

std::string SweepJson(const Spec& spec, const SweepResult& result);
std::string SweepSvg(const Spec& spec, const SweepResult& result);

}  // namespace qsc::synth
