#include "qsc/runtime/cascade/symbol_reference.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace qsc::runtime::cascade {
namespace {

struct Sample {
  double q, v, a;
};

Sample At(const SymbolReference& r, double t) {
  Eigen::VectorXd q(1), v(1), a(1);
  r.At(t, q, v, a);
  return {q(0), v(0), a(0)};
}

// Simpson's rule over [t0, t1] of f, on 2k intervals.
template <class F>
double Integral(F f, double t0, double t1, int k = 200) {
  const double h = (t1 - t0) / (2 * k);
  double sum = f(t0) + f(t1);
  for (int i = 1; i < 2 * k; ++i) sum += (i % 2 ? 4 : 2) * f(t0 + i * h);
  return sum * h / 3;
}

TEST(SymbolReference, EndsEveryPeriodOnTheLinearModel) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> level(-400, 400), position(-30, 30), leak(0, 0.95);
  for (int run = 0; run < 20; ++run) {
    const double T = 0.05, l = run == 0 ? 0.0 : leak(rng);
    SymbolReference r(T, l, 1.0);
    double v = 10 * (run % 3) - 10;
    r.Start(2.0, 1.0, v, 2.0);
    for (int k = 0; k < 30; ++k) {
      const double t = 2.0 + k * T, anchor = position(rng), a = level(rng);
      r.Send(a, anchor);
      EXPECT_NEAR(r.velocity(), l * v + T * a, 1e-9);
      const Sample end = At(r, t + T);
      // x+ = A x + B a with A = [[1, T(1+l)/2], [0, l]], B = [[T^2/2], [T]], from the anchor.
      EXPECT_NEAR(end.q, anchor + T * (1 + l) / 2 * v + T * T / 2 * a, 1e-9) << "run " << run << " period " << k;
      EXPECT_NEAR(end.v, l * v + T * a, 1e-9);
      v = l * v + T * a;
    }
  }
}

TEST(SymbolReference, PositionAndVelocityAreIntegralsOfTheProfile) {
  SymbolReference r(0.05, 0.5, 1.0);
  r.Start(1.0, 3.0, -8.0, 1.0);
  // The run-in: from rest to (3, -8) at t0 = 1.
  const Sample rest = At(r, 0.0), start = At(r, 1.0);
  EXPECT_EQ(rest.v, 0);
  EXPECT_NEAR(start.q, 3.0, 1e-12);
  EXPECT_NEAR(start.v, -8.0, 1e-12);
  EXPECT_NEAR(rest.q + Integral([&](double t) { return At(r, t).v; }, 0.0, 1.0), start.q, 1e-9);
  EXPECT_NEAR(Integral([&](double t) { return At(r, t).a; }, 0.0, 1.0), start.v, 1e-9);
  r.Send(200, 3.0);
  EXPECT_NEAR(At(r, 1.0).q + Integral([&](double t) { return At(r, t).v; }, 1.0, 1.05), At(r, 1.05).q, 1e-9);
  EXPECT_NEAR(At(r, 1.0).v + Integral([&](double t) { return At(r, t).a; }, 1.0, 1.05), At(r, 1.05).v, 1e-9);
}

TEST(SymbolReference, AccelerationIsContinuousAndZeroAtTheInstants) {
  SymbolReference r(0.05, 0.25, 1.0);
  r.Start(0.5, 0.0, 5.0, 0.5);
  double worst_jump = 0;
  for (int k = 0; k < 10; ++k) {
    const double t = 0.5 + k * 0.05;
    EXPECT_NEAR(At(r, t).a, 0, 1e-9) << "before symbol " << k;
    r.Send(k % 2 ? 300 : -300, At(r, t).q);
    EXPECT_NEAR(At(r, t).a, 0, 1e-9) << "after symbol " << k;
    for (int i = 0; i < 50; ++i)
      worst_jump = std::max(worst_jump, std::abs(At(r, t + (i + 1) * 1e-3).a - At(r, t + i * 1e-3).a));
  }
  // Velocity steps stay below 40 deg/s here; a bump Δv/T (1 − cos 2πs) changes by at most
  // 2π Δv/T² per second (a jump would be of the order of Δv/T).
  EXPECT_LT(worst_jump, 2 * M_PI * 40 / (0.05 * 0.05) * 1e-3);
}

TEST(SymbolReference, ConvertsToRadians) {
  SymbolReference degrees(0.05, 0.5, M_PI / 180), plain(0.05, 0.5, 1.0);
  for (SymbolReference* r : {&degrees, &plain}) {
    r->Start(1.0, 10.0, 4.0, 1.0);
    r->Send(100, 10.0);
  }
  for (double t : {0.3, 0.9, 1.02}) {
    EXPECT_NEAR(At(degrees, t).q, At(plain, t).q * M_PI / 180, 1e-12);
    EXPECT_NEAR(At(degrees, t).a, At(plain, t).a * M_PI / 180, 1e-12);
  }
}

}  // namespace
}  // namespace qsc::runtime::cascade
