#include "qsc/runtime/closed_loop.hpp"

#include <algorithm>
#include <cmath>
#include <random>

#include "qsc/runtime/quantizer.hpp"

namespace qsc::runtime {

SimulationResult Simulate(const LinearSystem& system, const ControllerTable& table, const SimulationOptions& options) {
  const std::size_t n = system.n();
  const Quantizer quantizer = Quantizer::FromTable(table);
  SimulationResult result;
  for (std::size_t e = 0; e < table.size(); ++e)
    result.certified_max_steps = std::max(result.certified_max_steps, table.steps(e).value_or(0));
  result.steps = options.steps != 0 ? options.steps : result.certified_max_steps + 20;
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
  auto disturbance = [&] {
    std::vector<double> w;
    if (!system.W) return w;
    const bool at_vertex = vertex(rng);
    for (std::size_t i = 0; i < n; ++i) {
      const double t = at_vertex ? (coin(rng) ? 1.0 : 0.0) : unit(rng);
      w.push_back(system.W->lower[i] + t * (system.W->upper[i] - system.W->lower[i]));
    }
    return w;
  };

  for (std::uint64_t trial = 0; trial < options.trials; ++trial) {
    std::vector<double> x = initial_state(trial);
    if (table.Find(quantizer.Cell(x)) == ControllerTable::kNotFound) {
      ++result.skipped_outside_table;
      continue;
    }
    ++result.trials;
    Trajectory trajectory{x};
    const bool reach = table.objective == "reach";
    // Every visited cell promises: in H from (now + its steps) on (reach: H reached by then).
    std::optional<std::uint32_t> deadline;
    std::uint32_t last_outside_h = 0;
    bool outside_h_before = false, reached = false;
    std::optional<Violation> violation;
    for (std::uint32_t t = 0;; ++t) {
      const std::size_t entry = table.Find(quantizer.Cell(x));
      if (entry == ControllerTable::kNotFound) {
        violation = Violation{trial, t, system.K.Contains(x) ? "left the controller's domain" : "left K", {}};
        break;
      }
      if (const auto steps = table.steps(entry)) deadline = std::min(deadline.value_or(t + *steps), t + *steps);
      const bool in_h = system.H.Contains(x);
      if (!in_h) {
        last_outside_h = t;
        outside_h_before = true;
      }
      if (reach) {
        reached = reached || in_h;
        if (reached) break;  // the objective is met
        if (deadline && t >= *deadline) {
          violation = Violation{trial, t, "H not reached within its steps bound", {}};
          break;
        }
      } else if (!in_h && deadline && t >= *deadline) {
        violation = Violation{trial, t, "outside H after its steps bound", {}};
        break;
      }
      if (t == result.steps) break;
      if (table.input(entry) < 0) {
        violation = Violation{trial, t, "no input outside H", {}};
        break;
      }
      x = system.Next(x, table.inputs[static_cast<std::size_t>(table.input(entry))], disturbance());
      trajectory.push_back(x);
    }
    if (outside_h_before) result.max_steps_seen = std::max(result.max_steps_seen, last_outside_h + 1);
    if (violation) {
      ++result.violations;
      if (!result.first_violation) {
        violation->trajectory = trajectory;
        result.first_violation = std::move(violation);
      }
    }
    if (result.trajectories.size() < options.kept_trajectories) result.trajectories.push_back(std::move(trajectory));
  }
  return result;
}

}  // namespace qsc::runtime
