#include "qsc/runtime/cascade/cascade.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>

#include "qsc/runtime/base/rational.hpp"

namespace qsc::runtime::cascade {
namespace {

namespace fs = std::filesystem;
using friction::ConfigError;
using friction::ControllerKind;

const fs::path kExample = fs::path(QSC_SOURCE_DIR) / "examples" / "cascade_rotor";

Rational Q(const char* text) { return *ParseRational(text); }

ExactSystem GeneratorSystem(const char* a01, const char* leak, const char* b0, const char* b1) {
  ExactSystem s;
  s.A = {{Q("1"), Q(a01)}, {Q("0"), Q(leak)}};
  s.B = {{Q(b0)}, {Q(b1)}};
  return s;
}

TEST(Cascade, GeneratorOfReadsPeriodAndLeakExactly) {
  const Generator g = GeneratorOf(GeneratorSystem("3/80", "1/2", "1/800", "1/20"));
  EXPECT_EQ(g.period, 0.05);
  EXPECT_EQ(g.leak, 0.5);
  EXPECT_EQ(GeneratorOf(GeneratorSystem("1/40", "0", "1/800", "1/20")).leak, 0.0);
  // Not of the generator's form: each is refused, naming the matrix.
  const auto message = [](const ExactSystem& s) {
    try {
      GeneratorOf(s);
    } catch (const SystemError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_EQ(message(GeneratorSystem("1/40", "1", "1/800", "1/20")).rfind("$.system.A:", 0), 0u);    // no leak
  EXPECT_EQ(message(GeneratorSystem("1/40", "0", "1/801", "1/20")).rfind("$.system.B:", 0), 0u);    // B0 != T^2/2
  EXPECT_EQ(message(GeneratorSystem("1/41", "0", "1/800", "1/20")).rfind("$.system.A:", 0), 0u);    // A01 != T(1+l)/2
  EXPECT_EQ(message(GeneratorSystem("1/40", "0", "1/800", "-1/20")).rfind("$.system.B:", 0), 0u);   // T < 0
  ExactSystem wide = GeneratorSystem("1/40", "0", "1/800", "1/20");
  wide.B[0].push_back(Q("0"));
  wide.B[1].push_back(Q("0"));
  EXPECT_EQ(message(wide).rfind("$.system:", 0), 0u);
}

TEST(Cascade, ConfigErrorsNameTheirPath) {
  const auto message = [](const std::string& text) {
    try {
      ParseCascadeConfig(text, kExample);
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_EQ(message(R"({"qsc_cascade": 1, "supervisor": "supervisor.json"})"), "accepted");
  EXPECT_EQ(message(R"({"qsc_cascade": 2, "supervisor": "supervisor.json"})"), "$.qsc_cascade: expected 1 (format version)");
  EXPECT_EQ(message(R"({"qsc_cascade": 1})"), "$.supervisor: expected the path of the supervisor's spec");
  EXPECT_EQ(message(R"({"qsc_cascade": 1, "supervisor": "s", "trials": {"random": 1.5}})"),
            "$.trials.random: expected an integer in 0..100000");
  EXPECT_EQ(message(R"({"qsc_cascade": 1, "supervisor": "s", "inner_controllers": ["pd", "pd"]})"),
            "$.inner_controllers[1]: named twice");
  EXPECT_EQ(message(R"({"qsc_cascade": 1, "supervisor": "s", "measurement": {"margin": 0.5}})"),
            "$.measurement.margin: expected 1 to 100");
  EXPECT_EQ(message(R"({"qsc_cascade": 1, "supervisor": "s", "extra": 1})"), "$.extra: unknown key");
  EXPECT_EQ(message(R"({"qsc_cascade": 1, "supervisor": "s", "testbed": "no_such.json"})").rfind("$.testbed: ", 0), 0u);
  const CascadeConfig c = ReadCascadeConfig(kExample / "cascade.json");
  EXPECT_EQ(c.supervisor_spec, kExample / "supervisor.json");
  EXPECT_EQ(c.testbed.gains.proposed.alpha1, 80);  // the cascade's own inner-loop gains (inner_loop.json)
}

// The shipped W covers what the friction-identifying loop does over a period, and not what the
// PD loop does: the measurement, redone on fewer sequences.
TEST(Cascade, ShippedWCoversTheIdentifyingLoopOnly) {
  CascadeConfig c = ReadCascadeConfig(kExample / "cascade.json");
  c.measurement.sequences = 12;
  c.inner = {ControllerKind::kProposed, ControllerKind::kPD};
  const LinearSystem system = ReadSystem(c.supervisor_spec);
  ASSERT_TRUE(system.W);
  const std::vector<Measurement> m = MeasureDisturbance(c, system, 2);
  ASSERT_EQ(m.size(), 2u);
  EXPECT_GT(m[0].max_w[0], 0);
  EXPECT_LT(m[0].max_w[0], system.W->upper[0]);
  EXPECT_GT(m[1].max_w[0], 2 * system.W->upper[0]);
  EXPECT_EQ(m[0].max_w[1], 0);  // the model's velocity is the generator's: no disturbance on it
  // The PD loop lags by about f/kp (32 N m / 2500 N m/rad = 0.73 deg) while the disk moves.
  EXPECT_NEAR(m[1].max_error, 32.0 / 2500 * 180 / M_PI, 0.1);
}

fs::path SupervisorTable() {
  static const fs::path table = [] {
    const fs::path dir = fs::temp_directory_path() / ("qsc_cascade_" + std::to_string(::getpid()));
    fs::remove_all(dir);
    const std::string command = std::string(QSC_SYNTH_EXE) + " synth " + (kExample / "supervisor.json").string() + " -o " +
                                dir.string() + " >/dev/null 2>&1";
    EXPECT_EQ(std::system(command.c_str()), 0);
    return dir / "controller.qsct";
  }();
  return table;
}

TEST(Cascade, GuaranteeHoldsWithTheIdentifyingLoopAndBreaksWithPd) {
  CascadeConfig c = ReadCascadeConfig(kExample / "cascade.json");
  c.random_trials = 4;
  c.inner = {ControllerKind::kProposed, ControllerKind::kPD};
  const Supervisor supervisor = LoadSupervisor(c.supervisor_spec, SupervisorTable());
  EXPECT_EQ(supervisor.table.memory, 2u);
  const CascadeResult result = RunCascade(c, supervisor, 2);
  ASSERT_EQ(result.inner.size(), 2u);
  const InnerLoopResult& proposed = result.inner[0];
  const InnerLoopResult& pd = result.inner[1];
  ASSERT_EQ(proposed.trials.size(), 8u);
  EXPECT_TRUE(proposed.guarantee_holds());
  EXPECT_FALSE(pd.guarantee_holds());
  const double T = supervisor.generator.period;
  for (const InnerLoopResult* r : {&proposed, &pd})
    for (const Trial& t : r->trials) {
      // The table is certified: a trial whose every w stayed in W cannot fail, and one that fails
      // saw w leave W first.
      if (t.periods_outside_w == 0) EXPECT_TRUE(t.violation.empty()) << t.violation;
      if (!t.violation.empty()) {
        ASSERT_TRUE(t.first_outside_w);
        EXPECT_LE(*t.first_outside_w, t.violation_time);
      } else {
        ASSERT_TRUE(t.time_into_h);
        EXPECT_LE(*t.time_into_h, t.certified_steps * T + 1e-9);
      }
    }
  ASSERT_TRUE(pd.first_violation);
  const Trial& first = pd.trials[*pd.first_violation];
  for (std::size_t i = 0; i < *pd.first_violation; ++i) EXPECT_TRUE(pd.trials[i].violation.empty());
  EXPECT_GT(first.max_w[0], supervisor.system.W->upper[0]);
  // The traces: the corners and two random starts, and the PD loop's first violation among them
  // or after them, ending where the violation was found.
  ASSERT_GE(pd.traces.size(), 6u);
  const auto at = std::find(pd.traced.begin(), pd.traced.end(), *pd.first_violation);
  ASSERT_NE(at, pd.traced.end());
  const Trace& trace = pd.traces[static_cast<std::size_t>(at - pd.traced.begin())];
  EXPECT_NEAR(trace.t.back(), first.violation_time, 1e-9);
  EXPECT_EQ(trace.x.back(), first.violation_state);
}

TEST(Cascade, RefusesAnotherModelAndAMemorylessTable) {
  const fs::path dir = fs::temp_directory_path() / ("qsc_cascade_memoryless_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const fs::path spec = fs::path(QSC_SOURCE_DIR) / "specs" / "double_integrator.json";
  ASSERT_EQ(std::system((std::string(QSC_SYNTH_EXE) + " synth " + spec.string() + " -o " + dir.string() + " >/dev/null 2>&1").c_str()), 0);
  EXPECT_THROW(LoadSupervisor(spec, dir / "controller.qsct"), SystemError);  // not the generator's form
  EXPECT_THROW(LoadSupervisor(kExample / "supervisor.json", dir / "controller.qsct"), TableError);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace qsc::runtime::cascade
