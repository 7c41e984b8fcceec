#pragma once
/// The rotor testbed in simulation: M q̈ + f(q̇) = τ with a chosen "true" friction (model (2),
/// LuGre or Stribeck), fixed-step RK4 substeps inside each zero-order-hold sample, an encoder
/// that quantizes q, and the paper's experiments.

#include <string>
#include <vector>

#include "qsc/runtime/friction/models.hpp"
#include "qsc/runtime/friction/tracking.hpp"

namespace qsc::runtime::friction {

enum class PlantFriction { kMakkar, kLuGre, kStribeck };

struct PlantConfig {
  double motor_inertia = 0.255, disk_mass = 3.175, disk_radius = 0.25527;
  PlantFriction friction = PlantFriction::kMakkar;
  MakkarFriction makkar;
  LuGreFriction lugre;
  StribeckFriction stribeck;
  /// Optional change of the model-(2) friction at `switch_time` (to `makkar_after`), for tests.
  double switch_time = -1;
  MakkarFriction makkar_after;
};

struct LoopConfig {
  double duration = 40, sample_rate = 1000;
  int substeps = 20;  // RK4 steps per sample
  double counts_per_revolution = 614400;
  double startup = 5;  // max error is taken after this time
  double identification_from = 10;  // friction identification is judged on [from, duration]
};

struct TrackingRun {
  std::vector<double> t, q_deg, q_desired_deg, error_deg, tau, mu, velocity_measured, velocity, friction;
  double rms_error_deg = 0, max_error_deg = 0, rms_torque = 0;
  double rms_mu_minus_f = 0, rms_f = 0;  // over t >= identification_from
};

/// One closed-loop run from rest.
TrackingRun Simulate(const PlantConfig& plant, const LoopConfig& loop, ControllerKind kind, const Gains& gains);

}  // namespace qsc::runtime::friction
