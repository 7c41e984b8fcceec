#pragma once
/// The smooth reference that a supervisor's symbols generate for the inner tracking loop.
///
/// Every period T the supervisor sends an acceleration level a_k. Over [t_k, t_k + T] the
/// reference velocity moves from v_k to v_{k+1} = λ v_k + T a_k along
/// v(t_k + σT) = v_k + (v_{k+1} − v_k)(σ − sin(2πσ)/(2π)), so that its acceleration is continuous
/// and zero at every sampling instant, and its position at the period's end is exactly
/// q_{k+1} = q_k + T(1 + λ)/2 v_k + T²/2 a_k: the linear model x+ = A x + B a of the supervisor.
/// λ < 1 (a velocity leak) keeps a velocity that the supervisor cannot see bounded.
///
/// Every period starts at the disk's measured position (the velocity runs on): a motion
/// primitive goes from where the disk is, so the tracking error of one period does not carry
/// into the next. A loop that makes its friction torque from the error itself (PD: k_p e ≈ f)
/// loses that torque at every start and lags anew; one that identifies the friction does not.
///
/// Before the supervisor's first symbol a run-in brings the reference from rest to its initial
/// state: over [t_0 − R, t_0 − R/2] the velocity rises smoothly from 0 to v_0, then it stays at v_0,
/// and the position arrives at q_0 at t_0.

#include <Eigen/Dense>

#include "qsc/runtime/friction/tracking.hpp"

namespace qsc::runtime::cascade {

class SymbolReference final : public friction::DesiredTrajectory {
 public:
  /// Positions in `unit` radians per model unit (π/180 for a model in degrees).
  SymbolReference(double period, double leak, double unit);

  /// The state (q_0, v_0) in model units at time t_0, reached after a run-in of `run_in` seconds.
  void Start(double t0, double q0, double v0, double run_in);
  /// The next symbol, at a sampling instant: the period from there on follows it, starting at
  /// `position` (model units), the disk's measured position.
  void Send(double acceleration, double position);

  /// The generator's velocity at the current sampling instant (model units): v_0 before the
  /// first symbol, then the end velocity of the last period.
  double velocity() const { return sent_ ? v_end_ : v0_; }

  /// The reference at t (radians): the run-in before t_0, then the period of the last symbol
  /// (times before that period's start are read as its start).
  void At(double t, Eigen::VectorXd& q, Eigen::VectorXd& qd, Eigen::VectorXd& qdd) const override;


 private:
  double period_, leak_, unit_;
  double run_in_ = 0, t0_ = 0, v0_ = 0, q0_ = 0;
  // The current period: from t_ in (q_, v_) under acceleration_, ending at velocity v_end_.
  double t_ = 0, q_ = 0, v_ = 0, v_end_ = 0, acceleration_ = 0;
  long periods_ = 0;  // symbols sent before the current one
  bool sent_ = false;
};

}  // namespace qsc::runtime::cascade
