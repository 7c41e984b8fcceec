#include "qsc/runtime/friction/plant.hpp"

namespace qsc::runtime::friction {

RotorPlant::RotorPlant(const PlantConfig& config)
    : config_(config), inertia_(RotorModel(config.motor_inertia, config.disk_mass, config.disk_radius).inertia()) {}

double RotorPlant::Friction(const PlantState& s, double t) const {
  switch (config_.friction) {
    case PlantFriction::kMakkar:
      return (config_.switch_time >= 0 && t >= config_.switch_time ? config_.makkar_after : config_.makkar).Force(s.v);
    case PlantFriction::kLuGre: return config_.lugre.Force(s.v, s.z);
    case PlantFriction::kStribeck: return config_.stribeck.Force(s.v);
  }
  return 0;
}

PlantState RotorPlant::Derivative(const PlantState& s, double tau, double t) const {
  return {s.v, (tau - Friction(s, t)) / inertia_,
          config_.friction == PlantFriction::kLuGre ? config_.lugre.BristleRate(s.v, s.z) : 0.0};
}

void RotorPlant::Advance(PlantState& s, double tau, double t, double period, int substeps) const {
  const double h = period / substeps;
  auto add = [](const PlantState& a, const PlantState& d, double k) {
    return PlantState{a.q + k * d.q, a.v + k * d.v, a.z + k * d.z};
  };
  for (int i = 0; i < substeps; ++i) {
    const double ti = t + i * h;
    const PlantState k1 = Derivative(s, tau, ti);
    const PlantState k2 = Derivative(add(s, k1, h / 2), tau, ti + h / 2);
    const PlantState k3 = Derivative(add(s, k2, h / 2), tau, ti + h / 2);
    const PlantState k4 = Derivative(add(s, k3, h), tau, ti + h);
    s = PlantState{s.q + h / 6 * (k1.q + 2 * k2.q + 2 * k3.q + k4.q), s.v + h / 6 * (k1.v + 2 * k2.v + 2 * k3.v + k4.v),
                   s.z + h / 6 * (k1.z + 2 * k2.z + 2 * k3.z + k4.z)};
  }
}

}  // namespace qsc::runtime::friction
