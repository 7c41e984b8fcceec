#pragma once
/// Closed-loop simulation on the concrete system: real-valued state (double), quantized output,
/// table input, w drawn in W (vertices included). The verification side of a certified table.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "qsc/runtime/system.hpp"
#include "qsc/runtime/table.hpp"

namespace qsc::runtime {

struct SimulationOptions {
  std::uint64_t trials = 10000;
  std::uint32_t steps = 0;  // 0: the table's largest bounded steps + 20
  std::uint64_t seed = 1;
  std::size_t kept_trajectories = 12;  // stored for plots
};

using Trajectory = std::vector<std::vector<double>>;

struct Violation {
  std::uint64_t trial = 0;
  std::uint32_t step = 0;
  std::string what;  // "left K", "left the controller's domain", "outside H after its steps bound"
  Trajectory trajectory;  // up to and including the offending state
};

struct SimulationResult {
  std::uint64_t trials = 0;
  std::uint32_t steps = 0;
  std::uint64_t from_corners = 0, from_lower_faces = 0, from_random = 0;
  std::uint64_t skipped_outside_table = 0;  // initial states in J whose cell has no entry
  std::uint64_t violations = 0;
  std::optional<Violation> first_violation;
  std::uint32_t certified_max_steps = 0;  // the table's largest bounded steps
  std::uint32_t max_steps_seen = 0;       // latest step after which a trajectory stayed in H
  std::vector<Trajectory> trajectories;
};

SimulationResult Simulate(const LinearSystem& system, const ControllerTable& table, const SimulationOptions& options);

}  // namespace qsc::runtime
