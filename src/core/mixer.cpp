#include "swarm_teleop/core/mixer.hpp"

#include <algorithm>

namespace swarm_teleop {
namespace core {

Mixer::Mixer(const QuadrotorParams& params) : p_(params) {
  p_.validate();
  const double f_hover = p_.hoverThrust_N() / 4.0;
  last_.rotor_force_N = Vec4::Constant(f_hover);
  last_.achieved = wrenchFromRotorForces(last_.rotor_force_N);
}

Wrench Mixer::wrenchFromRotorForces(const Vec4& f) const {
  const double L = p_.arm_length_m, c = p_.yaw_torque_coeff_m;
  Wrench w;
  w.thrust_N = f.sum();
  w.torque_body_Nm = Vec3(L * (f(3) - f(1)), L * (f(0) - f(2)), c * (-f(0) + f(1) - f(2) + f(3)));
  return w;
}

Vec4 Mixer::rotorForcesUnconstrained(const Wrench& r) const {
  const double L = p_.arm_length_m, c = p_.yaw_torque_coeff_m;
  const double t = r.thrust_N / 4.0;
  const double gx = r.torque_body_Nm.x() / (2.0 * L);
  const double gy = r.torque_body_Nm.y() / (2.0 * L);
  const double gz = r.torque_body_Nm.z() / (4.0 * c);
  return Vec4(t + gy - gz, t - gx + gz, t - gy - gz, t + gx + gz);
}

Vec3 Mixer::torqueCapacity(double thrust_N) const {
  const double t = std::clamp(thrust_N, 4.0 * p_.rotor_force_min_N, 4.0 * p_.rotor_force_max_N);
  const double h = std::max(0.0, std::min(t / 4.0 - p_.rotor_force_min_N,
                                          p_.rotor_force_max_N - t / 4.0));
  const double H = p_.rotor_force_max_N - p_.rotor_force_min_N;
  // Roll (or pitch) alone, yaw free: |g| <= min(H/2, 2h) (see mix()); yaw alone: |d| <= h.
  const double rp = 2.0 * p_.arm_length_m * std::min(0.5 * H, 2.0 * h);
  return Vec3(rp, rp, 4.0 * p_.yaw_torque_coeff_m * h);
}

MixerOutput Mixer::mix(const Wrench& req) {
  if (!std::isfinite(req.thrust_N) || !allFinite(req.torque_body_Nm)) {
    health_.count(Rejection::kNonFinite);
    return last_;
  }
  health_.count(Rejection::kNone);
  const double f_min = p_.rotor_force_min_N, f_max = p_.rotor_force_max_N;
  const double L = p_.arm_length_m, c = p_.yaw_torque_coeff_m;
  MixerOutput out;

  // 1. Thrust.
  const double thrust = std::clamp(req.thrust_N, 4.0 * f_min, 4.0 * f_max);
  out.thrust_saturated = (thrust != req.thrust_N);
  const double t = thrust / 4.0;

  // 2. Roll/pitch. With half-differences gx = gamma_x/(2L), gy = gamma_y/(2L) and yaw shift d,
  //    f = (t + gy - d, t - gx + d, t - gy - d, t + gx + d). Some d keeps all four in
  //    [f_min, f_max] iff |gx| <= H/2, |gy| <= H/2 and |gx| + |gy| <= 2 h, with H = f_max - f_min
  //    and h = min(t - f_min, f_max - t). If not, scale (gx, gy) by the largest common s.
  const double H = f_max - f_min;
  const double h = std::max(0.0, std::min(t - f_min, f_max - t));
  double gx = req.torque_body_Nm.x() / (2.0 * L);
  double gy = req.torque_body_Nm.y() / (2.0 * L);
  const double ax = std::abs(gx), ay = std::abs(gy);
  double s = 1.0;
  if (ax > 0.5 * H) s = std::min(s, 0.5 * H / ax);
  if (ay > 0.5 * H) s = std::min(s, 0.5 * H / ay);
  if (ax + ay > 2.0 * h) s = std::min(s, 2.0 * h / (ax + ay));
  if (s < 1.0) {
    gx *= s;
    gy *= s;
    out.roll_pitch_saturated = true;
  }
  const Vec4 base(t + gy, t - gx, t - gy, t + gx);

  // 3. Yaw: f1, f3 get -d, f2, f4 get +d with d = gamma_z / (4c). Clamp d to the interval that
  //    keeps all four in range (non-empty after step 2; it need not contain 0).
  const double d_lo = std::max({base(0) - f_max, base(2) - f_max, f_min - base(1), f_min - base(3)});
  const double d_hi = std::min({base(0) - f_min, base(2) - f_min, f_max - base(1), f_max - base(3)});
  const double d_req = req.torque_body_Nm.z() / (4.0 * c);
  const double d = std::clamp(d_req, d_lo, std::max(d_lo, d_hi));
  out.yaw_saturated = (d != d_req);

  const Vec4 f = base + Vec4(-d, d, -d, d);
  out.rotor_force_N = f.cwiseMax(f_min).cwiseMin(f_max);  // removes rounding only
  out.achieved = wrenchFromRotorForces(out.rotor_force_N);
  last_ = out;
  return out;
}

}  // namespace core
}  // namespace swarm_teleop
