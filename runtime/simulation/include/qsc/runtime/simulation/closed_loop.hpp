#pragma once
/// Closed-loop simulation on the concrete system: real-valued state (double), quantized output,
/// table input, w drawn in W (vertices included). The verification side of a certified table.
/// Every run the double simulation flags is replayed in exact rational arithmetic; only what the
/// exact replay confirms is reported as a violation.

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "qsc/runtime/simulation/system.hpp"
#include "qsc/runtime/tables/memory_table.hpp"
#include "qsc/runtime/tables/table.hpp"

namespace qsc::runtime {

struct SimulationOptions {
  std::uint64_t trials = 10000;
  std::uint32_t steps = 0;  // 0: the table's largest bounded steps + 20
  std::uint64_t seed = 1;
  std::size_t kept_trajectories = 12;    // stored for plots
  std::size_t max_trajectory_states = 1000;  // kept trajectories are thinned to about this many states
  /// Called with (trials done, trials) every 64 trials and at the end (a progress line).
  std::function<void(std::uint64_t, std::uint64_t)> progress;
};

/// Visited states (doubles; nearest doubles of the exact states for exact replays) at the given
/// steps: every `stride`-th step and the last one.
struct Trajectory {
  std::vector<std::uint32_t> steps;
  std::vector<std::vector<double>> states;
  bool operator==(const Trajectory&) const = default;
};

struct Violation {
  std::uint64_t trial = 0;
  std::uint32_t step = 0;
  std::string what;  // "left K", "left the controller's domain", "outside H after its steps bound"
  Trajectory trajectory;  // up to and including the offending state
};

/// A run the double simulation flagged that its exact replay does not confirm.
struct NumericalArtefact {
  std::uint64_t trial = 0;
  std::uint32_t step = 0;   // where the double run flagged it
  std::string what;         // what the double run saw
  std::uint32_t exact_steps = 0;  // steps the exact replay ran without a violation
};

struct SimulationResult {
  unsigned memory = 1;  // of the table run (1: memoryless)
  std::uint64_t trials = 0;
  std::uint32_t steps = 0;
  std::uint64_t from_corners = 0, from_lower_faces = 0, from_random = 0;
  std::uint64_t skipped_outside_table = 0;  // initial states in J whose cell has no entry (no start node)
  std::uint64_t violations = 0;             // confirmed by the exact replay
  std::uint64_t numerical_artefacts = 0;    // flagged in double, not confirmed exactly
  std::uint64_t partial_replays = 0;        // artefacts whose replay stopped early (see kReplayBits)
  std::optional<Violation> first_violation;
  std::optional<NumericalArtefact> first_artefact;
  std::uint32_t certified_max_steps = 0;  // the table's largest bounded steps (over its nodes)
  std::uint32_t max_steps_seen = 0;       // latest step after which a trajectory stayed in H
  std::uint32_t trajectory_stride = 1;    // of the kept and the violation trajectories
  std::vector<Trajectory> trajectories;
};

/// Past the step the double run flagged, the exact replay goes on only while every coordinate's
/// numerator and denominator stay below this many bits (denominators grow with every step).
inline constexpr std::size_t kReplayBits = 4096;

/// Throws TableError when the table is for another grid (exact step and offset) or alphabet (exact
/// inputs, in order) than the system's; returns warnings (the table names another spec). For both
/// table kinds (memoryless and memory tables).
std::vector<std::string> CheckTableFitsSystem(const LinearSystem& system, const TableHeader& table);

/// The system needs its exact data (ReadSystem, FromExact); the table its exact fields.
SimulationResult Simulate(const LinearSystem& system, const ControllerTable& table, const SimulationOptions& options);

/// The same trials (initial states, disturbances, exact replay, thinning) for a memory table: at
/// step 0 the node is the start node of the observed cell (none: the initial state is skipped,
/// `skipped_outside_table`), then the next node for each cell observed (none: "left the
/// controller's domain", or "left K"); the exact replay runs the same machine on exact cells.
/// Every visited node promises H from (now + its steps) on, as a cell does for Simulate.
SimulationResult SimulateMemory(const LinearSystem& system, const MemoryTable& table, const SimulationOptions& options);

}  // namespace qsc::runtime
