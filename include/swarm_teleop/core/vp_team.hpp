// All N VPs of a Formation stepped synchronously (eq. 10 for every i), for tests and the
// deterministic scenario runner. Each VP sees only its neighbours on G, at their positions of
// the previous step (as over a network: every UAV publishes p_i(k), then all integrate), and
// the obstacles within the influence distance. step() is allocation-free and costs
// O(|E| + N * n_obstacles) (times the sub-steps taken near barriers).
//
// Also the total potential of Proposition 1:
//   V = 1/2 sum_i sum_{j in N_i} phi^c_ij + sum_i sum_{r in O_i} phi^o_ir
//     = sum_{(i,j) in E} phi^c_ij + sum_i sum_r phi^o_ir.
#pragma once

#include "swarm_teleop/core/formation.hpp"
#include "swarm_teleop/core/vp_integrator.hpp"

#include <vector>

namespace swarm_teleop {
namespace core {

class VpTeam {
 public:
  /// `formation` is validated; every edge's desired distance must lie in
  /// (d_col, d_sep) of params.inter_vp (ParamError "formation.edges[k].desired_m ...").
  /// `initial_positions_ned_m`: one finite position per agent (ParamError
  /// "vp_team.initial_positions_ned_m" otherwise).
  VpTeam(const VpParams& params, const Formation& formation,
         const std::vector<Vec3>& initial_positions_ned_m);

  /// One synchronous step of all VPs. `ut_ned_mps[i]` = u^t_i [m/s] (zero for VPs outside
  /// the control set), size() entries. Allocation-free.
  void step(double dt_s, const Vec3* ut_ned_mps, const Obstacle* obstacles,
            std::size_t n_obstacles);
  void step(double dt_s, const std::vector<Vec3>& ut_ned_mps,
            const std::vector<Obstacle>& obstacles);
  /// Same u^t for the VPs with in_control_set[i] != 0 (the control set N_t), zero elsewhere.
  void stepControlSet(double dt_s, const Vec3& ut_ned_mps,
                      const std::vector<unsigned char>& in_control_set,
                      const std::vector<Obstacle>& obstacles);

  /// V(t) of Proposition 1 at the current positions [m^2/s].
  double totalPotential(const Obstacle* obstacles, std::size_t n_obstacles) const;
  double totalPotential(const std::vector<Obstacle>& obstacles) const {
    return totalPotential(obstacles.data(), obstacles.size());
  }

  int size() const { return static_cast<int>(vps_.size()); }
  const VirtualPoint& vp(int i) const { return vps_[static_cast<std::size_t>(i)]; }
  const VpState& state(int i) const { return vps_[static_cast<std::size_t>(i)].state(); }
  const Vec3& position(int i) const { return state(i).p_ned_m; }
  const Formation& formation() const { return formation_; }
  /// Resets every VP to the given positions (size() finite entries).
  void reset(const std::vector<Vec3>& positions_ned_m);

 private:
  Formation formation_;
  std::vector<VirtualPoint> vps_;
  std::vector<std::size_t> offset_;   // CSR: neighbours of i at [offset_[i], offset_[i+1])
  std::vector<int> nbr_index_;        // CSR neighbour agent indices
  std::vector<Vec3> nbr_pos_;         // CSR gathered neighbour positions (previous step)
  std::vector<Vec3> prev_pos_;        // p(k) of all agents
  std::vector<Vec3> ut_buf_;          // for stepControlSet
};

}  // namespace core
}  // namespace swarm_teleop
