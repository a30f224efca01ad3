// Lagrangian model (3) of a 3-DOF haptic device (Omega.3-like), Sec. II-B:
//
//   M(q) q_ddot + C(q, q_dot) q_dot = tau + f   (+ workspace walls, + optional viscous friction)
//
// q [m] is the device-tip position (three translational DOF, device frame; the node maps it
// to NED), tau [N] the control force (16) and f [N] the human force.
//
// Inertia: M(q) = diag(m) + c1 q q^T + c2 diag(q_2^2, q_3^2, q_1^2) (1-based indices): SPD for
// all q, effective mass ~0.22-0.27 kg per axis, changing by <~20 % over the workspace. This
// mild configuration dependence makes C non-trivial. C is computed from the Christoffel
// symbols of the first kind, C_ij = sum_k (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i) q_dot_k / 2,
// which makes M_dot - 2C skew-symmetric, hence the device is passive (Sec. II-B):
// int (tau + f)^T q_dot dt = kappa(T) - kappa(0) (+ wall storage, + dissipation).
//
// Workspace: a cube of edge 2 half_edge_m (0.12 m) centred at q = 0, bounded by stiff damped
// unilateral walls: per axis, penetration p > 0 gives f_wall = -(k_w p + b_w p_dot) along the
// outward normal, clamped so that the wall only pushes (never pulls). Such a wall is passive
// (storage k_w p^2/2), so it does not affect (17).
//
// Force limit: tau is saturated in norm (direction kept) to force_limit_N before it is
// applied; saturation is reported (lastSaturated(), saturationCount()). Note that (17) is a
// property of the UNSATURATED law (16): saturation is a device limit outside the theory.
//
// Integration: classical RK4 over dt_s (default 1/2500 s, the master rate) split into
// `substeps`, with tau and f held constant over dt (zero-order hold, as a real device
// driver does), so the exact work of f over a step is f^T (q(t+dt) - q(t)).
// Bad input: non-finite tau or f is replaced by zero (counted in health()).
#pragma once

#include <cstdint>

#include "swarm_teleop/core/common.hpp"

namespace swarm_teleop {
namespace core {

struct HapticDeviceParams {
  /// Diagonal base inertia m [kg], each in [0.01, 10]. Default (0.22, 0.24, 0.27).
  Vec3 mass_kg = Vec3(0.22, 0.24, 0.27);
  /// c1 [kg/m^2] of the c1 q q^T term, [0, 1e3]. Default 4.
  double coupling_kgpm2 = 4.0;
  /// c2 [kg/m^2] of the c2 diag(q_2^2, q_3^2, q_1^2) term, [0, 1e4]. Default 10.
  double cross_kgpm2 = 10.0;
  /// Workspace half-edge [m], (0, 1]. Default 0.06 (0.12 m cube).
  double half_edge_m = 0.06;
  /// Wall stiffness k_w [N/m], [0, 1e6]. Default 2e4 (~3.5 mm at a 1 m/s impact).
  double wall_stiffness_Npm = 2.0e4;
  /// Wall damping b_w [N s/m], [0, 1e4]. Default 20.
  double wall_damping_Nspm = 20.0;
  /// Device viscous friction [N s/m], [0, 100]. Default 0 (not modelled).
  double viscous_damping_Nspm = 0.0;
  /// Norm limit on tau [N], (0, 1e6]. Default 10 N (Omega.3: ~12 N peak).
  double force_limit_N = 10.0;
  /// Step of step() [s], (0, 1]. Default 1/2500 s.
  double dt_s = 1.0 / 2500.0;
  /// RK4 substeps per step, [1, 1000]. Default 2.
  int substeps = 2;

  /// Throws ParamError naming the key ("device.mass_kg[0]", ...).
  void validate() const;
};

class HapticDeviceModel {
 public:
  explicit HapticDeviceModel(const HapticDeviceParams& params);

  /// Sets q [m] and q_dot [m/s]; non-finite values are rejected (counted), state unchanged.
  void setState(const Vec3& q_m, const Vec3& qdot_mps);

  /// Advances dt_s with tau [N] (saturated to force_limit_N) and f [N] held constant.
  void step(const Vec3& tau_N, const Vec3& f_N);

  const Vec3& q_m() const { return q_; }
  const Vec3& qdot_mps() const { return qd_; }
  double time_s() const { return t_; }
  /// tau actually applied in the last step (after saturation / rejection) [N].
  const Vec3& appliedTau_N() const { return tau_applied_; }
  bool lastSaturated() const { return last_saturated_; }
  std::uint64_t saturationCount() const { return saturations_; }

  /// M(q) [kg], SPD.
  Mat3 massMatrix(const Vec3& q_m) const;
  /// dM/dq_k [kg/m], k = 0, 1, 2.
  Mat3 massDerivative(const Vec3& q_m, int k) const;
  /// C(q, q_dot) [kg/s] from the Christoffel symbols (M_dot - 2C skew-symmetric).
  Mat3 coriolisMatrix(const Vec3& q_m, const Vec3& qdot_mps) const;
  /// Wall force [N] and wall potential k_w p^2/2 summed over axes [J].
  Vec3 wallForce_N(const Vec3& q_m, const Vec3& qdot_mps) const;
  double wallPotential_J(const Vec3& q_m) const;
  /// kappa(q, q_dot) = q_dot^T M(q) q_dot / 2 [J], of the current state or of given values.
  double kineticEnergy_J() const { return kineticEnergy_J(q_, qd_); }
  double kineticEnergy_J(const Vec3& q_m, const Vec3& qdot_mps) const;

  const HapticDeviceParams& params() const { return params_; }
  const InputHealth& health() const { return health_; }

 private:
  Vec3 acceleration(const Vec3& q, const Vec3& qd, const Vec3& force) const;

  HapticDeviceParams params_;
  Vec3 q_ = Vec3::Zero();
  Vec3 qd_ = Vec3::Zero();
  double t_ = 0.0;
  Vec3 tau_applied_ = Vec3::Zero();
  bool last_saturated_ = false;
  std::uint64_t saturations_ = 0;
  InputHealth health_;
};

}  // namespace core
}  // namespace swarm_teleop
