#include "qsc/runtime/friction/experiment.hpp"

#include <algorithm>
#include <cmath>

namespace qsc::runtime::friction {
namespace {

// Plant state: position, velocity, LuGre bristle deflection.
struct State {
  double q = 0, v = 0, z = 0;
};

class Plant {
 public:
  explicit Plant(const PlantConfig& config)
      : config_(config), inertia_(RotorModel(config.motor_inertia, config.disk_mass, config.disk_radius).inertia()) {}

  double Friction(const State& s, double t) const {
    switch (config_.friction) {
      case PlantFriction::kMakkar:
        return (config_.switch_time >= 0 && t >= config_.switch_time ? config_.makkar_after : config_.makkar).Force(s.v);
      case PlantFriction::kLuGre: return config_.lugre.Force(s.v, s.z);
      case PlantFriction::kStribeck: return config_.stribeck.Force(s.v);
    }
    return 0;
  }

  State Derivative(const State& s, double tau, double t) const {
    return {s.v, (tau - Friction(s, t)) / inertia_,
            config_.friction == PlantFriction::kLuGre ? config_.lugre.BristleRate(s.v, s.z) : 0.0};
  }

  // Zero-order hold: τ constant over the sample, classical RK4 substeps.
  void Advance(State& s, double tau, double t, double period, int substeps) const {
    const double h = period / substeps;
    auto add = [](const State& a, const State& d, double k) { return State{a.q + k * d.q, a.v + k * d.v, a.z + k * d.z}; };
    for (int i = 0; i < substeps; ++i) {
      const double ti = t + i * h;
      const State k1 = Derivative(s, tau, ti);
      const State k2 = Derivative(add(s, k1, h / 2), tau, ti + h / 2);
      const State k3 = Derivative(add(s, k2, h / 2), tau, ti + h / 2);
      const State k4 = Derivative(add(s, k3, h), tau, ti + h);
      s = State{s.q + h / 6 * (k1.q + 2 * k2.q + 2 * k3.q + k4.q), s.v + h / 6 * (k1.v + 2 * k2.v + 2 * k3.v + k4.v),
                s.z + h / 6 * (k1.z + 2 * k2.z + 2 * k3.z + k4.z)};
    }
  }

 private:
  const PlantConfig& config_;
  double inertia_;
};

double Rms(const std::vector<double>& x, std::size_t from) {
  double sum = 0;
  for (std::size_t i = from; i < x.size(); ++i) sum += x[i] * x[i];
  return x.size() > from ? std::sqrt(sum / static_cast<double>(x.size() - from)) : 0.0;
}

}  // namespace

TrackingRun Simulate(const PlantConfig& plant_config, const LoopConfig& loop, ControllerKind kind, const Gains& gains) {
  const Plant plant(plant_config);
  const RotorModel model(plant_config.motor_inertia, plant_config.disk_mass, plant_config.disk_radius);
  const PaperTrajectory trajectory;
  const double period = 1.0 / loop.sample_rate;
  TrackingController controller;
  controller.Configure(kind, gains, model, trajectory, period);
  const double resolution = 2 * M_PI / loop.counts_per_revolution;
  const long samples = std::lround(loop.duration * loop.sample_rate);
  TrackingRun run;
  for (std::vector<double>* v : {&run.t, &run.q_deg, &run.q_desired_deg, &run.error_deg, &run.tau, &run.mu,
                                 &run.velocity_measured, &run.velocity, &run.friction})
    v->reserve(static_cast<std::size_t>(samples));
  State state;
  Eigen::VectorXd q(1), qd(1), qd_dot(1), qd_ddot(1);
  constexpr double kDegree = 180.0 / M_PI;
  for (long k = 0; k < samples; ++k) {
    const double t = static_cast<double>(k) * period;
    q(0) = std::round(state.q / resolution) * resolution;  // encoder
    const double tau = controller.Update(t, q)(0);
    trajectory.At(t, qd, qd_dot, qd_ddot);
    run.t.push_back(t);
    run.q_deg.push_back(state.q * kDegree);
    run.q_desired_deg.push_back(qd(0) * kDegree);
    run.error_deg.push_back((qd(0) - state.q) * kDegree);
    run.tau.push_back(tau);
    run.mu.push_back(controller.mu()(0));
    run.velocity_measured.push_back(controller.velocity()(0));
    run.velocity.push_back(state.v);
    run.friction.push_back(plant.Friction(state, t));
    plant.Advance(state, tau, t, period, loop.substeps);
  }
  const std::size_t after_startup = static_cast<std::size_t>(std::lround(loop.startup * loop.sample_rate));
  const std::size_t identification = static_cast<std::size_t>(std::lround(loop.identification_from * loop.sample_rate));
  run.rms_error_deg = Rms(run.error_deg, 0);
  for (std::size_t i = after_startup; i < run.error_deg.size(); ++i)
    run.max_error_deg = std::max(run.max_error_deg, std::abs(run.error_deg[i]));
  run.rms_torque = Rms(run.tau, 0);
  std::vector<double> difference(run.mu.size());
  for (std::size_t i = 0; i < difference.size(); ++i) difference[i] = run.mu[i] - run.friction[i];
  run.rms_mu_minus_f = Rms(difference, identification);
  run.rms_f = Rms(run.friction, identification);
  return run;
}

}  // namespace qsc::runtime::friction
