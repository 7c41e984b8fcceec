#include "qsc/runtime/friction/experiment.hpp"

#include <algorithm>
#include <cmath>

#include "qsc/runtime/friction/plant.hpp"

namespace qsc::runtime::friction {
namespace {

double Rms(const std::vector<double>& x, std::size_t from) {
  double sum = 0;
  for (std::size_t i = from; i < x.size(); ++i) sum += x[i] * x[i];
  return x.size() > from ? std::sqrt(sum / static_cast<double>(x.size() - from)) : 0.0;
}

}  // namespace

TrackingRun Simulate(const PlantConfig& plant_config, const LoopConfig& loop, ControllerKind kind, const Gains& gains) {
  const RotorPlant plant(plant_config);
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
  PlantState state;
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
