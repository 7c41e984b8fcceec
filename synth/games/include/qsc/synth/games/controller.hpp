#pragma once
/// Picking one input per basin cell: the closed-loop abstraction stays in the basin, every
/// closed-loop cycle lies in H, and inputs minimise the worst-case steps (ties: smallest |u|₁).

#include <cstdint>
#include <vector>

#include "qsc/runtime/tables/table.hpp"
#include "qsc/synth/abstraction/abstraction.hpp"
#include "qsc/synth/games/fixpoint.hpp"
#include "qsc/synth/model/table_header.hpp"

namespace qsc::synth {

inline constexpr std::int32_t kNoInput = -1;

struct ControllerChoice {
  std::vector<std::int32_t> input;   // per K cell; kNoInput outside the basin (or none required)
  std::vector<std::uint32_t> steps;  // per K cell; kUnreached: unbounded, or outside the basin
};

/// Alphabet indices by increasing L1 norm, ties by index.
std::vector<std::uint32_t> InputPreference(const Spec& spec);

ControllerChoice ChooseController(const Abstraction& abstraction, const FixpointResult& fixpoint,
                                  const CellSet& h, Objective objective,
                                  const std::vector<std::uint32_t>& preference);

/// A given static feedback (one alphabet index per K cell) judged on the abstraction: its own
/// basin and steps under the objective (a restricted one-input game), inputs mapped back.
struct FixedFeedback {
  FixpointResult fixpoint;
  ControllerChoice choice;
};

/// The abstraction restricted to the input inputs[c] of each cell c: a fixed feedback's closed loop.
Abstraction FeedbackLoop(const Abstraction& abstraction, const std::vector<std::uint32_t>& inputs);

/// The choice on a feedback's closed loop from its fixed points, in the feedback's inputs.
ControllerChoice FeedbackChoice(const Abstraction& loop, const FixpointResult& fixpoint, const CellSet& h,
                                Objective objective, const std::vector<std::uint32_t>& inputs);

/// FeedbackLoop, its fixed points, FeedbackChoice.
FixedFeedback EvaluateFeedback(const Abstraction& abstraction, const CellSet& h, Objective objective,
                               const std::vector<std::uint32_t>& inputs);

/// The table of the basin cells, with the spec's grid and alphabet.
runtime::ControllerTable MakeTable(const Spec& spec, const Abstraction& abstraction,
                                   const FixpointResult& fixpoint, const ControllerChoice& choice);

}  // namespace qsc::synth
