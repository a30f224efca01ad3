#include "swarm_teleop/sim/imu_model.hpp"

#include <algorithm>
#include <cmath>

namespace swarm_teleop {
namespace sim {

namespace {

using core::Vec3;

// One axis of an ADC-type sensor: clamp to the physical range, then quantise to the code grid.
// The end codes are +-N r with N = floor(range / r): the grid does not, in general, contain the
// range itself (2 g0 / 0.0039 g0 = 512.8), and a real converter cannot output a code it does not
// have, so a clamped value that would round to N + 1 is pinned to N. That keeps every output an
// exact integer multiple of r and |output| <= range.
// Returns true when the axis saturated: the input was at or beyond the range, or it rounded past
// the end code (the tiny band between N r + r/2 and the range, if any).
bool convert(double x, double resolution, double range, double* out) {
  const double n_max = std::floor(range / resolution);
  const double clamped = std::clamp(x, -range, range);
  const double code = std::round(clamped / resolution);  // half away from zero
  const double code_pinned = std::clamp(code, -n_max, n_max);
  *out = resolution * code_pinned;
  return std::abs(x) >= range || code != code_pinned;
}

}  // namespace

double quantise(double x, double resolution) { return resolution * std::round(x / resolution); }

void ImuParams::validate() const {
  core::requireInRange("imu.rate_hz", rate_hz, 500.0, 10000.0);
  core::requireAbove("imu.accel_resolution_mps2", accel_resolution_mps2, 0.0, 1.0);
  core::requireAbove("imu.accel_range_mps2", accel_range_mps2, 0.0, 1000.0);
  // A range below one resolution step would have no code except 0.
  core::requireInRange("imu.accel_range_mps2", accel_range_mps2, accel_resolution_mps2, 1000.0);
  core::requireInRange("imu.accel_noise_std_mps2", accel_noise_std_mps2, 0.0, 10.0);
  core::requireInRange("imu.accel_bias_std_mps2", accel_bias_std_mps2, 0.0, 5.0);
  core::requireAbove("imu.gyro_resolution_rps", gyro_resolution_rps, 0.0, 1.0);
  core::requireAbove("imu.gyro_range_rps", gyro_range_rps, 0.0, 100.0);
  core::requireInRange("imu.gyro_range_rps", gyro_range_rps, gyro_resolution_rps, 100.0);
  core::requireInRange("imu.gyro_noise_std_rps", gyro_noise_std_rps, 0.0, 1.0);
  core::requireInRange("imu.gyro_bias_std_rps", gyro_bias_std_rps, 0.0, 1.0);
  core::requireInRange("imu.gyro_bias_walk_rps_per_sqrt_s", gyro_bias_walk_rps_per_sqrt_s, 0.0,
                       1.0);
}

ImuModel::ImuModel(const ImuParams& params, std::uint64_t seed) : p_(params), rng_(seed) {
  p_.validate();
  // Turn-on biases: accelerometer axes first, then gyro axes (fixed order => reproducible).
  for (int i = 0; i < 3; ++i) bias_a_(i) = p_.accel_bias_std_mps2 * gauss_(rng_);
  for (int i = 0; i < 3; ++i) bias_w_(i) = p_.gyro_bias_std_rps * gauss_(rng_);
}

ImuSample ImuModel::measure(double t_s, const Vec3& specific_force_body_mps2,
                            const Vec3& rate_body_rps) {
  // Reject before touching the RNG: a rejected call must not shift the noise sequence of the
  // following good samples (the run stays reproducible whatever the bad inputs were).
  if (!std::isfinite(t_s) || !core::allFinite(specific_force_body_mps2) ||
      !core::allFinite(rate_body_rps)) {
    health_.count(core::Rejection::kNonFinite);
    ImuSample held = last_;
    held.valid = false;
    return held;
  }
  if (t_s < last_t_s_) {
    health_.count(core::Rejection::kStale);
    ImuSample held = last_;
    held.valid = false;
    return held;
  }
  // The bias walk uses the true elapsed time (0 on the first sample), so its variance after T
  // seconds is walk^2 T whatever the call rate. All nine normals are drawn on every sample,
  // even when a std is 0, so the sequence layout never depends on the parameters' values.
  const double dt = (last_.seq == 0) ? 0.0 : (t_s - last_t_s_);
  const double walk = p_.gyro_bias_walk_rps_per_sqrt_s * std::sqrt(dt);
  Vec3 n_a, n_w, n_b;
  for (int i = 0; i < 3; ++i) n_a(i) = gauss_(rng_);
  for (int i = 0; i < 3; ++i) n_w(i) = gauss_(rng_);
  for (int i = 0; i < 3; ++i) n_b(i) = gauss_(rng_);
  bias_w_ += walk * n_b;

  ImuSample s;
  s.stamp_s = t_s;
  for (int i = 0; i < 3; ++i) {
    const double a = specific_force_body_mps2(i) + bias_a_(i) + p_.accel_noise_std_mps2 * n_a(i);
    const double w = rate_body_rps(i) + bias_w_(i) + p_.gyro_noise_std_rps * n_w(i);
    s.accel_saturated |=
        convert(a, p_.accel_resolution_mps2, p_.accel_range_mps2, &s.accel_body_mps2(i));
    s.gyro_saturated |= convert(w, p_.gyro_resolution_rps, p_.gyro_range_rps, &s.gyro_body_rps(i));
  }
  if (s.accel_saturated) ++accel_saturations_;
  if (s.gyro_saturated) ++gyro_saturations_;
  s.valid = true;
  s.seq = last_.seq + 1;
  last_ = s;
  last_t_s_ = t_s;
  health_.count(core::Rejection::kNone);
  return s;
}

}  // namespace sim
}  // namespace swarm_teleop
