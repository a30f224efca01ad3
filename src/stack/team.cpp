#include "swarm_teleop/core/uav_id.hpp"
#include "swarm_teleop/stack/team.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace swarm_teleop {
namespace stack {

namespace {

using core::Vec3;

/// The checks of the constructor on the starts.
void checkStarts(const core::Formation& formation, const std::vector<Vec3>& start) {
  if (static_cast<int>(start.size()) != formation.num_agents) {
    std::ostringstream os;
    os << "team.start_ned_m has " << start.size() << " entries, expected formation.num_agents = " << formation.num_agents;
    throw core::ParamError(os.str());
  }
  for (std::size_t i = 0; i < start.size(); ++i)
    core::requireAllInRange("team.start_ned_m[" + std::to_string(i) + "]", start[i], -1e6, 1e6);
}

}  // namespace

void checkFormation(const core::VpParams& vp, const core::Formation& formation) {
  formation.validate();
  vp.validate();
  const core::InterVpParams& iv = vp.inter_vp;
  for (std::size_t k = 0; k < formation.edges.size(); ++k) {
    const double d = formation.edges[k].desired_m;
    if (!(d > iv.collision_distance_m && d < iv.separation_distance_m)) {
      std::ostringstream os;
      os << "formation.edges[" << k << "].desired_m = " << d << " is out of range (" << iv.collision_distance_m << ", "
         << iv.separation_distance_m << ") = (inter_vp.collision_distance_m, inter_vp.separation_distance_m)";
      throw core::ParamError(os.str());
    }
  }
  // The proximity term must be idle in the undeformed shape: no two nominal positions within its
  // range (without nominal positions, no edge shorter than the range).
  if (!vp.proximity.enabled) return;
  const double R = vp.proximity.range_m;
  auto refuse = [&](int i, int j, double d) {
    std::ostringstream os;
    os << "vp.proximity_range_m = " << R << " reaches into the formation: agents " << core::UavId::ofIndex(i) << " and " << core::UavId::ofIndex(j)
       << " are " << d << " m apart in its undeformed shape (the range must stay below every pairwise distance)";
    throw core::ParamError(os.str());
  };
  const std::vector<Vec3>& nominal = formation.nominal_positions_ned_m;
  core::SpatialHash hash;
  if (nominal.empty()) {
    for (const core::Edge& e : formation.edges)
      if (e.desired_m < R) refuse(e.i, e.j, e.desired_m);
  } else if (hash.build(nominal, R)) {
    for (std::size_t i = 0; i < nominal.size(); ++i) {
      hash.forEachNear(i, [&](std::size_t j) {
        const double d = (nominal[i] - nominal[j]).norm();
        if (j > i && d < R) refuse(static_cast<int>(i), static_cast<int>(j), d);
      });
    }
  }
}

Team::Team(const UavStackParams& params, const core::Formation& formation, const std::vector<Vec3>& start_ned_m)
    : formation_((checkFormation(params.vp.vp, formation), checkStarts(formation, start_ned_m), formation)) {
  const int n = formation_.num_agents;
  const auto lists = formation_.neighbourLists();
  uavs_.reserve(static_cast<std::size_t>(n));
  nbr_.resize(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    std::vector<core::NeighbourSpec> specs;
    std::vector<Vec3> nbr_start;
    for (const core::NeighbourRef& r : lists[static_cast<std::size_t>(i)]) {
      specs.push_back({r.j, r.desired_m});
      nbr_start.push_back(start_ned_m[static_cast<std::size_t>(r.j)]);
      nbr_[static_cast<std::size_t>(i)].push_back(r.j);
    }
    uavs_.emplace_back(params, i, start_ned_m[static_cast<std::size_t>(i)], specs, nbr_start);
  }
  pos_ = start_ned_m;
  out_.resize(static_cast<std::size_t>(n));
  t_same_.assign(static_cast<std::size_t>(n), 0.0);
  const core::VpParams& vp = params.vp.vp;
  reach_m_ = vp.peerReach_m();
  cell_m_ = 2.0 * reach_m_;
  peers_.reserve(static_cast<std::size_t>(n));  // the most a VP can have: never reallocates
  anchor_.assign(static_cast<std::size_t>(n), Vec3::Zero());
  budget_m_.assign(static_cast<std::size_t>(n), 0.0);
}

bool Team::inG(int i, int j) const {
  const std::vector<int>& n = nbr_[static_cast<std::size_t>(i)];
  return std::find(n.begin(), n.end(), j) != n.end();
}

void Team::gatherPeers(std::size_t i) {
  peers_.clear();
  const double reach2 = reach_m_ * reach_m_;
  const double range = uavs_[i].vp.vp().proximityPotential().range_m();
  const double range2 = range * range;
  const Vec3& pi = pos_[i];
  double nearest2 = cell_m_ * cell_m_;  // a pair farther than a cell may go unseen: no more is known
  bool active = false;
  hash_.forEachNear(i, [&](std::size_t j) {
    if (j == i) return;
    const double d2 = (pos_[j] - pi).squaredNorm();
    nearest2 = std::min(nearest2, d2);
    if (!(d2 < reach2)) return;
    peers_.push_back(core::VpPeer{static_cast<int>(j), pos_[j]});
    if (d2 < range2) {
      active = true;
      if (j > i) ++last_pairs_;
    }
  });
  if (active) ++active_steps_;
  // Both VPs of a pair may move toward each other: each keeps half of the clearance beyond reach.
  anchor_[i] = pi;
  budget_m_[i] = 0.5 * std::max(0.0, std::sqrt(nearest2) - reach_m_);
}

bool Team::spreadOut() const {
  if (!anchored_) return false;
  for (std::size_t i = 0; i < pos_.size(); ++i)
    // Strictly within the budget: a VP left no budget (a pair within reach) always searches,
    // even when it has not moved.
    if (!((pos_[i] - anchor_[i]).squaredNorm() < budget_m_[i] * budget_m_[i])) return false;
  return true;
}

void Team::stepVps(const double* t_s, const std::vector<core::Obstacle>& obstacles) {
  const std::size_t n = uavs_.size();
  // The snapshot p(k) of every VP first: all then integrate from it.
  for (std::size_t i = 0; i < n; ++i) pos_[i] = uavs_[i].vp.vp().state().p_ned_m;
  for (std::size_t i = 0; i < n; ++i) {
    const std::vector<int>& nb = nbr_[i];
    for (std::size_t k = 0; k < nb.size(); ++k) uavs_[i].vp.observeNeighbour(k, pos_[static_cast<std::size_t>(nb[k])]);
  }
  last_pairs_ = 0;
  const bool proximity = n > 1 && uavs_[0].vp.vp().proximityPotential().enabled();
  const bool spread = proximity && spreadOut();
  const bool search = proximity && !spread && hash_.build(pos_, cell_m_);
  if (search) ++searches_;
  if (!spread) anchored_ = search;  // the anchors of this search, or none
  for (std::size_t i = 0; i < n; ++i) {
    if (search) {
      gatherPeers(i);
      out_[i] = uavs_[i].stepVp(t_s[i], obstacles, peers_.data(), peers_.size());
    } else {
      out_[i] = uavs_[i].stepVp(t_s[i], obstacles);
    }
  }
}

void Team::stepVps(double t_s, const std::vector<core::Obstacle>& obstacles) {
  std::fill(t_same_.begin(), t_same_.end(), t_s);
  stepVps(t_same_.data(), obstacles);
}

double Team::proximityPotential() const {
  double v = 0.0;
  const std::size_t n = uavs_.size();
  if (n < 2) return v;
  const core::ProximityPotential& pot = uavs_[0].vp.vp().proximityPotential();
  if (!pot.enabled()) return v;
  // Every pair within R once (i < j); all pairs, so that this stays an independent check of the
  // hash's search.
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3& pi = vpPosition(static_cast<int>(i));
    for (std::size_t j = i + 1; j < n; ++j) v += pot.valueOfDistance((pi - vpPosition(static_cast<int>(j))).norm());
  }
  return v;
}

double Team::totalPotential(const std::vector<core::Obstacle>& obstacles) const {
  double v = 0.0;
  // 1/2 sum_i sum_{j in N_i} phi^c_ij = the sum over each undirected edge once.
  for (std::size_t i = 0; i < uavs_.size(); ++i) {
    const core::VirtualPoint& vp = uavs_[i].vp.vp();
    const Vec3& pi = vp.state().p_ned_m;
    for (std::size_t k = 0; k < vp.neighbours().size(); ++k) {
      const int j = vp.neighbours()[k].id;
      if (j <= static_cast<int>(i)) continue;
      v += vp.edgePotential(k).value((pi - vpPosition(j)).squaredNorm());
    }
    for (const core::Obstacle& o : obstacles) v += vp.obstaclePotential().value(o.distance_m(pi));
  }
  return v + proximityPotential();
}

}  // namespace stack
}  // namespace swarm_teleop
