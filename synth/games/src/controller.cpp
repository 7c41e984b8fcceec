#include "qsc/synth/games/controller.hpp"

#include <algorithm>
#include <numeric>

namespace qsc::synth {

std::vector<std::uint32_t> InputPreference(const Spec& spec) {
  std::vector<Rational> norm;
  for (const RationalVector& u : spec.inputs) {
    Rational sum = 0;
    for (const Rational& x : u) sum += abs(x);
    norm.push_back(sum);
  }
  std::vector<std::uint32_t> order(spec.inputs.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) { return norm[a] < norm[b]; });
  return order;
}

ControllerChoice ChooseController(const Abstraction& abstraction, const FixpointResult& fixpoint,
                                  const CellSet& h, Objective objective,
                                  const std::vector<std::uint32_t>& preference) {
  const std::uint32_t cells = abstraction.cell_count();
  ControllerChoice choice{std::vector<std::int32_t>(cells, kNoInput), std::vector<std::uint32_t>(cells, kUnreached)};
  const auto& rank = fixpoint.rank;
  const auto& layer = fixpoint.layer;
  auto first_pair = [&](const Abstraction::CellView& view, auto accepts) -> std::int32_t {
    for (std::uint32_t u : preference)
      if (view.AllSuccessors(u, accepts)) return static_cast<std::int32_t>(u);
    return kNoInput;
  };
  auto in_basin = [&](std::uint32_t t) { return fixpoint.basin[t] != 0; };

  auto choose = [&](std::uint32_t c, const Abstraction::CellView& view) {
    if (!fixpoint.basin[c]) return;
    if (rank[c] != kUnreached) {
      choice.steps[c] = rank[c];
      if (rank[c] > 0) {
        // Strictly down the ranks: the optimal worst case, and no cycle outside the target.
        choice.input[c] = first_pair(view, [&](std::uint32_t t) { return rank[t] < rank[c]; });
      } else if (objective == Objective::kReach) {
        // H reached; keep the state in the basin if the alphabet allows it.
        choice.input[c] = first_pair(view, in_basin);
      } else {
        choice.input[c] = first_pair(view, [&](std::uint32_t t) { return fixpoint.invariant[t] != 0; });
      }
      return;
    }
    // Joined the basin only through the persistence fixpoint at outer round layer[c]: go to an
    // earlier round if possible, else (c is in H) stay within the round's set.
    choice.input[c] = first_pair(view, [&](std::uint32_t t) { return in_basin(t) && layer[t] < layer[c]; });
    if (choice.input[c] == kNoInput && h[c])
      choice.input[c] = first_pair(view, [&](std::uint32_t t) { return in_basin(t) && layer[t] <= layer[c]; });
  };
  ParallelBlocks(cells, abstraction.threads(), [&](unsigned, std::uint32_t begin, std::uint32_t end) {
    abstraction.ForEachCell(begin, end, choose);
  });
  return choice;
}

Abstraction FeedbackLoop(const Abstraction& abstraction, const std::vector<std::uint32_t>& inputs) {
  std::vector<std::vector<std::uint32_t>> successors;
  std::vector<std::uint8_t> out;
  for (std::uint32_t c = 0; c < abstraction.cell_count(); ++c) {
    const Abstraction::CellView view = abstraction.cell(c);
    successors.push_back(view.SuccessorList(inputs[c]));
    out.push_back(view.out(inputs[c]));
  }
  return Abstraction::FromSuccessors(abstraction.grid(), 1, successors, std::move(out));
}

ControllerChoice FeedbackChoice(const Abstraction& loop, const FixpointResult& fixpoint, const CellSet& h,
                                Objective objective, const std::vector<std::uint32_t>& inputs) {
  ControllerChoice choice = ChooseController(loop, fixpoint, h, objective, {0});
  for (std::uint32_t c = 0; c < loop.cell_count(); ++c)
    if (choice.input[c] != kNoInput) choice.input[c] = static_cast<std::int32_t>(inputs[c]);
  return choice;
}

FixedFeedback EvaluateFeedback(const Abstraction& abstraction, const CellSet& h, Objective objective,
                               const std::vector<std::uint32_t>& inputs) {
  const Abstraction loop = FeedbackLoop(abstraction, inputs);
  FixedFeedback result;
  result.fixpoint = Solve(loop, h, objective);
  result.choice = FeedbackChoice(loop, result.fixpoint, h, objective, inputs);
  return result;
}

runtime::ControllerTable MakeTable(const Spec& spec, const Abstraction& abstraction,
                                   const FixpointResult& fixpoint, const ControllerChoice& choice) {
  runtime::ControllerTable table;
  static_cast<runtime::TableHeader&>(table) = TableHeaderOf(spec);
  // Row-major cell ids are in lexicographic cell order, so the entries come sorted.
  const Grid& grid = abstraction.grid();
  table.Reserve(static_cast<std::size_t>(std::count(fixpoint.basin.begin(), fixpoint.basin.end(), std::uint8_t{1})));
  CellIndex cell = grid.range().lower;
  for (std::uint32_t c = 0; c < abstraction.cell_count(); ++c) {
    if (fixpoint.basin[c])
      table.Add(cell, choice.input[c], choice.steps[c] != kUnreached ? std::optional<std::uint32_t>(choice.steps[c]) : std::nullopt);
    for (std::size_t i = cell.size(); i-- > 0;) {
      if (cell[i] < grid.range().upper[i]) {
        ++cell[i];
        break;
      }
      cell[i] = grid.range().lower[i];
    }
  }
  return table;
}

}  // namespace qsc::synth
