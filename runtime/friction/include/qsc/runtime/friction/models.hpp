#pragma once
/// Friction models for the tracking loop: the continuously differentiable model (2) of Makkar et
/// al., the LuGre model (Canudas de Wit et al. 1995) and a static Stribeck model.

#include <array>

namespace qsc::runtime::friction {

/// f(v) = γ1 (tanh(γ2 v) − tanh(γ3 v)) + γ4 tanh(γ5 v) + γ6 v   (model (2))
struct MakkarFriction {
  std::array<double, 6> gamma{};
  double Force(double v) const;
  double Derivative(double v) const;  // df/dv
  /// ∂f/∂γ_i, for fitting.
  std::array<double, 6> GammaGradient(double v) const;
};

/// Static Stribeck curve: (Fc + (Fs − Fc) exp(−(v/vs)²)) sgn(v) + σ2 v, smoothed at v = 0 by tanh(v/ε).
/// ε sets the stiffness at v = 0 (slope Fs/ε): keep Fs/(ε M) times the RK4 substep below ~2.7.
struct StribeckFriction {
  double coulomb = 32, stiction = 37, stribeck_velocity = 0.01, viscous = 10, smoothing = 1e-2;
  double Force(double v) const;
};

/// LuGre: ż = v − σ0 |v| z / g(v), g(v) = Fc + (Fs − Fc) exp(−(v/vs)²), F = σ0 z + σ1 ż + σ2 v.
struct LuGreFriction {
  double sigma0 = 1e5, sigma1 = 300, sigma2 = 10, coulomb = 32, stiction = 37, stribeck_velocity = 0.01;
  double BristleRate(double v, double z) const;  // ż
  double Force(double v, double z) const;
  /// The steady-state (ż = 0) force at constant velocity v: g(v) sgn(v) + σ2 v.
  double SteadyForce(double v) const;
};

}  // namespace qsc::runtime::friction
