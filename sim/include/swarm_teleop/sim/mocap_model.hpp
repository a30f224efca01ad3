// External motion-tracking system (Section III-A: "an external motion tracking system retrieves
// the current position/orientation of the quadrotors"; Section III-C: its data are used
// directly by the position controller). Modelled as a pose sampler at its own rate with a
// fixed latency and Gaussian noise:
//   every 1/rate_hz s (exact schedule from t = 0) a sample of the true pose is taken,
//     pos_meas = x + n_p,  rpy_meas = (roll, pitch, yaw) + n_r   (n ~ N(0, std^2) per axis),
//   and it is delivered latency_s later (in order). Optionally a sample is dropped with
//   probability dropout (marker occlusion).
// The tracker gives pose only, as a real one does; velocity is estimated downstream
// (core/mocap_tracker.hpp).
//
// Timing details: the schedule and the delivery test use a 1 ns rounding tolerance (so that a
// physics clock n * dt and the schedule k / rate_hz agree on shared instants); stamp_s is the
// offer time at which the sample was taken (within one physics step after k / rate_hz). One
// sample is taken per offer: offering slower than rate_hz misses instants. seq = k + 1 of the
// instant, so drops and missed instants leave gaps. samplesTaken() counts taken samples
// including the dropped ones. Roll and yaw are wrapped to (-pi, pi] after the noise is added.
// Every taken sample draws one uniform (dropout) and six normals, dropped or not.
//
// Frame: NED world; roll, pitch, yaw as rotation.hpp (ZYX). Units SI. Deterministic by seed.
// Bad input (non-finite truth or time: kNonFinite; time going backwards: kStale; t_s > 1e9 s:
// kOutOfRange; R not a rotation to 1e-6: kMalformed; poll(t, nullptr): kMalformed): ignored
// and counted in health(). At most 4096 samples are kept in flight (older ones are skipped).
#pragma once

#include <cstdint>
#include <deque>
#include <random>

#include "swarm_teleop/core/common.hpp"
#include "swarm_teleop/sim/ziggurat_normal.hpp"
#include "swarm_teleop/core/rigid_body_model.hpp"
#include "swarm_teleop/wire/samples.hpp"

namespace swarm_teleop {
namespace sim {

struct MocapParams {
  /// Sample rate [Hz], [1, 1000]. Default 120 (a Vicon-class tracker at the position loop's rate).
  double rate_hz = 120.0;
  /// Latency from sampling to delivery [s], [0, 1]. Default 0.005.
  double latency_s = 0.005;
  /// Position noise standard deviation per axis [m], [0, 0.1]. Default 0.0005.
  double position_noise_std_m = 0.0005;
  /// Attitude noise standard deviation per angle [rad], [0, 0.1]. Default 0.1 deg (the
  /// scenarios' plant.mocap.attitude_noise_std_deg).
  double attitude_noise_std_rad = 0.1 * (core::kPi / 180.0);
  /// Probability that a sample is lost (occlusion), [0, 1). Default 0.
  double dropout = 0.0;

  /// Throws core::ParamError naming the key ("mocap.<field>").
  void validate() const;
};

/// The model's output is the links' mocap payload (what the motion-capture system sends).
using MocapSample = wire::MocapSample;

class MocapModel {
 public:
  /// Validates params (throws core::ParamError).
  MocapModel(const MocapParams& params, std::uint64_t seed);

  /// Offers the true state at time t_s (call at the physics rate, t_s non-decreasing). Samples
  /// are taken at the first offer at or after each scheduled instant k / rate_hz.
  void observe(double t_s, const core::RigidBodyState& truth);

  /// False when an offer at t_s would take nothing: t_s is finite, in range, not earlier than the
  /// last offer and its newest scheduled instant was taken already. Such an offer changes only
  /// the offer counts in health(), so a caller may skip it and save reading the truth.
  bool wantsOffer(double t_s) const;

  /// The newest sample whose deliver_s <= t_s and that was not returned before; older due
  /// samples are skipped (counted in skipped()). Returns false when nothing new is due.
  bool poll(double t_s, MocapSample* out);

  std::uint64_t samplesTaken() const { return taken_; }
  std::uint64_t samplesDropped() const { return dropped_; }
  std::uint64_t skipped() const { return skipped_; }
  const core::InputHealth& health() const { return health_; }
  const MocapParams& params() const { return p_; }

 private:
  MocapParams p_;
  std::mt19937_64 rng_;
  ZigguratNormal gauss_;  // N(0, 1), ziggurat_normal.hpp
  std::uniform_real_distribution<double> uniform_{0.0, 1.0};
  std::deque<MocapSample> in_flight_;
  std::uint64_t next_k_ = 0, taken_ = 0, dropped_ = 0, skipped_ = 0;
  double last_t_s_ = -1e300;
  core::InputHealth health_;
};

}  // namespace sim
}  // namespace swarm_teleop
