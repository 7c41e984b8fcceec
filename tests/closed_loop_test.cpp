#include "qsc/runtime/closed_loop.hpp"

#include <gtest/gtest.h>

#include "qsc/synth/synthesis.hpp"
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

// A hand-edited table: the origin's cell gets the largest input. The simulation must catch it.
TEST(Simulate, FindsTheViolationOfAnEditedTable) {
  Case c = Synthesized("canon_unstable.json");
  for (std::size_t e = 0; e < c.table.size(); ++e)
    if (std::abs(c.table.cell(e)[0]) <= 1 && std::abs(c.table.cell(e)[1]) <= 1)
      c.table.set_input(e, static_cast<std::int32_t>(c.table.inputs.size()) - 1);
  SimulationOptions options;
  options.trials = 2000;
  const SimulationResult r = Simulate(c.system, c.table, options);
  ASSERT_GT(r.violations, 0u);
  ASSERT_TRUE(r.first_violation.has_value());
  EXPECT_GE(r.first_violation->trajectory.states.size(), 2u);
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

}  // namespace
}  // namespace qsc::runtime
