#pragma once
/// The friction-identifying tracking loop of Makkar et al. for Euler–Lagrange systems
/// M(q) q̈ + V_m(q, q̇) q̇ + G(q) + f(q̇) = τ, with the paper's comparison controllers.
/// Real-time shaped: Configure() allocates, Update() neither allocates nor throws.

#include <Eigen/Dense>

namespace qsc::runtime::friction {

/// M(q), V_m(q, q̇), G(q) of the plant (known to the controller; friction is not).
class EulerLagrangeModel {
 public:
  virtual ~EulerLagrangeModel() = default;
  virtual int dof() const = 0;
  virtual void Inertia(const Eigen::VectorXd& q, Eigen::MatrixXd& M) const = 0;
  virtual void Coriolis(const Eigen::VectorXd& q, const Eigen::VectorXd& qd, Eigen::MatrixXd& Vm) const = 0;
  virtual void Gravity(const Eigen::VectorXd& q, Eigen::VectorXd& G) const = 0;
};

/// The rotor testbed: one DOF, M = I_m + m a²/2, no Coriolis or gravity terms.
class RotorModel final : public EulerLagrangeModel {
 public:
  RotorModel(double motor_inertia, double disk_mass, double disk_radius)
      : inertia_(motor_inertia + 0.5 * disk_mass * disk_radius * disk_radius) {}
  double inertia() const { return inertia_; }
  int dof() const override { return 1; }
  void Inertia(const Eigen::VectorXd&, Eigen::MatrixXd& M) const override { M(0, 0) = inertia_; }
  void Coriolis(const Eigen::VectorXd&, const Eigen::VectorXd&, Eigen::MatrixXd& Vm) const override { Vm(0, 0) = 0; }
  void Gravity(const Eigen::VectorXd&, Eigen::VectorXd& G) const override { G(0) = 0; }

 private:
  double inertia_;
};

/// q_d(t) with its first two derivatives.
class DesiredTrajectory {
 public:
  virtual ~DesiredTrajectory() = default;
  virtual void At(double t, Eigen::VectorXd& q, Eigen::VectorXd& qd, Eigen::VectorXd& qdd) const = 0;
};

/// (41): q_d(t) = 11.25 atan(3 sin(0.5 t)) (1 − exp(−0.01 t³)) degrees, returned in radians.
class PaperTrajectory final : public DesiredTrajectory {
 public:
  void At(double t, Eigen::VectorXd& q, Eigen::VectorXd& qd, Eigen::VectorXd& qdd) const override;
};

enum class ControllerKind {
  kProposed,    // (8) with the integral feedback μ(t) of (11)
  kPD,          // (42)
  kModelBased,  // (43)
};

/// PD (42): τ = k_d ė1 + k_p e1.
struct PdGains {
  double kp = 2500, kd = 50;
  bool operator==(const PdGains&) const = default;
};

/// Model-based (43): τ = M(q̈d + α1 ė1 + α2 e2) + V_m q̇ + G + k_c sgn(q̇d) + k_v q̇d + k_s qd, with gains
/// of its own (the feedback M α1 α2, M (α1 + α2) need not be the proposed controller's).
/// The friction terms are a feed-forward from the desired trajectory, not from the measured
/// backward-difference velocity: that velocity is quantized to one encoder count per sample and
/// reads 0 whenever the rotor creeps slower, so sgn(q̇) would switch the whole Coulomb term on and
/// off at every direction reversal; sgn(q̇d) changes sign once per reversal.
/// The k_s term is implemented as the paper writes it but defaults to 0: a static-friction force
/// proportional to position has no physical basis (it acts as a position feed-forward, not as friction).
struct ModelBasedGains {
  double alpha1 = 84, alpha2 = 84;  // the rotor (M = 0.358) gets the PD's stiffness: M α1 α2 ≈ k_p
  double kc = 0, kv = 0, k_static = 0;
  bool operator==(const ModelBasedGains&) const = default;
};

/// The proposed controller: (8) with the integral feedback μ(t) of (11).
struct ProposedGains {
  double alpha1 = 20, alpha2 = 20, ks = 200, beta = 50;
  bool operator==(const ProposedGains&) const = default;
};

/// The gains of the three controllers of one experiment.
struct Gains {
  PdGains pd;
  ModelBasedGains model_based;
  ProposedGains proposed;
  bool operator==(const Gains&) const = default;
};

class TrackingController {
 public:
  /// Allocates every buffer; the model and trajectory must outlive the controller.
  void Configure(ControllerKind kind, const Gains& gains, const EulerLagrangeModel& model,
                 const DesiredTrajectory& trajectory, double sample_period);
  /// τ at sample time t from the measured (quantized) position; velocity by backward difference.
  const Eigen::VectorXd& Update(double t, const Eigen::VectorXd& q_measured) noexcept;

  const Eigen::VectorXd& mu() const { return mu_; }
  const Eigen::VectorXd& velocity() const { return qd_; }
  const Eigen::VectorXd& error() const { return e1_; }

 private:
  // e2 = ė1 + α1 e1 and the part of (8) and (43) common to both: τ = M(q̈d + α1 ė1 + α2 e2) + V_m q̇ + G.
  void ComputedTorque(double alpha1, double alpha2) noexcept;

  ControllerKind kind_ = ControllerKind::kProposed;
  Gains gains_;
  const EulerLagrangeModel* model_ = nullptr;
  const DesiredTrajectory* trajectory_ = nullptr;
  double period_ = 1e-3;
  long samples_ = 0;
  Eigen::VectorXd q_prev_, qd_, q_des_, qd_des_, qdd_des_, e1_, e1_dot_, e2_, e2_initial_, integrand_prev_, integral_, mu_,
      tau_, gravity_, work_;
  Eigen::MatrixXd inertia_, coriolis_;
};

}  // namespace qsc::runtime::friction
