#include "qsc/synth/certificate/certify.hpp"

#include <gtest/gtest.h>

#include <limits>
#include <random>

#include "qsc/synth/pipeline/synthesis.hpp"
#include "test_support.hpp"

namespace qsc::synth {
namespace {

Spec Canon() { return ReadSpec(QSC_SOURCE_DIR "/specs/canon_unstable.json"); }

runtime::ControllerTable CanonTable() { return Synthesize(Canon(), testing::WithoutCertificate()).table; }

// On every cell_stride-th cell of K and input_stride-th input, for every cell of the image's
// hull: the projected condition decides, and as the exact LP does; counts the pairs and meetings.
void ExpectProjectedAgreesWithLps(const Spec& spec, std::uint32_t cell_stride, std::size_t input_stride, int& decided,
                                  int& met) {
  const Grid grid(InnerCells(spec.K, spec.step, spec.offset));
  for (std::uint32_t c = 0; c < grid.size(); c += cell_stride) {
    const CellIndex cell = grid.Index(c);
    for (std::size_t u = 0; u < spec.inputs.size(); u += input_stride)
      for (const CellIndex& target : testing::HullCells(spec, cell, u)) {
        const std::optional<bool> projected = ProjectedMeets(spec, cell, u, target);
        ASSERT_TRUE(projected.has_value()) << "cell " << c;
        ASSERT_EQ(*projected, LpMeets(spec, cell, u, target)) << "cell " << c << " input " << u;
        ++decided;
        met += *projected;
      }
  }
}

// The projected meeting condition (Fourier–Motzkin) decides exactly as one exact LP per
// candidate, on random systems with disturbances, offsets and uneven data.
TEST(Certify, ProjectedConditionAgreesWithExactLps) {
  std::mt19937 rng(424242);
  int decided = 0, met = 0;
  for (int trial = 0; trial < 9; ++trial) {
    Spec spec = testing::RandomSpec(rng, 1 + trial % 3);
    if (trial % 2 == 0) spec.step[0] = spec.step[0] * Rational(2, 3);
    const std::uint32_t cell_stride = spec.n() == 3 ? 37 : spec.n() == 2 ? 7 : 2;
    ASSERT_NO_FATAL_FAILURE(ExpectProjectedAgreesWithLps(spec, cell_stride, 3, decided, met)) << "trial " << trial;
  }
  EXPECT_GT(met, decided / 10);  // both answers occur often
  EXPECT_GT(decided - met, decided / 10);
}

TEST(Certify, AcceptsTheSynthesizedController) {
  const Certificate c = Certify(Canon(), CanonTable());
  EXPECT_TRUE(c.ok) << c.failure;
  EXPECT_TRUE(c.j_covered);
  EXPECT_EQ(c.entries, 265u);
  EXPECT_EQ(c.j_cells, 169u);
  EXPECT_TRUE(c.max_steps.has_value());
}

TEST(Certify, RejectsAnInputThatLeadsOutOfTheBasin) {
  runtime::ControllerTable table = CanonTable();
  // The largest input from the corner cell of H throws the state far out of K.
  const std::size_t entry = table.Find(std::vector<std::int64_t>{3, 3});
  ASSERT_NE(entry, runtime::ControllerTable::kNotFound);
  table.set_input(entry, static_cast<std::int32_t>(table.inputs.size()) - 1);
  const Certificate c = Certify(Canon(), table);
  EXPECT_FALSE(c.ok);
  ASSERT_TRUE(c.failing_cell.has_value());
  EXPECT_EQ(*c.failing_cell, (std::vector<std::int64_t>{3, 3}));
  EXPECT_NE(c.failure.find("[3, 3] with input"), std::string::npos) << c.failure;
  EXPECT_NE(c.failure.find("can leave K"), std::string::npos) << c.failure;
}

TEST(Certify, RejectsAClaimedStepCountThatIsWrong) {
  runtime::ControllerTable table = CanonTable();
  for (std::size_t e = 0; e < table.size(); ++e)
    if (table.steps(e) && *table.steps(e) > 0) {
      table.set_steps(e, *table.steps(e) - 1);
      break;
    }
  const Certificate c = Certify(Canon(), table);
  EXPECT_FALSE(c.ok);
  EXPECT_NE(c.failure.find("claims steps"), std::string::npos) << c.failure;
}

TEST(Certify, RejectsAMissingSuccessor) {
  runtime::ControllerTable table = CanonTable();
  const std::size_t centre = table.Find(std::vector<std::int64_t>{0, 0});
  ASSERT_NE(centre, runtime::ControllerTable::kNotFound);
  table.KeepIf([&](std::size_t e) { return e != centre; });
  const Certificate c = Certify(Canon(), table);
  EXPECT_FALSE(c.ok);
  EXPECT_NE(c.failure.find("[0, 0], which has no entry"), std::string::npos) << c.failure;
}

TEST(Certify, ReportsUncoveredJCells) {
  runtime::ControllerTable table = CanonTable();
  // Drop every entry outside H: the rest is still a sound controller, but J is not covered.
  table.KeepIf([&](std::size_t e) { return std::abs(table.cell(e)[0]) <= 3 && std::abs(table.cell(e)[1]) <= 3; });
  const Certificate c = Certify(Canon(), table);
  EXPECT_TRUE(c.ok) << c.failure;
  EXPECT_FALSE(c.j_covered);
  EXPECT_EQ(c.j_cells_uncovered, 169u - 49u);
  EXPECT_FALSE(c.solves_spec());
}

// Cells spread so far apart that their bounding box would wrap 64 bits: rejected by name, no
// dense lookup array is sized from the box.
TEST(Certify, RejectsCellsFarOutsideKWithoutSizingTheirBox) {
  runtime::ControllerTable table = CanonTable();
  table.Add(std::vector<std::int64_t>{274176, 67280421310720}, 0, 1);
  table.Add(std::vector<std::int64_t>{std::numeric_limits<std::int64_t>::max(), 0}, 0, 1);
  const Certificate c = Certify(Canon(), table);
  EXPECT_FALSE(c.ok);
  EXPECT_NE(c.failure.find("is not a cell of K"), std::string::npos) << c.failure;
  EXPECT_EQ(table.Bounds().cells, std::numeric_limits<std::uint64_t>::max());  // saturated
}

TEST(Certify, RejectsATableForAnotherGrid) {
  runtime::ControllerTable table = CanonTable();
  table.step_exact[1] = "1/8";
  EXPECT_FALSE(Certify(Canon(), table).ok);
  table = CanonTable();
  table.inputs_exact[3] = {"7"};
  EXPECT_FALSE(Certify(Canon(), table).ok);
}

// The runtime runs the doubles: a double that is not the nearest double of its exact text is a
// different controller, refused by the certificate as by the readers.
TEST(Certify, RejectsDoublesThatDisagreeWithTheirExactValues) {
  runtime::ControllerTable table = CanonTable();
  ASSERT_TRUE(Certify(Canon(), table).ok);
  const std::size_t zero = 12;  // u = 0 in the alphabet -6, -5.5, ..., 6
  ASSERT_EQ(table.inputs_exact[zero][0], "0");
  table.inputs[zero][0] = 0.5;
  const Certificate c = Certify(Canon(), table);
  EXPECT_FALSE(c.ok);
  EXPECT_NE(c.failure.find("nearest double"), std::string::npos) << c.failure;
  table = CanonTable();
  table.step[0] = 0.25000000000000006;
  EXPECT_FALSE(Certify(Canon(), table).ok);
}

TEST(Certify, RejectsACycleOutsideH) {
  // x+ = x + u on a line: input 0 keeps every cell in place, a self-loop outside H.
  Spec spec;
  spec.A = {{1}};
  spec.B = {{1}};
  spec.inputs = {{Rational(0)}, {Rational(-1)}};
  spec.step = {1};
  spec.offset = {0};
  spec.K = Box{{Rational(-7, 2)}, {Rational(7, 2)}};
  spec.H = Box{{Rational(-1, 2)}, {Rational(1, 2)}};
  spec.J = spec.H;
  runtime::ControllerTable table = Synthesize(spec, testing::WithoutCertificate()).table;
  ASSERT_TRUE(Certify(spec, table).ok);
  for (std::size_t e = 0; e < table.size(); ++e) table.set_input(e, 0), table.set_steps(e, 0);
  const Certificate c = Certify(spec, table);
  EXPECT_FALSE(c.ok);
  EXPECT_NE(c.failure.find("cycle"), std::string::npos) << c.failure;
}

// Reach: a cycle through cells outside H fails even inside a component that also holds an H
// cell. x+ = x + u: cell 0 (H) with u = 1/2 reaches {0, 1}; cell 1 with u = -1/2 reaches {0, 1}.
TEST(Certify, RejectsAReachTableThatCanCircleOutsideH) {
  Spec spec;
  spec.A = {{1}};
  spec.B = {{1}};
  spec.inputs = {{Rational(-1)}, {Rational(-1, 2)}, {Rational(0)}, {Rational(1, 2)}};
  spec.step = {1};
  spec.offset = {0};
  spec.K = Box{{Rational(-7, 2)}, {Rational(7, 2)}};
  spec.H = Box{{Rational(-1, 2)}, {Rational(1, 2)}};
  spec.J = spec.H;
  spec.objective = Objective::kReach;
  runtime::ControllerTable table = Synthesize(spec, testing::WithoutCertificate()).table;
  const Certificate good = Certify(spec, table);
  ASSERT_TRUE(good.ok) << good.failure;
  const std::size_t zero = table.Find(std::vector<std::int64_t>{0}), one = table.Find(std::vector<std::int64_t>{1});
  ASSERT_NE(zero, runtime::ControllerTable::kNotFound);
  ASSERT_NE(one, runtime::ControllerTable::kNotFound);
  table.set_input(zero, 3);
  table.set_input(one, 1);
  table.set_steps(one, std::nullopt);
  const Certificate bad = Certify(spec, table);
  EXPECT_FALSE(bad.ok);
  EXPECT_NE(bad.failure.find("cell [1] lies on a closed-loop cycle"), std::string::npos) << bad.failure;
}

// With a disturbance box the certificate must account for every w: the synthesized table passes,
// and the same table checked against a wider disturbance fails.
TEST(Certify, AccountsForTheDisturbance) {
  Spec spec = ReadSpec(QSC_SOURCE_DIR "/specs/double_integrator.json");
  const runtime::ControllerTable table = Synthesize(spec, testing::WithoutCertificate()).table;
  ASSERT_TRUE(Certify(spec, table).solves_spec());
  for (auto& x : spec.disturbance->upper) x *= 20;
  for (auto& x : spec.disturbance->lower) x *= 20;
  EXPECT_FALSE(Certify(spec, table).ok);
}

// A and B pasted as full-precision doubles (a sampled system): the common denominator is far
// beyond 64 bits. The engine's controller is certified (an independent exact computation agreeing
// with the engine's), and tampered tables are still refuted, never left undecided.
TEST(Certify, DecidesAtFullPrecisionDenominators) {
  for (const char* name : {"expm_two_input", "expm_disturbed_offset"}) {
    const Spec spec = ReadSpec(std::string(QSC_SOURCE_DIR "/tests/data/") + name + ".json");
    const runtime::ControllerTable table = Synthesize(spec, testing::WithoutCertificate()).table;
    ASSERT_FALSE(table.empty()) << name;
    const Certificate good = Certify(spec, table);
    EXPECT_TRUE(good.ok) << name << ": " << good.failure;
    EXPECT_FALSE(good.undecided) << name;
    EXPECT_EQ(good.arithmetic, "gmp") << name;
    EXPECT_GT(good.transitions, good.entries) << name;

    runtime::ControllerTable wrong_steps = table;
    for (std::size_t e = 0; e < wrong_steps.size(); ++e)
      if (wrong_steps.steps(e) && *wrong_steps.steps(e) > 0) {
        wrong_steps.set_steps(e, *wrong_steps.steps(e) + 1);
        break;
      }
    const Certificate steps = Certify(spec, wrong_steps);
    EXPECT_FALSE(steps.ok) << name;
    EXPECT_FALSE(steps.undecided) << name;
    EXPECT_NE(steps.failure.find("claims steps"), std::string::npos) << steps.failure;

    // Every input of the outermost basin cell in turn: some of them lead out of the basin.
    std::size_t refuted = 0;
    for (std::size_t u = 0; u < spec.inputs.size(); ++u) {
      runtime::ControllerTable tampered = table;
      tampered.set_input(0, static_cast<std::int32_t>(u));
      const Certificate c = Certify(spec, tampered);
      EXPECT_FALSE(c.undecided) << name;
      refuted += !c.ok;
    }
    EXPECT_GT(refuted, 0u) << name;
  }
}

// The projected condition evaluated in GMP integers (denominators beyond the 128-bit bound) decides as
// one exact LP per candidate.
TEST(Certify, ProjectedConditionAgreesWithExactLpsAtLargeDenominators) {
  std::mt19937 rng(77);
  std::uniform_real_distribution<double> jitter(-1e-3, 1e-3);
  int decided = 0, met = 0;
  for (int trial = 0; trial < 4; ++trial) {
    Spec spec = testing::RandomSpec(rng, 1 + trial % 2);
    for (auto& row : spec.A)
      for (auto& a : row) a = Rational(ToDouble(a) + jitter(rng));  // the exact value of a double
    ASSERT_NO_FATAL_FAILURE(ExpectProjectedAgreesWithLps(spec, 3, 4, decided, met)) << "trial " << trial;
  }
  EXPECT_GT(met, decided / 10);
  EXPECT_GT(decided - met, decided / 10);
}

TEST(LpMeets, DecidesHalfOpenFaceContacts) {
  Spec spec;
  spec.A = {{1}};
  spec.B = {{1}};
  spec.inputs = {{Rational(1)}};
  spec.step = {1};
  spec.offset = {0};
  // [k - 1/2, k + 1/2) + 1 meets cell k + 1 only.
  EXPECT_TRUE(LpMeets(spec, {0}, 0, {1}));
  EXPECT_FALSE(LpMeets(spec, {0}, 0, {0}));
  EXPECT_FALSE(LpMeets(spec, {0}, 0, {2}));
}

}  // namespace
}  // namespace qsc::synth
