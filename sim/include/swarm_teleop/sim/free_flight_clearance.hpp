// When is a team provably clear? The test behind BulletWorld's free-flight shortcut.
//
// Each UAV is bounded by a sphere (centre = its centre of mass, radius from its collision
// shape). The team is *clear* when every UAV's sphere is farther than `margin_m` from every other
// UAV's sphere and from every static obstacle (core::Obstacle's signed distance, the same
// geometry Bullet collides with). While the team is clear no contact point can exist, so a
// physics step needs no collision detection and no solver.
//
// Cost: a full check hashes the UAVs into cubic cells of edge `cell_m` (sorted keys, 27
// neighbour cells per UAV: O(N log N)) and queries every obstacle per UAV (O(N M)). It also
// gives each UAV i a *budget* b_i = (clearance_i - margin) / 2 [m], where clearance_i is its
// smallest sphere-to-body gap (capped at cell_m - 2 r_max: a UAV outside the neighbour cells is
// at least cell_m away). As long as every UAV is within b_i of where it was at the check (its
// anchor), every pair still has a gap >= margin: two UAVs close in by at most b_i + b_j, an
// obstacle by at most b_i. So a step costs one squared distance per UAV, and the full check
// runs again only when some UAV has used its budget (at 2 m/s with the default 2 m cells,
// about every 300 steps of 1 ms).
//
// Frame: any one frame for positions and obstacles (the simulator's NED). Units: metres.
// Deterministic: the answer depends only on the positions given, in their order.
#pragma once

#include "swarm_teleop/core/common.hpp"
#include "swarm_teleop/core/obstacles.hpp"
#include "swarm_teleop/core/spatial_hash.hpp"

#include <cstdint>
#include <vector>

namespace swarm_teleop {
namespace sim {

class FreeFlightClearance {
 public:
  /// margin_m in [0.05, 10]; cell_m >= 0.5 (raised to 4 r_max + 2 margin when smaller).
  /// Throws core::ParamError naming the key otherwise.
  explicit FreeFlightClearance(double margin_m = 0.1, double cell_m = 2.0);

  /// The static obstacles (replaces the list; forces a full check at the next clear()).
  void setObstacles(std::vector<core::Obstacle> obstacles);
  /// Forget the anchors (a UAV was added or removed): the next clear() does a full check.
  void invalidate();

  /// True when the team at `pos_m` (one per UAV) with bounding radii `radius_m` [m] is clear
  /// by the margin. Non-finite or far-out (|x| > 1e6 m) positions, or sizes that differ from
  /// the last full check, are never clear. After a failed full check the next
  /// kRetryAfterFailSteps calls return false without checking (the team is close to something;
  /// checking every step would cost a hash per step for nothing).
  bool clear(const std::vector<core::Vec3>& pos_m, const std::vector<double>& radius_m);

  std::uint64_t fullChecks() const { return full_checks_; }
  /// Budgets of the last successful full check [m] (for tests and diagnostics).
  const std::vector<double>& budgets_m() const { return budget_m_; }

  static constexpr int kRetryAfterFailSteps = 10;

 private:
  bool fullCheck(const std::vector<core::Vec3>& pos_m, const std::vector<double>& radius_m);

  double margin_m_;
  double cell_m_;
  std::vector<core::Obstacle> obstacles_;
  bool anchored_ = false;
  int skip_ = 0;
  std::vector<core::Vec3> anchor_m_;
  std::vector<double> budget_m_;
  core::SpatialHash hash_;
  std::uint64_t full_checks_ = 0;
};

}  // namespace sim
}  // namespace swarm_teleop
