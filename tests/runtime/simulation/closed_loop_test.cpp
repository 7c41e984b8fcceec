#include "qsc/runtime/simulation/closed_loop.hpp"

#include <gtest/gtest.h>

#include <algorithm>

#include "memory_table_builder.hpp"
#include "qsc/synth/pipeline/synthesis.hpp"
#include "test_support.hpp"

namespace qsc::runtime {
namespace {

struct Case {
  LinearSystem system;
  ControllerTable table;
};

Case Synthesized(const std::string& spec_file) {
  const synth::Spec spec = synth::ReadSpec(std::string(QSC_SOURCE_DIR) + "/specs/" + spec_file);
  return {synth::ToRuntimeSystem(spec), synth::Synthesize(spec, synth::testing::WithoutCertificate()).table};
}

// A plain rational closed loop without disturbance, written without the runtime's replay: the
// step of the first violation from x0 (left the table, or outside H after a visited cell's bound).
std::optional<std::uint32_t> ExactViolationStep(const synth::Spec& spec, const ControllerTable& table,
                                                const std::vector<double>& x0, std::uint32_t steps) {
  synth::RationalVector x(x0.begin(), x0.end());
  std::optional<std::uint32_t> deadline;
  for (std::uint32_t t = 0;; ++t) {
    std::vector<std::int64_t> cell;
    for (std::size_t i = 0; i < x.size(); ++i)
      cell.push_back(synth::Floor((x[i] - spec.offset[i]) / spec.step[i] + synth::Rational(1, 2)).get_si());
    const std::size_t e = table.Find(cell);
    if (e == ControllerTable::kNotFound) return t;
    if (table.steps(e)) deadline = std::min(deadline.value_or(t + *table.steps(e)), t + *table.steps(e));
    bool in_h = true;
    for (std::size_t i = 0; i < x.size(); ++i) in_h = in_h && spec.H.lower[i] <= x[i] && x[i] <= spec.H.upper[i];
    if (!in_h && deadline && t >= *deadline) return t;
    if (t == steps) return std::nullopt;
    const synth::RationalVector& u = spec.inputs[static_cast<std::size_t>(table.input(e))];
    synth::RationalVector y(x.size(), synth::Rational(0));
    for (std::size_t i = 0; i < x.size(); ++i) {
      for (std::size_t j = 0; j < x.size(); ++j) y[i] += spec.A[i][j] * x[j];
      for (std::size_t j = 0; j < u.size(); ++j) y[i] += spec.B[i][j] * u[j];
    }
    x = y;
  }
}

TEST(Simulate, CertifiedTablesHaveNoViolations) {
  for (const char* spec : {"canon_unstable.json", "double_integrator.json", "canon3.json", "scalar_unstable.json",
                           "two_input.json"}) {
    SCOPED_TRACE(spec);
    const Case c = Synthesized(spec);
    SimulationOptions options;
    options.trials = 3000;
    options.seed = 17;
    const SimulationResult r = Simulate(c.system, c.table, options);
    EXPECT_EQ(r.violations, 0u) << (r.first_violation ? r.first_violation->what : "");
    EXPECT_EQ(r.trials + r.skipped_outside_table, options.trials);
    EXPECT_LE(r.max_steps_seen, r.certified_max_steps);
    EXPECT_GT(r.from_lower_faces, 0u);
    EXPECT_EQ(r.from_corners, 1u << c.system.n());
  }
}

// A hand-edited table: the origin's cell gets the largest input. The simulation must catch it, as
// a violation the exact replay confirms, at the step an independent rational loop finds.
TEST(Simulate, FindsTheViolationOfAnEditedTable) {
  const synth::Spec spec = synth::ReadSpec(std::string(QSC_SOURCE_DIR) + "/specs/canon_unstable.json");
  Case c = Synthesized("canon_unstable.json");
  for (std::size_t e = 0; e < c.table.size(); ++e)
    if (std::abs(c.table.cell(e)[0]) <= 1 && std::abs(c.table.cell(e)[1]) <= 1)
      c.table.set_input(e, static_cast<std::int32_t>(c.table.inputs.size()) - 1);
  SimulationOptions options;
  options.trials = 2000;
  const SimulationResult r = Simulate(c.system, c.table, options);
  ASSERT_GT(r.violations, 0u);
  ASSERT_TRUE(r.first_violation.has_value());
  const Trajectory& t = r.first_violation->trajectory;
  ASSERT_GE(t.states.size(), 2u);
  EXPECT_EQ(t.steps.back(), r.first_violation->step);
  EXPECT_EQ(ExactViolationStep(spec, c.table, t.states.front(), r.steps), r.first_violation->step);
}

// canon_unstable scaled by 1e-3: the double update rounds across cell faces (x+ = Ax + Bu with
// decimal data), so the double run flags runs of the correct controller. The exact replay clears
// them, and an independent rational loop from the same initial state agrees.
TEST(Simulate, ReplaysFlaggedRunsExactly) {
  const synth::Spec spec = synth::ReadSpec(std::string(QSC_SOURCE_DIR) + "/tests/data/canon_unstable_milli.json");
  const LinearSystem system = synth::ToRuntimeSystem(spec);
  const ControllerTable table = synth::Synthesize(spec, synth::testing::WithoutCertificate()).table;
  SimulationOptions options;
  options.trials = 10000;
  options.kept_trajectories = options.trials;  // trajectories[k] is run k: no initial state is skipped
  const SimulationResult r = Simulate(system, table, options);
  ASSERT_EQ(r.skipped_outside_table, 0u);
  EXPECT_EQ(r.violations, 0u) << (r.first_violation ? r.first_violation->what : "");
  ASSERT_GT(r.numerical_artefacts, 0u);
  ASSERT_TRUE(r.first_artefact.has_value());
  EXPECT_EQ(r.first_artefact->exact_steps, r.steps);  // replayed to the end: denominators stay small
  const Trajectory& flagged = r.trajectories[r.first_artefact->trial];
  EXPECT_EQ(flagged.steps.back(), r.first_artefact->step);  // the double run stopped there
  EXPECT_LT(r.first_artefact->step, r.steps);
  EXPECT_EQ(ExactViolationStep(spec, table, flagged.states.front(), r.steps), std::nullopt);
}

TEST(CheckTableFitsSystem, RefusesAnotherGridOrAlphabetAndWarnsOfAnotherName) {
  synth::Spec spec = synth::ReadSpec(std::string(QSC_SOURCE_DIR) + "/specs/canon_unstable.json");
  const ControllerTable table = synth::Synthesize(spec, synth::testing::WithoutCertificate()).table;
  EXPECT_TRUE(CheckTableFitsSystem(synth::ToRuntimeSystem(spec), table).empty());
  auto error = [&](const synth::Spec& other) {
    try {
      CheckTableFitsSystem(synth::ToRuntimeSystem(other), table);
    } catch (const TableError& e) {
      return std::string(e.what());
    }
    return std::string("(accepted)");
  };
  synth::Spec half = spec;
  half.offset[0] = synth::Rational(1, 8);  // half a cell
  EXPECT_NE(error(half).find("grid.offset_exact[0] = 0 differs from the spec's $.output.offset[0] = 1/8"), std::string::npos)
      << error(half);
  synth::Spec finer = spec;
  finer.step[1] = synth::Rational(1, 8);
  EXPECT_NE(error(finer).find("grid.step_exact[1]"), std::string::npos) << error(finer);
  synth::Spec reversed = spec;
  std::reverse(reversed.inputs.begin(), reversed.inputs.end());  // same values, another order
  EXPECT_NE(error(reversed).find("inputs_exact[0][0] = -6 differs"), std::string::npos) << error(reversed);
  synth::Spec fewer = spec;
  fewer.inputs.pop_back();
  EXPECT_NE(error(fewer).find("another alphabet"), std::string::npos) << error(fewer);
  synth::Spec renamed = spec;
  renamed.name = "other";
  const std::vector<std::string> warnings = CheckTableFitsSystem(synth::ToRuntimeSystem(renamed), table);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("\"canon_unstable\""), std::string::npos) << warnings[0];
}

TEST(Simulate, RunsNothingFromAnEmptyTable) {
  Case c = Synthesized("canon_unstable.json");
  c.table.KeepIf([](std::size_t) { return false; });
  SimulationOptions options;
  options.trials = 100;
  const SimulationResult r = Simulate(c.system, c.table, options);
  EXPECT_EQ(r.trials, 0u);
  EXPECT_EQ(r.skipped_outside_table, 100u);
}

// Long runs are plotted thinned: every stride-th state and the last, at most about 1000 per run.
TEST(Simulate, ThinsLongTrajectories) {
  const Case c = Synthesized("canon_unstable.json");
  SimulationOptions options;
  options.trials = 8;
  options.steps = 100000;
  const SimulationResult r = Simulate(c.system, c.table, options);
  EXPECT_EQ(r.trajectory_stride, 101u);  // ceil(100001 / 1000)
  ASSERT_EQ(r.trajectories.size(), 8u);
  for (const Trajectory& t : r.trajectories) {
    ASSERT_EQ(t.steps.size(), t.states.size());
    EXPECT_LE(t.states.size(), 1001u);
    EXPECT_EQ(t.steps.front(), 0u);
    EXPECT_EQ(t.steps.back(), 100000u);
    EXPECT_TRUE(std::is_sorted(t.steps.begin(), t.steps.end()));
  }
}

// Reach: x+ = x + u reaches H = cell 0 from the right; a table whose inputs never move is caught.
TEST(Simulate, ChecksThatReachTablesReachH) {
  synth::Spec spec;
  spec.name = "line";
  spec.A = {{1}};
  spec.B = {{1}};
  spec.inputs = {{synth::Rational(-1)}, {synth::Rational(0)}};
  spec.step = {1};
  spec.offset = {0};
  spec.K = synth::Box{{synth::Rational(-7, 2)}, {synth::Rational(7, 2)}};
  spec.H = synth::Box{{synth::Rational(-1, 2)}, {synth::Rational(1, 2)}};
  spec.J = synth::Box{{synth::Rational(0)}, {synth::Rational(3)}};
  spec.objective = synth::Objective::kReach;
  const LinearSystem system = synth::ToRuntimeSystem(spec);
  ControllerTable table = synth::Synthesize(spec, synth::testing::WithoutCertificate()).table;
  SimulationOptions options;
  options.trials = 500;
  EXPECT_EQ(Simulate(system, table, options).violations, 0u);
  for (std::size_t e = 0; e < table.size(); ++e)
    if (table.cell(e)[0] > 0) table.set_input(e, 1);  // stay put
  const SimulationResult r = Simulate(system, table, options);
  ASSERT_GT(r.violations, 0u);
  ASSERT_TRUE(r.first_violation.has_value());
  EXPECT_EQ(r.first_violation->what, "H not reached within its steps bound");
}

// With an adversarial disturbance the trajectory depends on w; the same seed gives the same runs.
TEST(Simulate, IsDeterministicForASeed) {
  const Case c = Synthesized("double_integrator.json");
  SimulationOptions options;
  options.trials = 50;
  options.seed = 5;
  const SimulationResult a = Simulate(c.system, c.table, options), b = Simulate(c.system, c.table, options);
  ASSERT_EQ(a.trajectories.size(), b.trajectories.size());
  for (std::size_t i = 0; i < a.trajectories.size(); ++i) EXPECT_EQ(a.trajectories[i], b.trajectories[i]);
}

// ---------------------------------------------------------------- memory tables

synth::Spec MemoryScalar() { return synth::ReadSpec(std::string(QSC_SOURCE_DIR) + "/specs/memory_scalar.json"); }

// memory_scalar with A = -2, w in [0, 1/4] and H = [-5/4, 5/4].
synth::Spec MemoryScalarNegativeDisturbed() {
  synth::Spec spec = MemoryScalar();
  spec.name = "memory_scalar_negative";
  spec.A = {{synth::Rational(-2)}};
  spec.disturbance = synth::Box{{synth::Rational(0)}, {synth::Rational(1, 4)}};
  spec.H = synth::Box{{synth::Rational(-5, 4)}, {synth::Rational(5, 4)}};
  return spec;
}

// A J over all of K's cells, most of them outside H: the runs use the nodes' step bounds.
synth::Spec WithWideJ(synth::Spec spec) {
  spec.name += "_wide_J";
  spec.J = synth::Box{{synth::Rational(-12, 5)}, {synth::Rational(12, 5)}};
  return spec;
}

// A memoryless table as a memory-1 machine: one start node per entry, and from every node the
// next node of every cell of the table (its start node), so that Next finds what Find finds.
MemoryTable AsMemoryOne(const ControllerTable& table) {
  MemoryTable memory;
  static_cast<TableHeader&>(memory) = table;
  memory.memory = 1;
  std::vector<std::pair<std::vector<std::int64_t>, std::uint32_t>> all;
  for (std::size_t e = 0; e < table.size(); ++e)
    all.emplace_back(std::vector<std::int64_t>(table.cell(e).begin(), table.cell(e).end()), static_cast<std::uint32_t>(e));
  for (std::size_t e = 0; e < table.size(); ++e)
    memory.nodes.push_back(MemoryNode{all[e].first, {}, table.input(e), table.steps(e), all});
  EXPECT_TRUE(memory.Index());
  return memory;
}

void ExpectSameResult(const SimulationResult& a, const SimulationResult& b) {
  EXPECT_EQ(a.trials, b.trials);
  EXPECT_EQ(a.steps, b.steps);
  EXPECT_EQ(a.from_corners, b.from_corners);
  EXPECT_EQ(a.from_lower_faces, b.from_lower_faces);
  EXPECT_EQ(a.from_random, b.from_random);
  EXPECT_EQ(a.skipped_outside_table, b.skipped_outside_table);
  EXPECT_EQ(a.violations, b.violations);
  EXPECT_EQ(a.numerical_artefacts, b.numerical_artefacts);
  EXPECT_EQ(a.partial_replays, b.partial_replays);
  EXPECT_EQ(a.certified_max_steps, b.certified_max_steps);
  EXPECT_EQ(a.max_steps_seen, b.max_steps_seen);
  EXPECT_EQ(a.trajectory_stride, b.trajectory_stride);
  EXPECT_EQ(a.trajectories, b.trajectories);
  ASSERT_EQ(a.first_violation.has_value(), b.first_violation.has_value());
  if (a.first_violation) {
    EXPECT_EQ(a.first_violation->trial, b.first_violation->trial);
    EXPECT_EQ(a.first_violation->step, b.first_violation->step);
    EXPECT_EQ(a.first_violation->what, b.first_violation->what);
    EXPECT_EQ(a.first_violation->trajectory, b.first_violation->trajectory);
  }
  ASSERT_EQ(a.first_artefact.has_value(), b.first_artefact.has_value());
  if (a.first_artefact) {
    EXPECT_EQ(a.first_artefact->trial, b.first_artefact->trial);
    EXPECT_EQ(a.first_artefact->step, b.first_artefact->step);
    EXPECT_EQ(a.first_artefact->what, b.first_artefact->what);
    EXPECT_EQ(a.first_artefact->exact_steps, b.first_artefact->exact_steps);
  }
}

// Memory tables built from the independent reference, at memory 2 and 3, of memory_scalar (no
// memoryless controller covers its J) and of its disturbed negative-A variant: 10^4 runs each
// from J, none skipped, no confirmed violation, H within the certified steps (also from a J over
// all of K, where the runs start outside H).
TEST(SimulateMemory, ReferenceTablesHaveNoViolations) {
  for (const synth::Spec& spec : {MemoryScalar(), MemoryScalarNegativeDisturbed(), WithWideJ(MemoryScalar()),
                                  WithWideJ(MemoryScalarNegativeDisturbed())})
    for (const unsigned memory : {2u, 3u}) {
      SCOPED_TRACE(spec.name + " memory " + std::to_string(memory));
      const MemoryTable table = synth::testing::ReferenceMemoryTable(spec, memory);
      const LinearSystem system = synth::ToRuntimeSystem(spec);
      EXPECT_TRUE(CheckTableFitsSystem(system, table).empty());
      SimulationOptions options;
      options.trials = 10000;
      options.seed = 3;
      const SimulationResult r = SimulateMemory(system, table, options);
      EXPECT_EQ(r.memory, memory);
      EXPECT_EQ(r.skipped_outside_table, 0u);
      EXPECT_EQ(r.trials, 10000u);
      EXPECT_EQ(r.violations, 0u) << (r.first_violation ? r.first_violation->what : "");
      EXPECT_GT(r.certified_max_steps, 0u);
      EXPECT_LE(r.max_steps_seen, r.certified_max_steps);
      if (spec.name.ends_with("_wide_J")) EXPECT_GT(r.max_steps_seen, 0u);
      EXPECT_EQ(r.from_corners, 2u);
      EXPECT_GT(r.from_lower_faces, 0u);
      EXPECT_EQ(r.partial_replays, 0u);
    }
}

// The start node of cell 0 gets u = 3: from [-1/2, 1/2) the state goes to 2x + 3 (-2x + 3 + w), out
// of K = [-5/2, 5/2] from x >= -1/4 (x <= 1/4), else to a cell the node has no next node for. The
// simulation finds it as a violation its exact replay confirms.
TEST(SimulateMemory, FindsTheViolationOfATamperedTable) {
  for (const synth::Spec& spec : {MemoryScalar(), MemoryScalarNegativeDisturbed()})
    for (const unsigned memory : {2u, 3u}) {
      SCOPED_TRACE(spec.name + " memory " + std::to_string(memory));
      MemoryTable table = synth::testing::ReferenceMemoryTable(spec, memory);
      const std::uint32_t start = table.Start(std::vector<std::int64_t>{0});
      ASSERT_NE(start, MemoryTable::kNone);
      ASSERT_NE(table.nodes[start].input, 12);
      table.nodes[start].input = 12;  // u = 3, the largest input
      SimulationOptions options;
      options.trials = 2000;
      const SimulationResult r = SimulateMemory(synth::ToRuntimeSystem(spec), table, options);
      ASSERT_GT(r.violations, 0u);
      ASSERT_TRUE(r.first_violation.has_value());
      const Violation& v = *r.first_violation;
      EXPECT_EQ(v.step, 1u);
      EXPECT_TRUE(v.what == "left K" || v.what == "left the controller's domain") << v.what;
      ASSERT_EQ(v.trajectory.states.size(), 2u);
      EXPECT_EQ(v.trajectory.steps.back(), v.step);
      const double x0 = v.trajectory.states[0][0], x1 = v.trajectory.states[1][0];
      EXPECT_TRUE(-0.5 <= x0 && x0 < 0.5) << x0;
      EXPECT_EQ(v.what == "left K", x1 > 2.5) << x1;
      // Without a disturbance the exact successor is known: 2 x0 + 3.
      if (!spec.disturbance) EXPECT_EQ(x1, 2 * x0 + 3);
    }
}

// A node's steps is a deadline for H: start nodes claiming 0 steps outside H are caught at step 0.
TEST(SimulateMemory, ChecksTheNodesStepBounds) {
  const synth::Spec spec = WithWideJ(MemoryScalar());
  MemoryTable table = synth::testing::ReferenceMemoryTable(spec, 2);
  for (MemoryNode& node : table.nodes)
    if (node.cells.size() == 1) node.steps = 0;
  SimulationOptions options;
  options.trials = 200;
  const SimulationResult r = SimulateMemory(synth::ToRuntimeSystem(spec), table, options);
  ASSERT_GT(r.violations, 0u);
  EXPECT_EQ(r.first_violation->what, "outside H after its steps bound");
  EXPECT_EQ(r.first_violation->step, 0u);
  EXPECT_GT(std::abs(r.first_violation->trajectory.states.back()[0]), 1.0);
}

// At memory 1 the machine is the memoryless table: the same trials, violations, artefacts and
// trajectories as Simulate, for certified tables, an edited one and flagged runs replayed exactly.
TEST(SimulateMemory, AtMemoryOneReproducesSimulate) {
  struct Run {
    std::string spec;
    bool edited;
    std::uint64_t trials;
  };
  for (const Run& run : {Run{"specs/canon_unstable.json", false, 3000}, Run{"specs/canon_unstable.json", true, 3000},
                         Run{"specs/double_integrator.json", false, 2000}, Run{"tests/data/canon_unstable_milli.json", false, 3000}}) {
    SCOPED_TRACE(run.spec + (run.edited ? " (edited)" : ""));
    const synth::Spec spec = synth::ReadSpec(std::string(QSC_SOURCE_DIR) + "/" + run.spec);
    ControllerTable table = synth::Synthesize(spec, synth::testing::WithoutCertificate()).table;
    if (run.edited)
      for (std::size_t e = 0; e < table.size(); ++e)
        if (std::abs(table.cell(e)[0]) <= 1 && std::abs(table.cell(e)[1]) <= 1)
          table.set_input(e, static_cast<std::int32_t>(table.inputs.size()) - 1);
    const LinearSystem system = synth::ToRuntimeSystem(spec);
    SimulationOptions options;
    options.trials = run.trials;
    options.seed = 11;
    const SimulationResult expected = Simulate(system, table, options);
    const SimulationResult r = SimulateMemory(system, AsMemoryOne(table), options);
    EXPECT_EQ(r.memory, 1u);
    ExpectSameResult(r, expected);
    if (run.edited) EXPECT_GT(r.violations, 0u);
    if (run.spec.find("milli") != std::string::npos) EXPECT_GT(r.numerical_artefacts, 0u);  // replayed exactly
  }
}

TEST(SimulateMemory, RunsNothingWithoutStartNodesAndRefusesAnotherGrid) {
  const synth::Spec spec = MemoryScalar();
  MemoryTable table = synth::testing::ReferenceMemoryTable(spec, 2);
  // Only windows of two cells: no initial state has a node.
  std::erase_if(table.nodes, [](const MemoryNode& node) { return node.cells.size() == 1; });
  for (MemoryNode& node : table.nodes) node.next.clear();
  ASSERT_TRUE(table.Index());
  SimulationOptions options;
  options.trials = 100;
  const SimulationResult r = SimulateMemory(synth::ToRuntimeSystem(spec), table, options);
  EXPECT_EQ(r.trials, 0u);
  EXPECT_EQ(r.skipped_outside_table, 100u);
  synth::Spec shifted = spec;
  shifted.offset[0] = synth::Rational(1, 2);
  EXPECT_THROW(CheckTableFitsSystem(synth::ToRuntimeSystem(shifted), table), TableError);
  synth::Spec renamed = spec;
  renamed.name = "other";
  EXPECT_EQ(CheckTableFitsSystem(synth::ToRuntimeSystem(renamed), table).size(), 1u);
}

}  // namespace
}  // namespace qsc::runtime
