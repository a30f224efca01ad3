// IMU of the MK-Quadro's microcontroller board (Section III-A): a LIS344alh 3-axis
// accelerometer (resolution 0.0039 g0, range +-2 g0) and three ADXRS610 gyros (resolution
// 0.586 deg/s, range +-300 deg/s), sampled at rate_hz (>= 500 Hz, the attitude loop's rate).
//
// Measurement model, per axis, in this order:
//   a_meas = quantise(clamp(a_true + b_a + n_a, +-accel_range), accel_resolution)
//   w_meas = quantise(clamp(w_true + b_w + n_w, +-gyro_range),  gyro_resolution)
// a_true is the specific force in the body frame [m/s^2] (hover: (0, 0, -g)), w_true the body
// rate [rad/s]. b_a, b_w are constant biases drawn once per instance from N(0, bias_std^2)
// per axis (the turn-on bias); the gyro bias additionally random-walks with
// gyro_bias_walk_rps_per_sqrt_s (0 = constant). n_a, n_w are white Gaussian noises.
// quantise(x, r) = r * round(x / r) (round half away from zero). Clamping is to the
// representable range, and a clamped axis sets the sample's saturation flag (counted).
// The output codes are the integers n with |n| <= N = floor(range / r), so every output is an
// exact multiple of r and |output| <= range: at 2 g0 / 0.0039 g0 = 512.8 the end code is
// 512 r = 1.9968 g0 (0.16 % below the range), at 300 / 0.586 = 511.95 it is 511 r = 299.45 deg/s.
// An axis is saturated when |input| >= range or when it rounds past the end code. The
// saturation counters count samples (a sample with two clipped axes counts once).
// Gyro bias walk: b_w += walk sqrt(dt) N(0, 1) per axis with dt the time since the previous
// accepted sample (0 on the first). Every accepted sample draws exactly nine normals (accel
// noise, gyro noise, bias walk; x, y, z each) and a rejected call draws none.
//
// Frame: body (x forward, y right, z down). Units SI. Deterministic given the seed.
// Bad input (non-finite truth or time going backwards): the sample is not produced, the last
// good sample is returned with `valid = false`, and the rejection is counted in health().
#pragma once

#include <cstdint>
#include <random>

#include "swarm_teleop/core/common.hpp"
#include "swarm_teleop/sim/ziggurat_normal.hpp"
#include "swarm_teleop/wire/samples.hpp"

namespace swarm_teleop {
namespace sim {

struct ImuParams {
  /// Sample rate [Hz], [500, 10000] (the paper's attitude loop runs at 500 Hz). Default 500.
  double rate_hz = 500.0;
  /// Accelerometer resolution [m/s^2], (0, 1]. Default 0.0039 g0.
  double accel_resolution_mps2 = 0.0039 * core::kGravity_mps2;
  /// Accelerometer range (+-) [m/s^2], (0, 1000]. Default 2 g0.
  double accel_range_mps2 = 2.0 * core::kGravity_mps2;
  /// Accelerometer white-noise standard deviation per sample [m/s^2], [0, 10]. Default 0.05.
  double accel_noise_std_mps2 = 0.05;
  /// Standard deviation of the constant accelerometer bias per axis [m/s^2], [0, 5]. Default 0.05.
  double accel_bias_std_mps2 = 0.05;
  /// Gyro resolution [rad/s], (0, 1]. Default 0.586 deg/s.
  double gyro_resolution_rps = 0.586 * core::kPi / 180.0;
  /// Gyro range (+-) [rad/s], (0, 100]. Default 300 deg/s.
  double gyro_range_rps = 300.0 * core::kPi / 180.0;
  /// Gyro white-noise standard deviation per sample [rad/s], [0, 1]. Default 0.003 (~0.17 deg/s).
  double gyro_noise_std_rps = 0.003;
  /// Standard deviation of the turn-on gyro bias per axis [rad/s], [0, 1]. Default 0.002.
  double gyro_bias_std_rps = 0.002;
  /// Gyro bias random walk [rad/s/sqrt(s)], [0, 1]. Default 0 (constant bias).
  double gyro_bias_walk_rps_per_sqrt_s = 0.0;

  /// Throws core::ParamError naming the key ("imu.<field>").
  void validate() const;
  /// The acceptance limits of this sensor's output (its ranges and resolutions).
  wire::ImuLimits limits() const {
    wire::ImuLimits l;
    l.accel_range_mps2 = accel_range_mps2;
    l.accel_resolution_mps2 = accel_resolution_mps2;
    l.gyro_range_rps = gyro_range_rps;
    l.gyro_resolution_rps = gyro_resolution_rps;
    return l;
  }
};

/// The model's output is the links' IMU payload (what the MK-Quadro board sends).
using ImuSample = wire::ImuSample;

class ImuModel {
 public:
  /// Validates params (throws core::ParamError) and draws the turn-on biases from `seed`.
  ImuModel(const ImuParams& params, std::uint64_t seed);

  /// One sample at time t_s of the true specific force [m/s^2, body] and body rate [rad/s].
  /// The caller calls it at rate_hz (the model does not resample); t_s must not decrease.
  ImuSample measure(double t_s, const core::Vec3& specific_force_body_mps2,
                    const core::Vec3& rate_body_rps);

  const core::Vec3& accelBias_mps2() const { return bias_a_; }
  const core::Vec3& gyroBias_rps() const { return bias_w_; }
  /// Number of produced samples with at least one saturated accelerometer / gyro axis.
  std::uint64_t accelSaturations() const { return accel_saturations_; }
  std::uint64_t gyroSaturations() const { return gyro_saturations_; }
  const core::InputHealth& health() const { return health_; }
  const ImuParams& params() const { return p_; }

 private:
  ImuParams p_;
  std::mt19937_64 rng_;
  ZigguratNormal gauss_;  // N(0, 1), ziggurat_normal.hpp
  core::Vec3 bias_a_ = core::Vec3::Zero(), bias_w_ = core::Vec3::Zero();
  ImuSample last_;
  double last_t_s_ = -1e300;
  std::uint64_t accel_saturations_ = 0, gyro_saturations_ = 0;
  core::InputHealth health_;
};

/// r * round(x / r), round half away from zero (exposed for tests).
double quantise(double x, double resolution);

}  // namespace sim
}  // namespace swarm_teleop
