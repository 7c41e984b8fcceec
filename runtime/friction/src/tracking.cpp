#include "qsc/runtime/friction/tracking.hpp"

#include <cmath>

namespace qsc::runtime::friction {
namespace {

// Values with two time derivatives, for exact derivatives of the desired trajectory.
struct Jet {
  double v, d, dd;
};
Jet operator*(Jet a, Jet b) { return {a.v * b.v, a.d * b.v + a.v * b.d, a.dd * b.v + 2 * a.d * b.d + a.v * b.dd}; }
Jet operator*(double c, Jet a) { return {c * a.v, c * a.d, c * a.dd}; }
Jet operator-(double c, Jet a) { return {c - a.v, -a.d, -a.dd}; }
// Chain rule with f, f', f'' at the inner value.
Jet Apply(Jet a, double f, double f1, double f2) { return {f, f1 * a.d, f2 * a.d * a.d + f1 * a.dd}; }
Jet Sin(Jet a) { return Apply(a, std::sin(a.v), std::cos(a.v), -std::sin(a.v)); }
Jet Exp(Jet a) { return Apply(a, std::exp(a.v), std::exp(a.v), std::exp(a.v)); }
Jet Atan(Jet a) {
  const double s = 1 + a.v * a.v;
  return Apply(a, std::atan(a.v), 1 / s, -2 * a.v / (s * s));
}

double Sign(double x) { return x > 0 ? 1.0 : x < 0 ? -1.0 : 0.0; }

}  // namespace

void PaperTrajectory::At(double t, Eigen::VectorXd& q, Eigen::VectorXd& qd, Eigen::VectorXd& qdd) const {
  const Jet time{t, 1, 0};
  const Jet cube = time * time * time;
  const Jet degrees = 11.25 * (Atan(3.0 * Sin(0.5 * time)) * (1.0 - Exp(-0.01 * cube)));
  constexpr double kRadian = M_PI / 180.0;
  q(0) = degrees.v * kRadian;
  qd(0) = degrees.d * kRadian;
  qdd(0) = degrees.dd * kRadian;
}

void TrackingController::Configure(ControllerKind kind, const Gains& gains, const EulerLagrangeModel& model,
                                   const DesiredTrajectory& trajectory, double sample_period) {
  kind_ = kind;
  gains_ = gains;
  model_ = &model;
  trajectory_ = &trajectory;
  period_ = sample_period;
  samples_ = 0;
  const int n = model.dof();
  for (Eigen::VectorXd* v : {&q_prev_, &qd_, &q_des_, &qd_des_, &qdd_des_, &e1_, &e1_dot_, &e2_, &e2_initial_,
                             &integrand_prev_, &integral_, &mu_, &tau_, &gravity_, &work_})
    v->setZero(n);
  inertia_.setZero(n, n);
  coriolis_.setZero(n, n);
}

const Eigen::VectorXd& TrackingController::Update(double t, const Eigen::VectorXd& q) noexcept {
  // Backward difference; the first sample has no velocity (the loop starts at rest).
  if (samples_ == 0) {
    qd_.setZero();
  } else {
    qd_ = (q - q_prev_) / period_;
  }
  q_prev_ = q;
  trajectory_->At(t, q_des_, qd_des_, qdd_des_);
  e1_ = q_des_ - q;
  e1_dot_ = qd_des_ - qd_;
  model_->Inertia(q, inertia_);
  model_->Coriolis(q, qd_, coriolis_);
  model_->Gravity(q, gravity_);
  switch (kind_) {
    case ControllerKind::kPD:
      tau_ = gains_.pd.kd * e1_dot_ + gains_.pd.kp * e1_;
      break;
    case ControllerKind::kModelBased: {
      const ModelBasedGains& g = gains_.model_based;
      ComputedTorque(g.alpha1, g.alpha2);
      // The friction feed-forward from the desired trajectory (see ModelBasedGains).
      tau_ += g.kv * qd_des_ + g.k_static * q_des_;
      for (int i = 0; i < tau_.size(); ++i) tau_(i) += g.kc * Sign(qd_des_(i));
      break;
    }
    case ControllerKind::kProposed: {
      const ProposedGains& g = gains_.proposed;
      const double k = g.ks + 1;
      ComputedTorque(g.alpha1, g.alpha2);
      // μ = (ks+1)(e2 − e2(0)) + ∫ (ks+1) α2 e2 + β sgn(e2), trapezoidal; e2(0) is latched at the
      // first sample with a valid velocity, where the integral starts.
      for (int i = 0; i < mu_.size(); ++i) work_(i) = k * g.alpha2 * e2_(i) + g.beta * Sign(e2_(i));
      if (samples_ == 1) {
        e2_initial_ = e2_;
      } else if (samples_ > 1) {
        integral_ += 0.5 * period_ * (work_ + integrand_prev_);
      }
      integrand_prev_ = work_;
      if (samples_ >= 1) mu_ = k * (e2_ - e2_initial_) + integral_;
      tau_ += mu_;
      break;
    }
  }
  ++samples_;
  return tau_;
}

void TrackingController::ComputedTorque(double alpha1, double alpha2) noexcept {
  e2_ = e1_dot_ + alpha1 * e1_;
  work_ = qdd_des_ + alpha1 * e1_dot_ + alpha2 * e2_;
  tau_.noalias() = inertia_ * work_;
  tau_.noalias() += coriolis_ * qd_;
  tau_ += gravity_;
}

}  // namespace qsc::runtime::friction
