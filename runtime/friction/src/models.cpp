#include "qsc/runtime/friction/models.hpp"

#include <cmath>

namespace qsc::runtime::friction {
namespace {

double Sech2(double x) {
  const double c = std::cosh(x);
  return std::isfinite(c) ? 1.0 / (c * c) : 0.0;
}

}  // namespace

double MakkarFriction::Force(double v) const {
  const auto& g = gamma;
  return g[0] * (std::tanh(g[1] * v) - std::tanh(g[2] * v)) + g[3] * std::tanh(g[4] * v) + g[5] * v;
}

double MakkarFriction::Derivative(double v) const {
  const auto& g = gamma;
  return g[0] * (g[1] * Sech2(g[1] * v) - g[2] * Sech2(g[2] * v)) + g[3] * g[4] * Sech2(g[4] * v) + g[5];
}

std::array<double, 6> MakkarFriction::GammaGradient(double v) const {
  const auto& g = gamma;
  return {std::tanh(g[1] * v) - std::tanh(g[2] * v), g[0] * v * Sech2(g[1] * v), -g[0] * v * Sech2(g[2] * v),
          std::tanh(g[4] * v),                        g[3] * v * Sech2(g[4] * v), v};
}

double StribeckFriction::Force(double v) const {
  const double s = v / stribeck_velocity;
  return (coulomb + (stiction - coulomb) * std::exp(-s * s)) * std::tanh(v / smoothing) + viscous * v;
}

namespace {

double Curve(const LuGreFriction& f, double v) {
  const double s = v / f.stribeck_velocity;
  return f.coulomb + (f.stiction - f.coulomb) * std::exp(-s * s);
}

}  // namespace

double LuGreFriction::BristleRate(double v, double z) const { return v - sigma0 * std::abs(v) * z / Curve(*this, v); }

double LuGreFriction::Force(double v, double z) const { return sigma0 * z + sigma1 * BristleRate(v, z) + sigma2 * v; }

double LuGreFriction::SteadyForce(double v) const {
  return (v > 0 ? 1.0 : v < 0 ? -1.0 : 0.0) * Curve(*this, v) + sigma2 * v;
}

}  // namespace qsc::runtime::friction
