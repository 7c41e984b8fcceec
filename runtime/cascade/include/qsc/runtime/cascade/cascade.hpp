#pragma once
/// The cascade: a supervisor of memory L (a qsc table) that sees only the quantized position of
/// the rotor every period T and sends acceleration levels, over the 1 kHz friction-identifying
/// tracking loop that follows the reference those symbols generate (SymbolReference).
///
/// The supervisor's model is x+ = A x + B a + w with x = (q, v): the disk's position q [deg] and
/// the reference generator's velocity v [deg/s], the velocity the disk is commanded to move at
/// (the disk's own differs from it by the tracking error's rate ė). Each period starts at the
/// disk's measured position, so w = (e(t+T) − e(t), 0) with e = q − q_ref the inner loop's
/// tracking error over that period (e(t) is the encoder's rounding). The guarantee of the table
/// holds as long as every w lies in the spec's box W.

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "qsc/runtime/friction/testbed.hpp"
#include "qsc/runtime/simulation/system.hpp"
#include "qsc/runtime/tables/memory_table.hpp"

namespace qsc::runtime::cascade {

/// The reference generator a spec describes: A = [[1, T(1+λ)/2], [0, λ]], B = [[T²/2], [T]].
struct Generator {
  double period = 0.05, leak = 0.5;
};

/// The generator of a spec's A and B (exactly of that form, 0 ≤ λ < 1); SystemError naming
/// $.system.A or $.system.B otherwise.
Generator GeneratorOf(const ExactSystem& system);

/// How the disturbance box W is measured: random symbol sequences (the supervisor's alphabet,
/// drawn uniformly each period) from random states of J, plus the sequences that stay at an
/// extreme level or alternate between the two extremes.
struct MeasurementConfig {
  std::uint32_t sequences = 200;
  double duration = 8;  // seconds of symbols per sequence
  std::uint64_t seed = 7;
  double margin = 1.5;  // W = margin × the largest measured |w|
};

struct CascadeConfig {
  friction::TestbedConfig testbed;
  bool load = false;  // the loaded plant and experiment 2's gains
  std::filesystem::path supervisor_spec;
  std::vector<friction::ControllerKind> inner = {friction::ControllerKind::kProposed, friction::ControllerKind::kPD};
  std::uint32_t random_trials = 100;
  std::uint64_t seed = 1;
  double run_in = 2;  // seconds from rest to the initial state
  double hold = 2;    // seconds after the start node's certified steps in which the disk must stay in H
  MeasurementConfig measurement;
};

/// Throws friction::ConfigError naming the JSON path; paths in the config are relative to its file.
CascadeConfig ReadCascadeConfig(const std::filesystem::path& path);
CascadeConfig ParseCascadeConfig(const std::string& json_text, const std::filesystem::path& directory);

/// The supervisor's model and table, checked against each other and against the generator form.
struct Supervisor {
  LinearSystem system;
  Generator generator;
  MemoryTable table;
};

/// A disk state (degrees, degrees per second) at a supervisor instant.
using ModelState = std::array<double, 2>;

struct Trace {
  std::vector<double> t;                      // supervisor instants [s], from the supervisor's start
  std::vector<ModelState> x;                  // the model state (q, v) at those instants
  std::vector<double> disk_velocity;          // the disk's own velocity there [deg/s]
  std::vector<double> acceleration;           // the symbol sent there
  std::vector<ModelState> w;                  // realised disturbance of the period ending there
  std::vector<double> t_fine, error;          // the inner loop: e = q − q_ref [deg], thinned
};

struct Trial {
  ModelState start{};  // the state asked for (the run-in reaches it up to the tracking error)
  std::string violation;  // empty, "left K", "window outside the table", "outside H after its steps bound"
  double violation_time = 0;
  ModelState violation_state{};
  std::uint32_t certified_steps = 0;  // of the start node
  std::optional<double> time_into_h;  // first instant from which the disk stays in H to the end
  double max_error = 0, max_error_rate = 0;  // |e| [deg], |ė| [deg/s] after the run-in
  ModelState max_w{};                  // |w₁|, |w₂|
  double max_disk_speed_in_h = 0;      // |q̇| of the disk at the instants from the certified steps on
  std::uint32_t periods_outside_w = 0;
  std::optional<double> first_outside_w;  // instant [s]
};

struct InnerLoopResult {
  friction::ControllerKind kind;
  std::vector<Trial> trials;
  std::uint64_t violations = 0;
  std::optional<std::size_t> first_violation;  // index into trials
  std::vector<std::size_t> traced;             // trials with a trace
  std::vector<Trace> traces;
  bool guarantee_holds() const { return violations == 0; }
};

struct CascadeResult {
  std::vector<ModelState> starts;  // corners of J, then random states
  std::vector<InnerLoopResult> inner;
};

Supervisor LoadSupervisor(const std::filesystem::path& spec, const std::filesystem::path& table);

/// Runs every inner loop of the config from every start (corners of J and random states) on
/// `threads` threads; the result does not depend on the thread count.
CascadeResult RunCascade(const CascadeConfig& config, const Supervisor& supervisor, unsigned threads);

struct Measurement {
  friction::ControllerKind kind;
  std::uint32_t sequences = 0;
  double max_error = 0, max_error_rate = 0;  // |e|, |ė| after the run-in
  ModelState max_w{};                        // the realised |w|
  ModelState suggested{};                    // margin × max_w, rounded up to two significant digits
};

/// Measures the tracking error of each inner loop of the config over the symbol sequences of the
/// supervisor's alphabet (MeasurementConfig), open loop.
std::vector<Measurement> MeasureDisturbance(const CascadeConfig& config, const LinearSystem& system, unsigned threads);

}  // namespace qsc::runtime::cascade
