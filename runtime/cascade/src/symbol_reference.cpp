#include "qsc/runtime/cascade/symbol_reference.hpp"

#include <algorithm>
#include <cmath>

namespace qsc::runtime::cascade {
namespace {

// The blend of a velocity step over one period and its integral: g(0) = 0, g(1) = 1,
// g'(0) = g'(1) = 0, ∫₀¹ g = ½.
double Blend(double s) { return s - std::sin(2 * M_PI * s) / (2 * M_PI); }
double BlendIntegral(double s) { return s * s / 2 + (std::cos(2 * M_PI * s) - 1) / (4 * M_PI * M_PI); }
double BlendRate(double s) { return 1 - std::cos(2 * M_PI * s); }

}  // namespace

SymbolReference::SymbolReference(double period, double leak, double unit) : period_(period), leak_(leak), unit_(unit) {}

void SymbolReference::Start(double t0, double q0, double v0, double run_in) {
  t0_ = t_ = t0;
  q0_ = q_ = q0;
  v0_ = v_ = v_end_ = v0;
  run_in_ = run_in;
  sent_ = false;
  periods_ = 0;
}

void SymbolReference::Send(double acceleration, double position) {
  q_ = position;
  if (sent_) {
    v_ = v_end_;
    t_ = t0_ + static_cast<double>(++periods_) * period_;  // not a running sum: no drift past the instants
  }
  acceleration_ = acceleration;
  v_end_ = leak_ * v_ + period_ * acceleration;
  sent_ = true;
}

void SymbolReference::At(double t, Eigen::VectorXd& q, Eigen::VectorXd& qd, Eigen::VectorXd& qdd) const {
  double position = 0, velocity = 0, acceleration = 0;
  const double half = run_in_ / 2;
  if (!sent_ || t < t0_) {  // the run-in, then v_0 until the first symbol
    const double rise_start = t0_ - run_in_;
    if (t >= t0_ - half) {
      position = q0_ + v0_ * (t - t0_);
      velocity = v0_;
    } else if (t > rise_start) {
      const double s = (t - rise_start) / half;
      position = q0_ - 1.5 * v0_ * half + v0_ * half * BlendIntegral(s);
      velocity = v0_ * Blend(s);
      acceleration = v0_ / half * BlendRate(s);
    } else {
      position = q0_ - 1.5 * v0_ * half;
    }
  } else if (t <= t_ + period_) {
    const double s = std::max(0.0, (t - t_) / period_), step = v_end_ - v_;
    position = q_ + period_ * v_ * s + step * period_ * BlendIntegral(s);
    velocity = v_ + step * Blend(s);
    acceleration = step / period_ * BlendRate(s);
  } else {  // a late symbol: hold the period's end velocity
    position = q_ + period_ * (1 + leak_) / 2 * v_ + period_ * period_ / 2 * acceleration_ + v_end_ * (t - t_ - period_);
    velocity = v_end_;
  }
  q(0) = position * unit_;
  qd(0) = velocity * unit_;
  qdd(0) = acceleration * unit_;
}

}  // namespace qsc::runtime::cascade
