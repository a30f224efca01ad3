// Position, velocity and acceleration of a UAV from its motion-capture poses, for the position
// loop (7)-(8), which needs x and x_dot at 120 Hz while the tracker gives positions only
// (Section III-A). A fading-memory alpha-beta-gamma tracker (the steady-state Kalman filter of a
// constant-acceleration model), per axis, at the rate the samples arrive:
//
//   predict:  x <- x + v h + a h^2 / 2,   v <- v + a h,             h = stamp - last stamp
//   correct:  r = z - x;  x += alpha r;  v += beta r / h;  a += 2 gamma r / h^2
//   alpha = 1 - theta^3,  beta = 1.5 (1 - theta)^2 (1 + theta),  gamma = (1 - theta)^3 / 2
//
// theta in (0, 1) is the memory (critically damped fading memory: larger = smoother, slower).
// Unlike a finite difference followed by a low-pass (test_mocap_tracker's baseline), which lags
// a ramp in velocity by ~dt/2 + tau, this tracker has no steady-state lag for constant
// acceleration, so the position loop's damping acts on the present velocity. The outputs may be predicted
// forward over the tracker's known latency (outputs at stamp + latency_s).
//
// Frames and units: NED, SI. Bad samples (non-finite, stamp not increasing) are rejected and
// counted, and change nothing; a gap longer than max_gap_s re-initialises the tracker.
#pragma once

#include <cstdint>

#include "swarm_teleop/core/common.hpp"

namespace swarm_teleop {
namespace core {

struct MocapTrackerParams {
  /// Fading-memory factor theta, [0.05, 0.99]. Default 0.5 (memory ~ 2 samples at 120 Hz: the
  /// flight's; less lag on x_dot for the position loop than a longer memory).
  double theta = 0.5;
  /// Latency of the tracker's samples [s], [0, 1]: outputs are predicted forward by it. Default 0.
  double latency_s = 0.0;
  /// A gap between samples longer than this [s] re-initialises, (0, 10]. Default 0.1.
  double max_gap_s = 0.1;
  /// Output norm limits [m/s], [m/s^2]. Defaults 50 and 100.
  double max_speed_mps = 50.0;
  double max_accel_mps2 = 100.0;

  /// Throws ParamError naming the key ("mocap_tracker.<field>").
  void validate() const;
};

class MocapTracker {
 public:
  explicit MocapTracker(const MocapTrackerParams& params = MocapTrackerParams{});

  /// One pose sample taken at stamp_s [s] at pos_ned_m [m]. Returns false when rejected.
  bool update(double stamp_s, const Vec3& pos_ned_m);

  /// Estimates at the last stamp + latency_s. Before the second sample: the last position,
  /// zero velocity and acceleration.
  const Vec3& position_ned_m() const { return x_out_; }
  const Vec3& velocity_ned_mps() const { return v_out_; }
  const Vec3& acceleration_ned_mps2() const { return a_out_; }
  /// True once two samples have been accepted since the last (re-)initialisation.
  bool valid() const { return n_ >= 2; }
  std::uint64_t reinitialisations() const { return reinits_; }
  const InputHealth& health() const { return health_; }
  const MocapTrackerParams& params() const { return p_; }

 private:
  void output();

  MocapTrackerParams p_;
  double alpha_, beta_, gamma_;
  Vec3 x_ = Vec3::Zero(), v_ = Vec3::Zero(), a_ = Vec3::Zero();
  Vec3 x_out_ = Vec3::Zero(), v_out_ = Vec3::Zero(), a_out_ = Vec3::Zero();
  double last_stamp_s_ = 0.0;
  int n_ = 0;
  std::uint64_t reinits_ = 0;
  InputHealth health_;
};

}  // namespace core
}  // namespace swarm_teleop
