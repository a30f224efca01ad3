#include "swarm_teleop/core/vp_integrator.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <utility>

namespace swarm_teleop {
namespace core {

void VpParams::validate() const {
  inter_vp.validate();
  obstacle.validate();
  proximity.validate();
  requireAbove("vp.dt_s", dt_s, 0.0, 1.0);
  requireAbove("vp.max_dt_s", max_dt_s, 0.0, 10.0);
  requireAbove("vp.max_speed_mps", max_speed_mps, 0.0, 100.0);
  requireAbove("vp.max_substep_m", max_substep_m, 0.0, 1.0);
  requireAbove("vp.substep_clearance_fraction", substep_clearance_fraction, 0.0, 1.0);
  requireInRange("vp.max_substeps", max_substeps, 1, 1000);
  requireAbove("vp.max_ut_mps", max_ut_mps, 0.0, 100.0);
  requireInRange("vp.accel_filter_tau_s", accel_filter_tau_s, 0.0, 10.0);
  requireAbove("vp.max_raw_accel_mps2", max_raw_accel_mps2, 0.0, 1e4);
  requireAbove("vp.max_accel_mps2", max_accel_mps2, 0.0, 1e4);
  requireInRange("vp.obstacle_braking_mps2", obstacle_braking_mps2, 0.0, 100.0);
  if (dt_s > max_dt_s) {
    std::ostringstream os;
    os << "vp.dt_s = " << dt_s << " must be <= vp.max_dt_s = " << max_dt_s;
    throw ParamError(os.str());
  }
}

VirtualPoint::VirtualPoint(const VpParams& params, int id, const Vec3& p0_ned_m,
                           std::vector<NeighbourSpec> neighbours)
    : params_(params), id_(id), neighbours_(std::move(neighbours)), obs_pot_(params.obstacle),
      prox_pot_(params.proximity) {
  params_.validate();
  requireAllInRange("vp.p0_ned_m", p0_ned_m, -1e6, 1e6);
  edge_pot_.reserve(neighbours_.size());
  for (std::size_t k = 0; k < neighbours_.size(); ++k) {
    if (neighbours_[k].id == id_) {
      throw ParamError("vp.neighbours[" + std::to_string(k) + "].id = " +
                       std::to_string(id_) + " equals the VP's own id (self loop)");
    }
    edge_pot_.emplace_back(params_.inter_vp, neighbours_[k].desired_m);
  }
  valid_.assign(neighbours_.size(), 1);
  state_.p_ned_m = p0_ned_m;
  // The braking curve reaches the speed cap at r_c + v_cap^2 / (2 a_b): no VP is faster.
  if (params_.obstacle_braking_mps2 > 0.0)
    braking_range_m_ = obs_pot_.margin_m() + params_.max_speed_mps * params_.max_speed_mps / (2.0 * params_.obstacle_braking_mps2);
}

double VirtualPoint::brakingSpeed_mps(double delta_m) const {
  if (!(params_.obstacle_braking_mps2 > 0.0)) return std::numeric_limits<double>::infinity();
  return std::sqrt(2.0 * params_.obstacle_braking_mps2 * std::max(0.0, delta_m - obs_pot_.margin_m()));
}

void VirtualPoint::reset(const Vec3& p0_ned_m) {
  requireAllInRange("vp.p0_ned_m", p0_ned_m, -1e6, 1e6);
  const InputHealth h = health_;
  state_ = VpState{};
  state_.p_ned_m = p0_ned_m;
  health_ = h;
  have_prev_dp_ = false;
}

VirtualPoint::Field VirtualPoint::field(const Vec3& p, const Vec3& ut, const Surroundings& around,
                                        const unsigned char* valid) const {
  Field out;
  Vec3 uc = Vec3::Zero();
  Vec3 uo = Vec3::Zero();
  double clearance = std::numeric_limits<double>::infinity();
  // eq. (11): neighbours on G only.
  for (std::size_t k = 0; k < neighbours_.size(); ++k) {
    if (valid != nullptr && !valid[k]) continue;
    const Vec3 x = p - around.neighbours[k];
    const InterVpPotential& pot = edge_pot_[k];
    // Coincident VPs: antisymmetric tie-break from the ids so that u^c still sums to zero.
    const Vec3 tie = id_ < neighbours_[k].id ? Vec3(Vec3::UnitX()) : Vec3(-Vec3::UnitX());
    uc -= pot.gradient(x, tie);
    const double r = x.norm();
    clearance = std::min(clearance, std::min(r - pot.collision_m(), pot.separation_m() - r));
  }
  // (10'): every peer within range R, G neighbours or not.
  Vec3 up = Vec3::Zero();
  bool any_peer = false;
  if (prox_pot_.enabled()) {
    const double range = prox_pot_.range_m();
    for (std::size_t k = 0; k < around.n_peers; ++k) {
      const VpPeer& q = around.peers[k];
      const Vec3 x = p - q.p_ned_m;
      if (!(x.squaredNorm() < range * range) || !usablePeer(q)) continue;
      const Vec3 tie = id_ < q.id ? Vec3(Vec3::UnitX()) : Vec3(-Vec3::UnitX());
      up -= prox_pot_.gradient(x, tie);
      clearance = std::min(clearance, x.norm() - prox_pot_.distance_m());
      any_peer = true;
    }
  }
  // eq. (12): obstacles within the influence distance only (O_i).
  const double d_infl = obs_pot_.influence_m();
  const double reach = std::max(d_infl, braking_range_m_);
  Vec3 v = ut + uc;
  int n_near = 0;
  for (std::size_t r = 0; r < around.n_obstacles; ++r) {
    const ObstacleQuery q = around.obstacles[r].query(p);
    if (!(q.distance_m < reach)) continue;
    if (braking_range_m_ > 0.0) {  // keep the kMaxBraking nearest for the braking curve
      if (n_near < kMaxBraking) {
        near_[n_near++] = q;
      } else {
        int far = 0;
        for (int k = 1; k < kMaxBraking; ++k)
          if (near_[k].distance_m > near_[far].distance_m) far = k;
        if (q.distance_m < near_[far].distance_m) near_[far] = q;
      }
    }
    if (!(q.distance_m < d_infl)) continue;
    uo -= obs_pot_.gradient(q.distance_m, q.normal_ned);
    clearance = std::min(clearance, q.distance_m - obs_pot_.margin_m());
  }
  v += uo;  // eq. (10)
  if (any_peer) v += up;  // (10'); skipped when idle, so the paper's sums stay as they were
  // The braking curve (header): at most v_max(delta) toward each obstacle within reach.
  bool braked = false;
  if (braking_range_m_ > 0.0) {
    for (int k = 0; k < n_near; ++k) {
      const double approach = -v.dot(near_[k].normal_ned);  // > 0: toward the obstacle
      const double allowed = brakingSpeed_mps(near_[k].distance_m);
      if (approach > allowed) {
        v += (approach - allowed) * near_[k].normal_ned;
        braked = true;
      }
    }
  }
  out.velocity_ned_mps = v;
  out.uc_ned_mps = uc;
  out.uo_ned_mps = uo;
  out.up_ned_mps = up;
  out.clearance_m = clearance;
  out.braked = braked;
  return out;
}

bool VirtualPoint::screenInputs(const Vec3& u_t, const Surroundings& around, Vec3* ut_out) {
  bool rejected = false;
  // u^t: non-finite -> 0; too large -> scaled down (direction kept).
  Vec3 ut = u_t;
  if (!ut.allFinite()) {
    health_.count(Rejection::kNonFinite);
    ut.setZero();
    rejected = true;
  } else if (ut.norm() > params_.max_ut_mps) {
    health_.count(Rejection::kOutOfRange);
    ut = clampNorm(ut, params_.max_ut_mps);
    rejected = true;
  }
  *ut_out = ut;
  // Neighbours: a non-finite (or missing) position -> neighbour absent this step.
  const Vec3* nbr = around.neighbours;
  const std::size_t n_nbr = around.n_neighbours;
  for (std::size_t k = 0; k < neighbours_.size(); ++k) {
    if (k >= n_nbr || nbr == nullptr) {
      valid_[k] = 0;
      health_.count(Rejection::kMalformed);
      rejected = true;
    } else if (!nbr[k].allFinite()) {
      valid_[k] = 0;
      health_.count(Rejection::kNonFinite);
      rejected = true;
    } else if (nbr[k].cwiseAbs().maxCoeff() > 1e6) {
      valid_[k] = 0;
      health_.count(Rejection::kOutOfRange);
      rejected = true;
    } else {
      valid_[k] = 1;
    }
  }
  if (n_nbr > neighbours_.size()) {
    health_.count(Rejection::kMalformed);  // extra entries ignored
    rejected = true;
  }
  // Peers: an unusable entry is skipped by field(); counted here, once per step.
  for (std::size_t k = 0; k < around.n_peers; ++k) {
    const VpPeer& q = around.peers[k];
    if (usablePeer(q)) continue;
    health_.count(q.id == id_ ? Rejection::kMalformed
                              : (!q.p_ned_m.allFinite() ? Rejection::kNonFinite : Rejection::kOutOfRange));
    rejected = true;
  }
  return rejected;
}

VirtualPoint::Integration VirtualPoint::integrate(double dt, const Vec3& ut, const Surroundings& around,
                                                   const Field& f0) {
  Vec3 f = f0.velocity_ned_mps;
  double clearance = f0.clearance_m;
  bool braked = f0.braked;
  // Adaptive sub-stepped explicit Euler with a path-length cap (see header).
  const double max_path = params_.max_speed_mps * dt;
  Vec3 p = state_.p_ned_m;
  double t_rem = dt, path = 0.0;
  int n = 0;
  bool capped = false;
  while (t_rem > 0.0) {
    const double speed = f.norm();
    if (!(speed > 1e-12)) break;  // at rest in the frozen field
    double allowed = params_.max_substep_m;
    if (clearance > 0.0) {
      allowed = std::min(allowed,
                         std::max(1e-3, params_.substep_clearance_fraction * clearance));
    }
    double h = std::min(t_rem, allowed / speed);
    if (path + speed * h >= max_path) {
      h = std::max(0.0, (max_path - path) / speed);
      capped = true;
    }
    p += h * f;
    path += speed * h;
    t_rem = (h >= t_rem) ? 0.0 : t_rem - h;
    ++n;
    if (capped || t_rem <= 0.0) break;
    if (n >= params_.max_substeps) { ++substep_limits_; break; }
    const Field fk = field(p, ut, around, valid_.data());
    f = fk.velocity_ned_mps;
    clearance = fk.clearance_m;
    braked = braked || fk.braked;
  }
  return Integration{p, t_rem, n, capped, braked};
}

Vec3 VirtualPoint::smoothedAcceleration(const Vec3& dp, double dt) const {
  // Smooth p_ddot: clamped finite difference through a first-order low-pass, clamped again.
  Vec3 ddp = state_.ddp_ned_mps2;
  if (have_prev_dp_) {
    const Vec3 raw = clampNorm((dp - state_.dp_ned_mps) / dt, params_.max_raw_accel_mps2);
    const double tau = params_.accel_filter_tau_s;
    const double alpha = dt / (tau + dt);
    ddp = clampNorm(ddp + alpha * (raw - ddp), params_.max_accel_mps2);
  }
  return ddp;
}

const VpState& VirtualPoint::step(double dt, const Vec3& u_t, const Surroundings& around_in) {
  if (!std::isfinite(dt)) {
    health_.count(Rejection::kNonFinite);
    state_.substeps = 0;
    return state_;  // safe hold: last good state
  }
  if (dt <= 0.0 || dt > params_.max_dt_s) {
    health_.count(Rejection::kOutOfRange);
    state_.substeps = 0;
    return state_;
  }
  Surroundings around = around_in;
  if (around.obstacles == nullptr) around.n_obstacles = 0;
  if (around.peers == nullptr) around.n_peers = 0;
  Vec3 ut;
  if (!screenInputs(u_t, around, &ut)) health_.count(Rejection::kNone);

  const Vec3 p0 = state_.p_ned_m;
  const Field f0 = field(p0, ut, around, valid_.data());
  Integration in = integrate(dt, ut, around, f0);
  if (in.capped) ++speed_caps_;
  if (in.braked) ++brakings_;
  if (!in.p_ned_m.allFinite()) in.p_ned_m = p0;  // defensive; cannot happen with finite saturated fields

  Vec3 dp;
  if (in.substeps == 1 && !in.capped && in.t_rem_s <= 0.0) {
    dp = f0.velocity_ned_mps;  // a single Euler step: the realised velocity is eq. (10) at p(k) exactly
  } else {
    dp = (in.p_ned_m - p0) / dt;
  }
  const Vec3 ddp = smoothedAcceleration(dp, dt);
  have_prev_dp_ = true;

  state_.p_ned_m = in.p_ned_m;
  state_.dp_ned_mps = dp;
  state_.ddp_ned_mps2 = ddp;
  state_.ut_ned_mps = ut;
  state_.uc_ned_mps = f0.uc_ned_mps;
  state_.uo_ned_mps = f0.uo_ned_mps;
  state_.up_ned_mps = f0.up_ned_mps;
  state_.substeps = in.substeps;
  state_.speed_capped = in.capped;
  state_.braked = in.braked;
  return state_;
}

}  // namespace core
}  // namespace swarm_teleop
