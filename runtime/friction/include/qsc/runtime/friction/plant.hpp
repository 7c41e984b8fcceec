#pragma once
/// The simulated rotor: M q̈ + f(q̇) = τ with the configured "true" friction, advanced over one
/// zero-order-hold sample by fixed RK4 substeps.

#include "qsc/runtime/friction/experiment.hpp"

namespace qsc::runtime::friction {

/// Position [rad], velocity [rad/s] and the LuGre bristle deflection.
struct PlantState {
  double q = 0, v = 0, z = 0;
};

class RotorPlant {
 public:
  /// The config must outlive the plant.
  explicit RotorPlant(const PlantConfig& config);
  double inertia() const { return inertia_; }
  double Friction(const PlantState& s, double t) const;
  /// τ held constant over [t, t + period], `substeps` classical RK4 steps.
  void Advance(PlantState& s, double tau, double t, double period, int substeps) const;

 private:
  PlantState Derivative(const PlantState& s, double tau, double t) const;

  const PlantConfig& config_;
  double inertia_;
};

}  // namespace qsc::runtime::friction
