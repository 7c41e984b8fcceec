// The friction-identifying tracking loop: models, controller, plant simulation, experiments.

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <tuple>

#include <nlohmann/json.hpp>

#include "qsc/runtime/friction/experiment.hpp"
#include "qsc/runtime/friction/models.hpp"
#include "qsc/runtime/friction/testbed.hpp"
#include "qsc/runtime/friction/tracking.hpp"

// Counts heap allocations in this test binary (operator new and Eigen's aligned allocator both end
// in malloc), to check that Update() allocates nothing. Under AddressSanitizer, which owns malloc,
// through its allocation hook instead.
static std::atomic<long> g_allocations{0};
#if defined(__SANITIZE_ADDRESS__)
#define QSC_ADDRESS_SANITIZER 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define QSC_ADDRESS_SANITIZER 1
#endif
#endif
#ifdef QSC_ADDRESS_SANITIZER
extern "C" int __sanitizer_install_malloc_and_free_hooks(void (*)(const volatile void*, std::size_t),
                                                         void (*)(const volatile void*));
static const int kAllocationHook = __sanitizer_install_malloc_and_free_hooks(
    [](const volatile void*, std::size_t) { ++g_allocations; }, [](const volatile void*) {});
#else
extern "C" void* __libc_malloc(std::size_t size);
extern "C" void* malloc(std::size_t size) {
  ++g_allocations;
  return __libc_malloc(size);
}
#endif

namespace qsc::runtime::friction {
namespace {

const std::array<double, 6> kNoLoad{5, 100, 10, 32, 200, 10};

TEST(MakkarFriction, DerivativesMatchFiniteDifferences) {
  const MakkarFriction f{kNoLoad};
  for (double v : {-0.3, -0.02, -1e-3, 0.0, 4e-4, 0.01, 0.05, 0.2}) {
    const double h = 1e-7;
    EXPECT_NEAR(f.Derivative(v), (f.Force(v + h) - f.Force(v - h)) / (2 * h), 1e-4 * (1 + std::abs(f.Derivative(v))));
    const auto grad = f.GammaGradient(v);
    for (int i = 0; i < 6; ++i) {
      MakkarFriction up = f, down = f;
      const double step = 1e-6 * f.gamma[i];
      up.gamma[i] += step;
      down.gamma[i] -= step;
      EXPECT_NEAR(grad[i], (up.Force(v) - down.Force(v)) / (2 * step), 1e-5 * (1 + std::abs(grad[i])));
    }
  }
  EXPECT_DOUBLE_EQ(f.Force(0.1), -f.Force(-0.1));  // symmetric about the origin
}

TEST(LuGreFriction, SteadyStateIsTheStribeckCurve) {
  const LuGreFriction f;
  for (double v : {-0.2, -0.01, 0.003, 0.05}) {
    const double z = (f.SteadyForce(v) - f.sigma2 * v) / f.sigma0;  // ż = 0: z = sgn(v) g(v) / σ0
    EXPECT_NEAR(f.BristleRate(v, z), 0.0, 1e-12);
    EXPECT_NEAR(f.Force(v, z), f.SteadyForce(v), 1e-9);
  }
  EXPECT_NEAR(f.SteadyForce(1e-9), f.stiction, 1e-3);
}

TEST(PaperTrajectory, DerivativesMatchFiniteDifferences) {
  const PaperTrajectory trajectory;
  Eigen::VectorXd q(1), qd(1), qdd(1), qa(1), qb(1), unused(1);
  for (double t : {0.5, 3.0, 7.25, 20.0, 39.0}) {
    const double h = 1e-5;
    trajectory.At(t, q, qd, qdd);
    trajectory.At(t + h, qa, unused, unused);
    trajectory.At(t - h, qb, unused, unused);
    EXPECT_NEAR(qd(0), (qa(0) - qb(0)) / (2 * h), 1e-7);
    EXPECT_NEAR(qdd(0), (qa(0) - 2 * q(0) + qb(0)) / (h * h), 1e-3);
  }
  trajectory.At(20, q, qd, qdd);
  EXPECT_LT(std::abs(q(0)), 11.25 * std::atan(3.0) * M_PI / 180 + 1e-12);
}

TEST(TrackingController, UpdateAllocatesNothing) {
  const RotorModel model(0.255, 3.175, 0.25527);
  const PaperTrajectory trajectory;
  for (ControllerKind kind : {ControllerKind::kProposed, ControllerKind::kPD, ControllerKind::kModelBased}) {
    TrackingController controller;
    controller.Configure(kind, Gains{}, model, trajectory, 1e-3);
    Eigen::VectorXd q(1);
    const long before = g_allocations.load();
    double sum = 0;
    for (int k = 0; k < 5000; ++k) {
      q(0) = 1e-4 * std::sin(k * 1e-3);
      sum += controller.Update(k * 1e-3, q)(0);
    }
    EXPECT_EQ(g_allocations.load(), before);
    EXPECT_TRUE(std::isfinite(sum));
  }
}

// A 2-DOF arm with configuration-dependent inertia, Coriolis and gravity terms: the model-based
// torque (43) equals M(q)(q̈d + α1 ė1 + α2 e2) + Vm q̇ + G + kc sgn(q̇d) + kv q̇d + ks qd, computed here
// by hand (the friction feed-forward from the desired trajectory, the rest from the measurements).
class TwoLink final : public EulerLagrangeModel {
 public:
  int dof() const override { return 2; }
  void Inertia(const Eigen::VectorXd& q, Eigen::MatrixXd& M) const override {
    M << 2 + std::cos(q(1)), 0.5, 0.5, 1;
  }
  void Coriolis(const Eigen::VectorXd& q, const Eigen::VectorXd& qd, Eigen::MatrixXd& Vm) const override {
    Vm << -std::sin(q(1)) * qd(1), 0, std::sin(q(1)) * qd(0), 0;
  }
  void Gravity(const Eigen::VectorXd& q, Eigen::VectorXd& G) const override { G << 9.81 * std::cos(q(0)), 1.0; }
};

class Ramp final : public DesiredTrajectory {
 public:
  void At(double t, Eigen::VectorXd& q, Eigen::VectorXd& qd, Eigen::VectorXd& qdd) const override {
    q << 0.1 * t, -0.2 * t;
    qd << 0.1, -0.2;
    qdd << 0, 0;
  }
};

TEST(TrackingController, ModelBasedTorqueForATwoLinkArm) {
  const TwoLink model;
  const Ramp trajectory;
  Gains gains;
  gains.model_based = {.alpha1 = 30, .alpha2 = 40, .kc = 2, .kv = 0.5, .k_static = 0.3};
  const ModelBasedGains& g = gains.model_based;
  TrackingController controller;
  controller.Configure(ControllerKind::kModelBased, gains, model, trajectory, 1e-3);
  Eigen::VectorXd q0(2), q1(2);
  q0 << 0.01, 0.02;
  q1 << 0.0102, 0.0197;
  controller.Update(0.0, q0);
  const long before = g_allocations.load();
  const Eigen::VectorXd tau = controller.Update(1e-3, q1);
  EXPECT_EQ(g_allocations.load(), before + 1);  // only the copy into `tau` above
  const double qd0 = (q1(0) - q0(0)) / 1e-3, qd1 = (q1(1) - q0(1)) / 1e-3;
  const double q_des[2] = {0.1e-3, -0.2e-3}, qd_des[2] = {0.1, -0.2};
  const double e1[2] = {q_des[0] - q1(0), q_des[1] - q1(1)}, e1d[2] = {qd_des[0] - qd0, qd_des[1] - qd1};
  double w[2], tau_expected[2];
  for (int i = 0; i < 2; ++i) w[i] = g.alpha1 * e1d[i] + g.alpha2 * (e1d[i] + g.alpha1 * e1[i]);
  const double M[2][2] = {{2 + std::cos(q1(1)), 0.5}, {0.5, 1}};
  const double Vm[2][2] = {{-std::sin(q1(1)) * qd1, 0}, {std::sin(q1(1)) * qd0, 0}};
  const double G[2] = {9.81 * std::cos(q1(0)), 1.0}, qd[2] = {qd0, qd1};
  for (int i = 0; i < 2; ++i)
    tau_expected[i] = M[i][0] * w[0] + M[i][1] * w[1] + Vm[i][0] * qd[0] + Vm[i][1] * qd[1] + G[i] +
                      g.kc * (qd_des[i] > 0 ? 1 : -1) + g.kv * qd_des[i] + g.k_static * q_des[i];
  EXPECT_NEAR(tau(0), tau_expected[0], 1e-9 * (1 + std::abs(tau_expected[0])));
  EXPECT_NEAR(tau(1), tau_expected[1], 1e-9 * (1 + std::abs(tau_expected[1])));
}

// On a recorded run, μ obeys (12): μ̇ = (ks + 1) r + β sgn(e2) with r = ė2 + α2 e2. Integrated over
// windows of 0.1 s: Δμ = (ks + 1) Δe2 + ∫ (ks + 1) α2 e2 + β sgn(e2), the integral taken here with
// the rectangle rule (the controller uses the trapezoid) from e2 rebuilt from the measurements.
TEST(TrackingController, MuFollowsEquation12) {
  PlantConfig plant;
  plant.makkar.gamma = kNoLoad;
  LoopConfig loop;
  loop.duration = 8;
  const Gains gains;
  const ProposedGains& g = gains.proposed;
  const PaperTrajectory trajectory;
  const TrackingRun run = Simulate(plant, loop, ControllerKind::kProposed, gains);
  std::vector<double> e2(run.t.size());
  Eigen::VectorXd q(1), qd(1), qdd(1);
  for (std::size_t k = 0; k < run.t.size(); ++k) {
    trajectory.At(run.t[k], q, qd, qdd);
    const double resolution = 2 * M_PI / loop.counts_per_revolution;  // the encoder's reading
    const double e1 = q(0) - std::round(run.q_deg[k] * M_PI / 180 / resolution) * resolution;
    e2[k] = (qd(0) - run.velocity_measured[k]) + g.alpha1 * e1;
  }
  const double T = 1e-3, k1 = g.ks + 1;
  double error = 0, scale = 0;
  for (std::size_t start = 1; start + 100 < run.t.size(); start += 100) {
    double integral = 0;
    for (std::size_t k = start; k < start + 100; ++k)
      integral += T * (k1 * g.alpha2 * e2[k] + g.beta * (e2[k] > 0 ? 1 : e2[k] < 0 ? -1 : 0));
    const double expected = k1 * (e2[start + 100] - e2[start]) + integral;
    const double actual = run.mu[start + 100] - run.mu[start];
    error += (actual - expected) * (actual - expected);
    scale += expected * expected;
  }
  EXPECT_LT(std::sqrt(error / scale), 0.01);
}

TEST(Simulate, HalvingTheIntegrationStepChangesTheRmsErrorByLessThanOnePercent) {
  PlantConfig plant;
  plant.makkar.gamma = {10, 100, 10, 75, 200, 20};  // the stiffer, loaded friction
  LoopConfig coarse, fine;
  coarse.duration = fine.duration = 20;
  fine.substeps = 2 * coarse.substeps;
  for (PlantFriction friction : {PlantFriction::kMakkar, PlantFriction::kLuGre}) {
    plant.friction = friction;
    const double a = Simulate(plant, coarse, ControllerKind::kProposed, Gains{}).rms_error_deg;
    const double b = Simulate(plant, fine, ControllerKind::kProposed, Gains{}).rms_error_deg;
    EXPECT_LT(std::abs(a - b) / b, 0.01);
  }
}

TEST(Simulate, MuFollowsAFrictionChangeMidway) {
  PlantConfig plant;
  plant.makkar.gamma = kNoLoad;
  plant.switch_time = 20;
  plant.makkar_after.gamma = {10, 100, 10, 75, 200, 20};
  LoopConfig loop;
  loop.identification_from = 25;  // 5 s after the change
  const TrackingRun run = Simulate(plant, loop, ControllerKind::kProposed, Gains{});
  EXPECT_LT(run.rms_mu_minus_f, 0.05 * run.rms_f);
  EXPECT_GT(run.rms_f, 60);  // really the loaded friction
}

TEST(Experiments, MeetThePaperTargets) {
  TestbedConfig config;
  const TestbedResults r = RunExperiments(config, 0);
  for (const ControllerRuns* runs : {&r.exp1, &r.exp2}) {
    EXPECT_GE(runs->pd.rms_error_deg / runs->proposed.rms_error_deg, 30);
    EXPECT_GE(runs->model_based.rms_error_deg / runs->proposed.rms_error_deg, 3);
    EXPECT_LE(runs->proposed.rms_torque, 1.1 * runs->pd.rms_torque);
    EXPECT_LE(runs->proposed.rms_mu_minus_f, 0.05 * runs->proposed.rms_f);
  }
  // Experiment 3: the identified net load friction matches the true difference of the models.
  double error = 0, scale = 0;
  const MakkarFriction loaded{config.gamma_load}, unloaded{config.plant.makkar};
  for (std::size_t k = 10000; k < r.net_load_friction.size(); ++k) {
    const double v = r.exp2.proposed.velocity[k];
    const double truth = loaded.Force(v) - unloaded.Force(v);
    error += (r.net_load_friction[k] - truth) * (r.net_load_friction[k] - truth);
    scale += truth * truth;
  }
  EXPECT_LT(std::sqrt(error / scale), 0.1);
  // Experiment 4: the fitted curve is close to the true one where the run went.
  EXPECT_LT(r.fit.rms_fit_minus_true, 0.05 * r.exp1.proposed.rms_f);
}

TEST(Experiments, IdentifiesLuGreAndStribeckFrictionWithoutKnowingIt) {
  for (PlantFriction friction : {PlantFriction::kLuGre, PlantFriction::kStribeck}) {
    TestbedConfig config;
    config.plant.friction = friction;
    const TrackingRun run = Simulate(config.plant, config.loop, ControllerKind::kProposed, config.gains);
    EXPECT_LE(run.rms_mu_minus_f, 0.05 * run.rms_f);
    EXPECT_GT(run.rms_f, 20);
  }
}

// With a LuGre plant no γ of model (2) is true and the load changes nothing: the results say
// so, and the fit is judged against the friction the plant applied.
TEST(Experiments, LuGrePlantResultsNameNoTrueGamma) {
  TestbedConfig config;
  config.plant.friction = PlantFriction::kLuGre;
  const TestbedResults r = RunExperiments(config, 0);
  const nlohmann::json results = nlohmann::json::parse(ResultsJson(config, r));
  EXPECT_TRUE(results["experiment_4"]["gamma_true"].is_null());
  EXPECT_EQ(results["experiment_3"]["rms_true_net_load_friction_at_exp2_velocity"], 0.0);
  const TrackingRun& run = r.exp1.proposed;
  const MakkarFriction fitted{r.fit.gamma};
  double sum = 0;
  std::size_t count = 0;
  for (std::size_t k = static_cast<std::size_t>(config.loop.identification_from * config.loop.sample_rate);
       k < run.t.size(); ++k, ++count)
    sum += std::pow(fitted.Force(run.velocity[k]) - run.friction[k], 2);
  EXPECT_NEAR(results["experiment_4"]["rms_fit_minus_true"].get<double>(), std::sqrt(sum / count), 1e-9);
  EXPECT_NE(ReportHtml(config, r).find("(1000 Hz,"), std::string::npos);
  TestbedConfig slower = config;
  slower.loop.sample_rate = 500;
  EXPECT_NE(ReportHtml(slower, r).find("(500 Hz,"), std::string::npos);
}

TEST(FitMakkarModel, RecoversANoiseFreeCurve) {
  const MakkarFriction truth{{3, 80, 8, 20, 150, 5}};
  std::vector<double> v, f;
  for (double x = -0.3; x <= 0.3; x += 0.0005) {
    v.push_back(x);
    f.push_back(truth.Force(x));
  }
  const FitResult fit = FitMakkarModel(v, f, {1, 50, 5, 10, 50, 1});
  EXPECT_LT(fit.rms_residual, 1e-3);
}

TEST(ParseTestbedConfig, RejectsBadConfigsNamingThePath) {
  auto message = [](const std::string& text) {
    try {
      ParseTestbedConfig(text);
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("(accepted)");
  };
  EXPECT_EQ(message(R"({"qsc_testbed": 2})"), "(accepted)");
  EXPECT_NE(message(R"({"qsc_testbed": 2, "plant": {"motor_inertia": -1}})").find("$.plant.motor_inertia"), std::string::npos);
  EXPECT_NE(message(R"({"qsc_testbed": 2, "loop": {"sample_rate": 0}})").find("$.loop.sample_rate"), std::string::npos);
  EXPECT_NE(message(R"({"qsc_testbed": 2, "gains": {"kq": 1}})").find("$.gains.kq: unknown key"), std::string::npos);
  // Each controller reads only its own gains.
  EXPECT_NE(message(R"({"qsc_testbed": 2, "gains": {"pd": {"alpha1": 1}}})").find("$.gains.pd.alpha1: unknown key"),
            std::string::npos);
  EXPECT_NE(message(R"({"qsc_testbed": 2, "gains_load": {"model_based": {"ks": 1}}})")
                .find("$.gains_load.model_based.ks: unknown key"),
            std::string::npos);
  EXPECT_NE(message(R"({"qsc_testbed": 2, "gains_load": {"model_based": {"alpha2": 0}}})")
                .find("$.gains_load.model_based.alpha2: must be positive"),
            std::string::npos);
  EXPECT_NE(message(R"({"qsc_testbed": 2, "gains": {"proposed": {"beta": "big"}}})").find("$.gains.proposed.beta: expected a number"),
            std::string::npos);
  EXPECT_NE(message(R"({"qsc_testbed": 2, "gains": {"proposed": 3}})").find("$.gains.proposed: expected an object"),
            std::string::npos);
  EXPECT_NE(message(R"({"qsc_testbed": 2, "colour": 1})").find("$.colour"), std::string::npos);
  EXPECT_NE(message(R"({"qsc_testbed": 2, "plant": {"gamma_load": [1, 2]}})").find("$.plant.gamma_load"), std::string::npos);
  // Version 1 had one flat block of gains for all three controllers.
  EXPECT_NE(message(R"({"qsc_testbed": 1, "gains": {"ks": 200}})").find("$.qsc_testbed: expected 2"), std::string::npos);
  EXPECT_NE(message(R"({"qsc_testbed": 2, "loop": {"substeps": 1e10}})").find("$.loop.substeps"), std::string::npos);
  EXPECT_NE(message(R"({"qsc_testbed": 2, "loop": {"duration": 3600, "sample_rate": 1e6}})").find("$.loop"),
            std::string::npos);
  EXPECT_NE(message("{").find("malformed JSON"), std::string::npos);
  // A key given twice, at any depth, is refused (a JSON parser would keep one of the two).
  EXPECT_EQ(message(R"({"qsc_testbed": 2, "loop": {"duration": 10, "duration": 20}})"), "$.loop.duration: duplicate key");
  EXPECT_EQ(message(R"({"qsc_testbed": 2, "qsc_testbed": 2})"), "$.qsc_testbed: duplicate key");
  EXPECT_EQ(message(R"({"qsc_testbed": 2, "fit_initial": [1, {"a": 1, "a": 2}]})"), "$.fit_initial[1].a: duplicate key");
  EXPECT_NO_THROW(ReadTestbedConfig(std::string(QSC_SOURCE_DIR) + "/specs/rotor_testbed.json"));
}

TestbedConfig ShippedConfig() { return ReadTestbedConfig(std::string(QSC_SOURCE_DIR) + "/specs/rotor_testbed.json"); }

// qsc-run friction without --config runs what the shipped config says.
TEST(TestbedConfig, DefaultsAreTheShippedConfig) {
  const TestbedConfig shipped = ShippedConfig(), built_in;
  EXPECT_TRUE(shipped.gains == built_in.gains);
  EXPECT_TRUE(shipped.gains_load == built_in.gains_load);
  EXPECT_EQ(shipped.plant.makkar.gamma, built_in.plant.makkar.gamma);
  EXPECT_EQ(shipped.gamma_load, built_in.gamma_load);
  EXPECT_EQ(shipped.fit_initial, built_in.fit_initial);
}

// Tables I and II on the shipped config (one deterministic 40 s run per controller and experiment):
// the paper's ordering PD > model-based > proposed in RMS error, each RMS error within a factor 2 of
// the published one and each RMS torque within ±25 % of it. The gains and friction are assumed
// (the paper gives neither), so the shape is what must hold, not the digits.
TEST(PaperTables, ShippedConfigKeepsTheOrderingAndTheBands) {
  const TestbedConfig config = ShippedConfig();
  const TestbedResults one = RunExperiments(config, 1), two = RunExperiments(config, 2);
  for (const auto& [table, runs, paper] : {std::tuple{"Table I", &one.exp1, &kPaperTableI},
                                           std::tuple{"Table II", &two.exp2, &kPaperTableII}}) {
    SCOPED_TRACE(table);
    EXPECT_GT(runs->pd.rms_error_deg, runs->model_based.rms_error_deg);
    EXPECT_GT(runs->model_based.rms_error_deg, runs->proposed.rms_error_deg);
    for (const auto& [controller, run, published] :
         {std::tuple{"PD", &runs->pd, &paper->pd}, std::tuple{"model-based", &runs->model_based, &paper->model_based},
          std::tuple{"proposed", &runs->proposed, &paper->proposed}}) {
      SCOPED_TRACE(controller);
      EXPECT_GE(run->rms_error_deg, 0.5 * published->rms_error_deg);
      EXPECT_LE(run->rms_error_deg, 2.0 * published->rms_error_deg);
      EXPECT_GE(run->rms_torque, 0.75 * published->rms_torque);
      EXPECT_LE(run->rms_torque, 1.25 * published->rms_torque);
    }
  }
}

}  // namespace
}  // namespace qsc::runtime::friction
