#include "qsc/runtime/simulation/closed_loop.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <span>

#include "qsc/runtime/quantizer/quantizer.hpp"

namespace qsc::runtime {
namespace {

// The controller behind a run, for RunTrial: Reset(cell) at step 0, Step(cell) at every later step
// (the cell observed then); each is false when the table has no entry for it (outside its domain),
// else input() and steps() are those of the current entry. A policy holds the state of one run.
class TablePolicy {
 public:
  explicit TablePolicy(const ControllerTable& table) : table_(&table) {}
  bool Reset(std::span<const std::int64_t> cell) { return Find(cell); }
  bool Step(std::span<const std::int64_t> cell) { return Find(cell); }
  std::int32_t input() const { return table_->input(entry_); }
  std::optional<std::uint32_t> steps() const { return table_->steps(entry_); }

 private:
  bool Find(std::span<const std::int64_t> cell) {
    entry_ = table_->Find(cell);
    return entry_ != ControllerTable::kNotFound;
  }
  const ControllerTable* table_;
  std::size_t entry_ = ControllerTable::kNotFound;
};

// The finite-state machine of a memory table: the start node of the first cell, then the next
// node for each cell observed.
class MemoryPolicy {
 public:
  explicit MemoryPolicy(const MemoryTable& table) : table_(&table) {}
  bool Reset(std::span<const std::int64_t> cell) {
    node_ = table_->Start(cell);
    return node_ != MemoryTable::kNone;
  }
  bool Step(std::span<const std::int64_t> cell) {
    node_ = table_->Next(node_, cell);
    return node_ != MemoryTable::kNone;
  }
  std::int32_t input() const { return table_->nodes[node_].input; }
  std::optional<std::uint32_t> steps() const { return table_->nodes[node_].steps; }

 private:
  const MemoryTable* table_;
  std::uint32_t node_ = MemoryTable::kNone;
};

struct TrialEnd {
  std::optional<Violation> violation;        // trajectory left empty
  std::optional<std::uint32_t> last_outside_h;
  std::uint32_t last_step = 0;               // the step of the final state
  bool stopped = false;                      // `advance` ended the run before its last step
};

// The decisions of one run, the same for double and exact states. `cell_of(x)` is the cell of a
// state, `in_k`/`in_h` the box tests, `advance(x, input, t)` moves x to step t + 1 (false: stop
// here), `visit(t, x)` sees every state. On return x is the final state.
template <class Policy, class State, class CellOf, class InK, class InH, class Advance, class Visit>
TrialEnd RunTrial(Policy& policy, bool reach, std::uint64_t trial, std::uint32_t steps, State& x, CellOf cell_of, InK in_k,
                  InH in_h, Advance advance, Visit visit) {
  // Every visited entry promises: in H from (now + its steps) on (reach: H reached by then).
  std::optional<std::uint32_t> deadline;
  TrialEnd end;
  for (std::uint32_t t = 0;; ++t) {
    end.last_step = t;
    visit(t, x);
    const std::vector<std::int64_t> cell = cell_of(x);
    if (!(t == 0 ? policy.Reset(cell) : policy.Step(cell))) {
      end.violation = Violation{trial, t, in_k(x) ? "left the controller's domain" : "left K", {}};
      break;
    }
    if (const auto bound = policy.steps()) deadline = std::min(deadline.value_or(t + *bound), t + *bound);
    const bool inside_h = in_h(x);
    if (!inside_h) end.last_outside_h = t;
    if (reach) {
      if (inside_h) break;  // the objective is met
      if (deadline && t >= *deadline) {
        end.violation = Violation{trial, t, "H not reached within its steps bound", {}};
        break;
      }
    } else if (!inside_h && deadline && t >= *deadline) {
      end.violation = Violation{trial, t, "outside H after its steps bound", {}};
      break;
    }
    if (t == steps) break;
    if (policy.input() < 0) {
      end.violation = Violation{trial, t, "no input outside H", {}};
      break;
    }
    if (!advance(x, static_cast<std::size_t>(policy.input()), t)) {
      end.stopped = true;
      break;
    }
  }
  return end;
}

std::vector<std::int64_t> ExactCell(const RationalVector& x, const RationalVector& step, const RationalVector& offset) {
  std::vector<std::int64_t> cell(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) cell[i] = ExactAxisCell(x[i], step[i], offset[i]);
  return cell;
}

RationalVector ParsedExact(const std::vector<std::string>& texts, const char* what) {
  RationalVector values;
  for (const std::string& text : texts) {
    const std::optional<Rational> value = ParseRational(text);
    if (!value) throw TableError(std::string("the table's ") + what + " \"" + text + "\" is not an exact number");
    values.push_back(*value);
  }
  return values;
}

std::size_t Bits(const Rational& v) {
  return mpz_sizeinbase(v.get_num_mpz_t(), 2) + mpz_sizeinbase(v.get_den_mpz_t(), 2);
}

}  // namespace

std::vector<std::string> CheckTableFitsSystem(const LinearSystem& system, const TableHeader& table) {
  if (table.step.size() != system.n() || (!table.inputs.empty() && table.inputs[0].size() != system.m()))
    throw TableError("the controller's grid or alphabet does not fit the spec's dimensions");
  const ExactSystem& s = system.exact;
  auto differs = [](const std::string& table_field, const std::string& table_text, const std::string& spec_field,
                    const Rational& spec_value) {
    throw TableError("the table's " + table_field + " = " + table_text + " differs from the spec's " + spec_field + " = " +
                     spec_value.get_str() + ": a table for another grid or alphabet");
  };
  for (std::size_t i = 0; i < system.n(); ++i) {
    const std::string at = '[' + std::to_string(i) + ']';  // not "[" + …: GCC 12 -Wrestrict false positive
    if (ParseRational(table.step_exact[i]) != s.step[i]) differs("grid.step_exact" + at, table.step_exact[i], "$.output.step" + at, s.step[i]);
    if (ParseRational(table.offset_exact[i]) != s.offset[i])
      differs("grid.offset_exact" + at, table.offset_exact[i], "$.output.offset" + at, s.offset[i]);
  }
  if (table.inputs_exact.size() != s.inputs.size())
    throw TableError("the table has " + std::to_string(table.inputs_exact.size()) + " inputs, the spec's $.input " +
                     std::to_string(s.inputs.size()) + ": a table for another alphabet");
  for (std::size_t u = 0; u < s.inputs.size(); ++u)
    for (std::size_t j = 0; j < system.m(); ++j)
      if (ParseRational(table.inputs_exact[u][j]) != s.inputs[u][j])
        differs("inputs_exact[" + std::to_string(u) + "][" + std::to_string(j) + "]", table.inputs_exact[u][j],
                "input " + std::to_string(u) + " component " + std::to_string(j), s.inputs[u][j]);
  std::vector<std::string> warnings;
  if (table.spec_name != system.name)
    warnings.push_back("the table was made for spec \"" + table.spec_name + "\", the spec is \"" + system.name + "\"");
  return warnings;
}

namespace {

// The trials of both table kinds: `policy` is the table's controller (a copy runs each replay),
// `certified_max_steps` its largest bounded steps.
template <class Policy>
SimulationResult SimulateWith(const LinearSystem& system, const TableHeader& table, const Policy& policy,
                              std::uint32_t certified_max_steps, unsigned memory, const SimulationOptions& options) {
  const std::size_t n = system.n(), m = system.m();
  const ExactSystem& exact = system.exact;
  if (exact.A.size() != n || exact.B.size() != n)
    throw std::invalid_argument("Simulate: the system has no exact data (ReadSystem or FromExact make it)");
  const Quantizer quantizer = Quantizer::FromTable(table);
  const RationalVector step = ParsedExact(table.step_exact, "step"), offset = ParsedExact(table.offset_exact, "offset");
  RationalMatrix inputs;
  for (const auto& u : table.inputs_exact) inputs.push_back(ParsedExact(u, "input"));
  const bool reach = table.objective == "reach";
  SimulationResult result;
  result.memory = memory;
  result.certified_max_steps = certified_max_steps;
  result.steps = options.steps != 0 ? options.steps : result.certified_max_steps + 20;
  const std::uint64_t states = static_cast<std::uint64_t>(result.steps) + 1;
  const std::uint64_t per_plot = std::max<std::uint64_t>(options.max_trajectory_states, 1);
  result.trajectory_stride = static_cast<std::uint32_t>((states + per_plot - 1) / per_plot);
  const std::uint32_t stride = result.trajectory_stride;
  std::mt19937_64 rng(options.seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::bernoulli_distribution vertex(0.25), coin(0.5);
  const std::uint64_t corners = std::min<std::uint64_t>(1ull << n, options.trials);

  auto initial_state = [&](std::uint64_t trial) {
    std::vector<double> x(n);
    if (trial < corners) {  // the corners of J
      ++result.from_corners;
      for (std::size_t i = 0; i < n; ++i) x[i] = (trial >> i) & 1 ? system.J.upper[i] : system.J.lower[i];
      return x;
    }
    for (std::size_t i = 0; i < n; ++i) x[i] = system.J.lower[i] + unit(rng) * (system.J.upper[i] - system.J.lower[i]);
    if (trial % 2 == 0) {  // a lower cell face (it belongs to the cell under the half-open rule)
      ++result.from_lower_faces;
      for (std::size_t i = 0; i < n; ++i) {
        if (!coin(rng)) continue;
        const double k = std::floor((x[i] - table.offset[i]) / table.step[i] + 0.5);
        const double face = table.offset[i] + (k - 0.5) * table.step[i];
        if (face >= system.J.lower[i]) x[i] = face;
      }
    } else {
      ++result.from_random;
    }
    return x;
  };
  // The disturbances of the current run, n per step, kept for its exact replay.
  std::vector<double> disturbances;
  auto draw_disturbance = [&] {
    if (!system.W) return;
    const bool at_vertex = vertex(rng);
    for (std::size_t i = 0; i < n; ++i) {
      const double t = at_vertex ? (coin(rng) ? 1.0 : 0.0) : unit(rng);
      disturbances.push_back(system.W->lower[i] + t * (system.W->upper[i] - system.W->lower[i]));
    }
  };

  auto double_cell = [&](const std::vector<double>& x) { return quantizer.Cell(x); };
  auto double_in_k = [&](const std::vector<double>& x) { return system.K.Contains(x); };
  auto double_in_h = [&](const std::vector<double>& x) { return system.H.Contains(x); };
  std::vector<double> w(system.W ? n : 0);
  auto double_advance = [&](std::vector<double>& x, std::size_t input, std::uint32_t t) {
    draw_disturbance();
    std::copy_n(disturbances.begin() + static_cast<std::ptrdiff_t>(t * w.size()), w.size(), w.begin());
    x = system.Next(x, table.inputs[input], w);
    return true;
  };

  // The exact replay: the same initial state and disturbances (each double as its dyadic value,
  // clamped into W, which its nearest doubles may overshoot), the exact data, its own decisions.
  // Disturbances beyond the double run's are drawn on from the same generator.
  auto replay = [&](const std::vector<double>& x0, std::uint64_t trial, std::uint32_t flagged_step, Trajectory* record) {
    RationalVector x(x0.begin(), x0.end()), y(n);
    Rational wi;
    auto advance = [&](RationalVector& state, std::size_t input, std::uint32_t t) {
      if (t >= flagged_step)
        for (const Rational& v : state)
          if (Bits(v) > kReplayBits) return false;
      while (exact.W && disturbances.size() < (static_cast<std::size_t>(t) + 1) * n) draw_disturbance();
      for (std::size_t i = 0; i < n; ++i) {
        y[i] = 0;
        for (std::size_t j = 0; j < n; ++j) y[i] += exact.A[i][j] * state[j];
        for (std::size_t j = 0; j < m; ++j) y[i] += exact.B[i][j] * inputs[input][j];
        if (exact.W) {
          wi = disturbances[static_cast<std::size_t>(t) * n + i];
          y[i] += std::clamp(wi, exact.W->lower[i], exact.W->upper[i]);
        }
      }
      std::swap(state, y);
      return true;
    };
    auto push = [&](std::uint32_t t, const RationalVector& state) {
      record->steps.push_back(t);
      std::vector<double> d;
      for (const Rational& v : state) d.push_back(NearestDouble(v));
      record->states.push_back(std::move(d));
    };
    auto visit = [&](std::uint32_t t, const RationalVector& state) {
      if (record != nullptr && t % stride == 0) push(t, state);
    };
    Policy exact_policy = policy;
    TrialEnd end = RunTrial(
        exact_policy, reach, trial, result.steps, x, [&](const RationalVector& s) { return ExactCell(s, step, offset); },
        [&](const RationalVector& s) { return exact.K.Contains(s); }, [&](const RationalVector& s) { return exact.H.Contains(s); },
        advance, visit);
    if (record != nullptr && end.last_step % stride != 0) push(end.last_step, x);
    return end;
  };

  for (std::uint64_t trial = 0; trial < options.trials; ++trial) {
    if (options.progress && trial % 64 == 0) options.progress(trial, options.trials);
    const std::vector<double> x0 = initial_state(trial);
    Policy run_policy = policy;
    if (!run_policy.Reset(quantizer.Cell(x0))) {
      ++result.skipped_outside_table;
      continue;
    }
    ++result.trials;
    disturbances.clear();
    const bool keep = result.trajectories.size() < options.kept_trajectories;
    Trajectory trajectory;
    auto visit = [&](std::uint32_t t, const std::vector<double>& x) {
      if (!keep || t % stride != 0) return;
      trajectory.steps.push_back(t);
      trajectory.states.push_back(x);
    };
    std::vector<double> x = x0;
    TrialEnd end = RunTrial(run_policy, reach, trial, result.steps, x, double_cell, double_in_k, double_in_h, double_advance, visit);
    if (keep && end.last_step % stride != 0) {
      trajectory.steps.push_back(end.last_step);
      trajectory.states.push_back(x);
    }
    if (end.violation) {
      const Violation flagged = std::move(*end.violation);
      end = replay(x0, trial, flagged.step, nullptr);
      if (end.violation) {
        ++result.violations;
        if (!result.first_violation) {  // replayed once more to record its (thinned) trajectory
          Trajectory exact_trajectory;
          end = replay(x0, trial, flagged.step, &exact_trajectory);
          end.violation->trajectory = std::move(exact_trajectory);
          result.first_violation = std::move(end.violation);
        }
      } else {
        ++result.numerical_artefacts;
        if (end.stopped) ++result.partial_replays;
        if (!result.first_artefact) result.first_artefact = NumericalArtefact{trial, flagged.step, flagged.what, end.last_step};
      }
    }
    if (end.last_outside_h) result.max_steps_seen = std::max(result.max_steps_seen, *end.last_outside_h + 1);
    if (keep) result.trajectories.push_back(std::move(trajectory));
  }
  return result;
}

}  // namespace

SimulationResult Simulate(const LinearSystem& system, const ControllerTable& table, const SimulationOptions& options) {
  std::uint32_t certified_max_steps = 0;
  for (std::size_t e = 0; e < table.size(); ++e) certified_max_steps = std::max(certified_max_steps, table.steps(e).value_or(0));
  return SimulateWith(system, table, TablePolicy(table), certified_max_steps, 1, options);
}

SimulationResult SimulateMemory(const LinearSystem& system, const MemoryTable& table, const SimulationOptions& options) {
  std::uint32_t certified_max_steps = 0;
  for (const MemoryNode& node : table.nodes) certified_max_steps = std::max(certified_max_steps, node.steps.value_or(0));
  return SimulateWith(system, table, MemoryPolicy(table), certified_max_steps, table.memory, options);
}

}  // namespace qsc::runtime
