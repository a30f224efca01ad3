#include "swarm_teleop/sim/mocap_model.hpp"

#include <cmath>

#include "swarm_teleop/core/rotation.hpp"

namespace swarm_teleop {
namespace sim {

namespace {

// Rounding tolerance on the schedule and on the delivery time [s]. The physics clock is usually
// n * dt and the schedule k / rate_hz; the same instant computed both ways can differ by an ulp
// (3 / 120 vs 25 * 0.001), which would otherwise take or deliver a sample one physics step late.
// 1 ns is far below any physics step and far above the rounding error of times < 1e6 s.
constexpr double kTimeEps_s = 1e-9;
// Time beyond which the schedule index k = floor(t * rate) could lose integer precision.
constexpr double kMaxTime_s = 1e9;
// In-flight queue bound: with latency <= 1 s and rate <= 1000 Hz at most ~1001 samples are in
// flight when poll() is called; if the caller never polls, the oldest are discarded (counted as
// skipped, which they would be on the next poll anyway) so memory stays bounded.
constexpr std::size_t kMaxInFlight = 4096;

bool isRotation(const core::Mat3& R) {
  return (R.transpose() * R - core::Mat3::Identity()).cwiseAbs().maxCoeff() < 1e-6 &&
         R.determinant() > 0.0;
}

}  // namespace

void MocapParams::validate() const {
  core::requireInRange("mocap.rate_hz", rate_hz, 1.0, 1000.0);
  core::requireInRange("mocap.latency_s", latency_s, 0.0, 1.0);
  core::requireInRange("mocap.position_noise_std_m", position_noise_std_m, 0.0, 0.1);
  core::requireInRange("mocap.attitude_noise_std_rad", attitude_noise_std_rad, 0.0, 0.1);
  core::requireInRange("mocap.dropout", dropout, 0.0, 1.0);
  if (dropout >= 1.0) {  // [0, 1): 1 would never deliver anything
    throw core::ParamError("mocap.dropout = 1 is out of range [0, 1)");
  }
}

MocapModel::MocapModel(const MocapParams& params, std::uint64_t seed) : p_(params), rng_(seed) {
  p_.validate();
}

bool MocapModel::wantsOffer(double t_s) const {
  if (!std::isfinite(t_s) || t_s < last_t_s_ || t_s > kMaxTime_s) return true;  // observe() counts it
  const double x = (t_s + kTimeEps_s) * p_.rate_hz;  // as in observe()
  return x >= 0.0 && static_cast<std::uint64_t>(std::floor(x)) >= next_k_;
}

void MocapModel::observe(double t_s, const core::RigidBodyState& truth) {
  if (!std::isfinite(t_s) || !core::allFinite(truth.pos_ned_m) ||
      !core::allFinite(truth.R_body_to_ned)) {
    health_.count(core::Rejection::kNonFinite);
    return;
  }
  if (t_s < last_t_s_) {
    health_.count(core::Rejection::kStale);
    return;
  }
  if (t_s > kMaxTime_s) {
    health_.count(core::Rejection::kOutOfRange);
    return;
  }
  if (!isRotation(truth.R_body_to_ned)) {
    health_.count(core::Rejection::kMalformed);
    return;
  }
  last_t_s_ = t_s;
  health_.count(core::Rejection::kNone);

  // Newest scheduled instant k <= t (within kTimeEps_s). Nothing is scheduled before t = 0.
  const double x = (t_s + kTimeEps_s) * p_.rate_hz;
  if (x < 0.0) return;
  const auto k_now = static_cast<std::uint64_t>(std::floor(x));
  if (k_now < next_k_) return;  // the next instant is still ahead
  // One sample per offer: if the caller offers slower than rate_hz, the instants between two
  // offers are missed (the tracker cannot sample a state it was not shown); seq = k + 1 of the
  // newest instant covered, so missed instants and drops both leave gaps in seq.
  next_k_ = k_now + 1;
  ++taken_;

  // The dropout draw and all six normals are made for every sample, dropped or not, so the
  // noise of sample k does not depend on the dropout probability (same seed, same noise).
  const bool drop = uniform_(rng_) < p_.dropout;
  core::Vec3 n_p, n_r;
  for (int i = 0; i < 3; ++i) n_p(i) = gauss_(rng_);
  for (int i = 0; i < 3; ++i) n_r(i) = gauss_(rng_);
  if (drop) {
    ++dropped_;
    return;
  }
  MocapSample s;
  s.stamp_s = t_s;  // the time the truth was actually sampled (on the grid within one offer)
  s.deliver_s = t_s + p_.latency_s;
  s.pos_ned_m = truth.pos_ned_m + p_.position_noise_std_m * n_p;
  s.rpy_rad = core::eulerFromRotation(truth.R_body_to_ned) + p_.attitude_noise_std_rad * n_r;
  // Roll and yaw are kept in (-pi, pi] as the tracker would report them; pitch is left as is
  // (a noisy pitch may exceed pi/2 by a few mrad near the singularity, harmlessly).
  s.rpy_rad(0) = core::wrapAngle(s.rpy_rad(0));
  s.rpy_rad(2) = core::wrapAngle(s.rpy_rad(2));
  s.seq = k_now + 1;
  if (in_flight_.size() >= kMaxInFlight) {
    in_flight_.pop_front();
    ++skipped_;
  }
  in_flight_.push_back(s);
}

bool MocapModel::poll(double t_s, MocapSample* out) {
  if (out == nullptr) {
    health_.count(core::Rejection::kMalformed);
    return false;
  }
  if (!std::isfinite(t_s)) {
    health_.count(core::Rejection::kNonFinite);
    return false;
  }
  // Samples are queued in stamp order with the same latency, hence in delivery order: the due
  // ones are a prefix of the queue. Only the newest is returned (a position loop wants the
  // freshest pose); the older due ones are discarded and counted.
  bool found = false;
  while (!in_flight_.empty() && in_flight_.front().deliver_s <= t_s + kTimeEps_s) {
    if (found) ++skipped_;
    *out = in_flight_.front();
    in_flight_.pop_front();
    found = true;
  }
  return found;
}

}  // namespace sim
}  // namespace swarm_teleop
