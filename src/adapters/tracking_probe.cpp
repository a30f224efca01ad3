// VP-UAV tracking error by header stamps, online (include/swarm_teleop/adapters/tracking_probe.hpp).
#include "swarm_teleop/adapters/tracking_probe.hpp"

#include <algorithm>
#include <cmath>

namespace swarm_teleop {
namespace adapters {

void TrackingProbeParams::validate() const {
  core::requireAbove("tracking_probe.max_gap_s", max_gap_s, 0.0, 1.0);
  core::requireInRange("tracking_probe.settle_s", settle_s, 0.0, 3600.0);
  core::requireAbove("tracking_probe.final_after_s", final_after_s, max_gap_s, 60.0);
  core::requireAbove("tracking_probe.keep_s", keep_s, final_after_s + max_gap_s, 600.0);
}

TrackingProbe::TrackingProbe(int num_uavs, const TrackingProbeParams& p) : p_(p) {
  p_.validate();
  if (num_uavs < 0) throw core::ParamError("TrackingProbe: num_uavs = " + std::to_string(num_uavs) + " < 0");
  uav_.resize(static_cast<std::size_t>(num_uavs));
}

bool TrackingProbe::validId(core::UavId id) {
  if (id.inTeam(numUavs())) return true;
  ++bad_ids_;
  return false;
}

void TrackingProbe::addVp(core::UavId id, double stamp_s, const core::Vec3& p_m) {
  if (!validId(id)) return;
  Uav& u = uav_[id.index()];
  auto& vp = u.vp;
  const Sample s{stamp_s, p_m};
  if (vp.empty() || vp.back().t_s <= stamp_s) {
    vp.push_back(s);
  } else {  // out of stamp order: keep the deque sorted
    vp.insert(std::upper_bound(vp.begin(), vp.end(), stamp_s, [](double t, const Sample& v) { return t < v.t_s; }), s);
  }
  // Never drop what an odometry sample still waiting for its pair may need.
  double oldest_kept = vp.back().t_s - p_.keep_s;
  if (!u.pending.empty()) oldest_kept = std::min(oldest_kept, u.pending.front().t_s - p_.max_gap_s);
  while (!vp.empty() && vp.front().t_s < oldest_kept) vp.pop_front();
}

void TrackingProbe::addOdom(core::UavId id, double stamp_s, const core::Vec3& p_m) {
  if (!validId(id)) return;
  if (!have_first_) {
    have_first_ = true;
    first_odom_s_ = stamp_s;
  }
  uav_[id.index()].pending.push_back({stamp_s, p_m});
}

void TrackingProbe::pairInto(Uav& u, const Sample& o) {
  if (o.t_s - first_odom_s_ <= p_.settle_s || u.vp.empty()) return;
  // First VP stamped at or after t_o; the nearest is it or the one before (earlier on a tie).
  const auto k = std::lower_bound(u.vp.begin(), u.vp.end(), o.t_s, [](const Sample& v, double t) { return v.t_s < t; });
  const Sample* best = nullptr;
  if (k != u.vp.begin()) best = &*(k - 1);
  if (k != u.vp.end() && (best == nullptr || std::abs(k->t_s - o.t_s) < std::abs(best->t_s - o.t_s))) best = &*k;
  if (std::abs(best->t_s - o.t_s) >= p_.max_gap_s) return;
  const double e = (best->p_m - o.p_m).norm();
  TrackingWindowUav& w = u.window;
  w.max_error_m = std::max(w.max_error_m, e);
  ++w.pairs;
  w.last_odom_s = std::max(w.last_odom_s, o.t_s);
  ++total_pairs_;
}

void TrackingProbe::process(double now_s) {
  for (Uav& u : uav_) {
    while (!u.pending.empty()) {
      const Sample& o = u.pending.front();
      const bool vp_past = !u.vp.empty() && u.vp.back().t_s >= o.t_s + p_.max_gap_s;
      if (!vp_past && now_s - o.t_s <= p_.final_after_s) break;  // a nearer VP may still come
      pairInto(u, o);
      u.pending.pop_front();
    }
  }
}

std::vector<TrackingWindowUav> TrackingProbe::takeWindow() {
  std::vector<TrackingWindowUav> out;
  out.reserve(uav_.size());
  for (Uav& u : uav_) {
    out.push_back(u.window);
    u.window = TrackingWindowUav{};
  }
  return out;
}

}  // namespace adapters
}  // namespace swarm_teleop
