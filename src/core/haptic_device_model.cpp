#include "swarm_teleop/core/haptic_device_model.hpp"

namespace swarm_teleop {
namespace core {

void HapticDeviceParams::validate() const {
  requireAllInRange("device.mass_kg", mass_kg, 0.01, 10.0);
  requireInRange("device.coupling_kgpm2", coupling_kgpm2, 0.0, 1e3);
  requireInRange("device.cross_kgpm2", cross_kgpm2, 0.0, 1e4);
  requireAbove("device.half_edge_m", half_edge_m, 0.0, 1.0);
  requireInRange("device.wall_stiffness_Npm", wall_stiffness_Npm, 0.0, 1e6);
  requireInRange("device.wall_damping_Nspm", wall_damping_Nspm, 0.0, 1e4);
  requireInRange("device.viscous_damping_Nspm", viscous_damping_Nspm, 0.0, 100.0);
  requireAbove("device.force_limit_N", force_limit_N, 0.0, 1e6);
  requireAbove("device.dt_s", dt_s, 0.0, 1.0);
  if (substeps < 1 || substeps > 1000) {
    throw ParamError("device.substeps = " + std::to_string(substeps) +
                     " is out of range [1, 1000]");
  }
}

namespace {
const HapticDeviceParams& validated(const HapticDeviceParams& p) {
  p.validate();
  return p;
}
// Index of the coordinate that the c2 term of diagonal entry i depends on: (1, 2, 0).
constexpr int kCross[3] = {1, 2, 0};
}  // namespace

HapticDeviceModel::HapticDeviceModel(const HapticDeviceParams& params)
    : params_(validated(params)) {}

Mat3 HapticDeviceModel::massMatrix(const Vec3& q) const {
  Mat3 m = params_.mass_kg.asDiagonal();
  m += params_.coupling_kgpm2 * (q * q.transpose());
  for (int i = 0; i < 3; ++i) m(i, i) += params_.cross_kgpm2 * q(kCross[i]) * q(kCross[i]);
  return m;
}

Mat3 HapticDeviceModel::massDerivative(const Vec3& q, int k) const {
  Mat3 d = Mat3::Zero();
  if (k < 0 || k > 2) return d;
  // d/dq_k (c1 q q^T) = c1 (e_k q^T + q e_k^T)
  d.row(k) += params_.coupling_kgpm2 * q.transpose();
  d.col(k) += params_.coupling_kgpm2 * q;
  for (int i = 0; i < 3; ++i) {
    if (kCross[i] == k) d(i, i) += 2.0 * params_.cross_kgpm2 * q(k);
  }
  return d;
}

Mat3 HapticDeviceModel::coriolisMatrix(const Vec3& q, const Vec3& qd) const {
  // Christoffel symbols of the first kind: C_ij = sum_k G_ijk qd_k,
  // G_ijk = (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i) / 2.
  Mat3 dm[3];
  for (int k = 0; k < 3; ++k) dm[k] = massDerivative(q, k);
  Mat3 c = Mat3::Zero();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      double s = 0.0;
      for (int k = 0; k < 3; ++k) {
        s += 0.5 * (dm[k](i, j) + dm[j](i, k) - dm[i](j, k)) * qd(k);
      }
      c(i, j) = s;
    }
  }
  return c;
}

Vec3 HapticDeviceModel::wallForce_N(const Vec3& q, const Vec3& qd) const {
  const double h = params_.half_edge_m;
  const double kw = params_.wall_stiffness_Npm;
  const double bw = params_.wall_damping_Nspm;
  Vec3 f = Vec3::Zero();
  for (int i = 0; i < 3; ++i) {
    if (q(i) > h) {
      f(i) = std::min(0.0, -(kw * (q(i) - h) + bw * qd(i)));  // pushes inward only
    } else if (q(i) < -h) {
      f(i) = std::max(0.0, kw * (-h - q(i)) - bw * qd(i));
    }
  }
  return f;
}

double HapticDeviceModel::wallPotential_J(const Vec3& q) const {
  const double h = params_.half_edge_m;
  double e = 0.0;
  for (int i = 0; i < 3; ++i) {
    const double p = std::max(0.0, std::abs(q(i)) - h);
    e += 0.5 * params_.wall_stiffness_Npm * p * p;
  }
  return e;
}

double HapticDeviceModel::kineticEnergy_J(const Vec3& q, const Vec3& qd) const {
  return 0.5 * qd.dot(massMatrix(q) * qd);
}

Vec3 HapticDeviceModel::acceleration(const Vec3& q, const Vec3& qd, const Vec3& force) const {
  // eq. (3): M q_ddot = tau + f - C q_dot (+ walls, friction)
  const Vec3 rhs = force + wallForce_N(q, qd) - params_.viscous_damping_Nspm * qd -
                   coriolisMatrix(q, qd) * qd;
  return massMatrix(q).llt().solve(rhs);
}

void HapticDeviceModel::setState(const Vec3& q_m, const Vec3& qdot_mps) {
  if (!allFinite(q_m) || !allFinite(qdot_mps)) {
    health_.count(Rejection::kNonFinite);
    return;
  }
  q_ = q_m;
  qd_ = qdot_mps;
}

void HapticDeviceModel::step(const Vec3& tau_N, const Vec3& f_N) {
  Vec3 tau = tau_N;
  Vec3 f = f_N;
  if (!allFinite(tau)) {
    health_.count(Rejection::kNonFinite);
    tau.setZero();
  }
  if (!allFinite(f)) {
    health_.count(Rejection::kNonFinite);
    f.setZero();
  }
  last_saturated_ = tau.norm() > params_.force_limit_N;
  if (last_saturated_) {
    ++saturations_;
    tau = clampNorm(tau, params_.force_limit_N);
  }
  tau_applied_ = tau;
  const Vec3 u = tau + f;  // held constant over the step (ZOH)
  const double h = params_.dt_s / params_.substeps;
  Vec3 q = q_;
  Vec3 v = qd_;
  for (int s = 0; s < params_.substeps; ++s) {  // classical RK4 on (q, v)
    const Vec3 a1 = acceleration(q, v, u);
    const Vec3 v1 = v;
    const Vec3 a2 = acceleration(q + 0.5 * h * v1, v + 0.5 * h * a1, u);
    const Vec3 v2 = v + 0.5 * h * a1;
    const Vec3 a3 = acceleration(q + 0.5 * h * v2, v + 0.5 * h * a2, u);
    const Vec3 v3 = v + 0.5 * h * a2;
    const Vec3 a4 = acceleration(q + h * v3, v + h * a3, u);
    const Vec3 v4 = v + h * a3;
    q += (h / 6.0) * (v1 + 2.0 * v2 + 2.0 * v3 + v4);
    v += (h / 6.0) * (a1 + 2.0 * a2 + 2.0 * a3 + a4);
  }
  if (allFinite(q) && allFinite(v)) {
    q_ = q;
    qd_ = v;
  } else {  // cannot happen with validated parameters; never let NaN out
    health_.count(Rejection::kNonFinite);
    qd_.setZero();
  }
  t_ += params_.dt_s;
}

}  // namespace core
}  // namespace swarm_teleop
