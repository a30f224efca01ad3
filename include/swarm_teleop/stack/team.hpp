// The team side of the architecture, composed once: N per-UAV stacks (uav_stack.hpp), the
// exchange of the VPs' positions that eq. (11) needs over the graph G, and the proximity term
// (10') between every pair of VPs within range (core/proximity_potential.hpp), whose pairs a
// spatial hash finds in time linear in N (core/spatial_hash.hpp). The scenario runner and
// core_demo fly it; the nodes run one UAV's layers each and exchange the same positions over ROS
// (docs/architecture.md, "The team exchange").
//
// The exchange: every VP step reads one snapshot of the team's VPs, the positions of the
// previous step, as over a network where every UAV publishes p_i(k) and all then integrate. So
// a pair's two VPs see each other at the same instant, and their forces, of (11) and of (10'),
// cancel exactly: Proposition 1's sum identity and Theorem 1's (19)-(22) hold (docs/equations.md).
// The peers handed to VP i are the VPs within R + v_max dt of it in the snapshot (v_max the
// VP speed cap): every VP that can come within range R during the step.
//
// The search is skipped while the team is provably spread out (free flight, the common case): a
// search also gives every VP its clearance, the distance to its nearest other VP beyond that
// reach, and until some VP has moved more than half its clearance from where it was then, no two
// VPs can be within reach, so no VP has a peer. What the VPs receive is the same either way (a
// peer between R and the reach adds nothing), so the outputs are bit for bit those of a search
// at every step.
//
// Indices are 0-based agent indices (the UAV core::UavId::ofIndex(i)). Frames and units: NED world, SI;
// times in seconds on each UAV's clock.
#pragma once

#include <cstdint>
#include <vector>

#include "swarm_teleop/core/formation.hpp"
#include "swarm_teleop/core/obstacles.hpp"
#include "swarm_teleop/core/spatial_hash.hpp"
#include "swarm_teleop/stack/uav_stack.hpp"

namespace swarm_teleop {
namespace stack {

/// The team's requirements on its formation, checked by Team and by the configuration loader:
/// the formation itself (Formation::validate), the VP parameters, every edge's desired distance
/// inside (d_col, d_sep) ("formation.edges[k].desired_m"), and a proximity range below every
/// pairwise distance of the undeformed shape, its nominal positions or, without them, its edges
/// ("vp.proximity_range_m": the term must be idle there). Throws core::ParamError.
void checkFormation(const core::VpParams& vp, const core::Formation& formation);

class Team {
 public:
  /// One stack per agent of `formation`, UAV i starting (with its VP) at start_ned_m[i] (the
  /// starts may be anywhere, deformed or not). Throws core::ParamError: checkFormation, or the
  /// number or finiteness of the starts ("team.start_ned_m").
  Team(const UavStackParams& params, const core::Formation& formation, const std::vector<core::Vec3>& start_ned_m);

  int size() const { return static_cast<int>(uavs_.size()); }
  UavStack& uav(int i) { return uavs_[static_cast<std::size_t>(i)]; }
  const UavStack& uav(int i) const { return uavs_[static_cast<std::size_t>(i)]; }
  const core::Formation& formation() const { return formation_; }
  /// The neighbours of agent i on G (0-based, in Formation::neighbourLists() order).
  const std::vector<int>& neighbours(int i) const { return nbr_[static_cast<std::size_t>(i)]; }
  /// Whether (i, j) is an edge of G.
  bool inG(int i, int j) const;

  /// One VP step of every UAV from the same snapshot (above); t_s[i] is UAV i's clock (size()
  /// entries). Allocation-free once the scratch has grown to the largest neighbourhood.
  void stepVps(const double* t_s, const std::vector<core::Obstacle>& obstacles);
  /// The same for every UAV at time t_s.
  void stepVps(double t_s, const std::vector<core::Obstacle>& obstacles);
  /// The output of UAV i's last VP step.
  const VpLayerOutput& vpOutput(int i) const { return out_[static_cast<std::size_t>(i)]; }
  /// The VP position of agent i [m].
  const core::Vec3& vpPosition(int i) const { return uav(i).vp.vp().state().p_ned_m; }

  /// V(t) of Proposition 1 at the current VP positions [m^2/s], with the proximity term:
  ///   V = sum_{(i,j) in E} phi^c_ij + sum_{pairs i<j within R} phi^p_ij + sum_i sum_r phi^o_ir.
  double totalPotential(const std::vector<core::Obstacle>& obstacles) const;
  /// Its proximity part alone [m^2/s] (0 when the term is off or idle).
  double proximityPotential() const;

  /// Pairs within the proximity range R at the last step's snapshot (a figure: 0 in free flight).
  std::uint64_t lastProximityPairs() const { return last_pairs_; }
  /// Steps of any VP with at least one peer within range, over the run.
  std::uint64_t proximityActiveSteps() const { return active_steps_; }
  /// Team steps that searched for peers (the others were provably spread out).
  std::uint64_t proximitySearches() const { return searches_; }

 private:
  void gatherPeers(std::size_t i);
  bool spreadOut() const;

  core::Formation formation_;
  std::vector<UavStack> uavs_;
  std::vector<std::vector<int>> nbr_;  // N_i on G, 0-based
  std::vector<core::Vec3> pos_;        // the snapshot p(k)
  std::vector<core::VpPeer> peers_;    // scratch: the peers of one VP
  std::vector<VpLayerOutput> out_;
  core::SpatialHash hash_;
  std::vector<double> t_same_;         // stepVps(t) with one time for all
  double reach_m_ = 0.0;               // R + v_max dt: the peers' search radius
  double cell_m_ = 0.0;                // the hash's cell: 2 x reach (a clearance up to one reach)
  std::vector<core::Vec3> anchor_;     // the positions at the last search
  std::vector<double> budget_m_;       // how far each VP may move from it before the next search
  bool anchored_ = false;
  std::uint64_t last_pairs_ = 0, active_steps_ = 0, searches_ = 0;
};

}  // namespace stack
}  // namespace swarm_teleop
