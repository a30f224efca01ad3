// The control set N_t and the sensing set N_s of Section II-D (eqs. (14), (15)) as runtime
// data over N agents.
//
// Ids (core::UavId, 1..N like the paper's agents) in this public API. The sets are any
// subsets of {1..N} and may be changed at any time (e.g. by the operator through
// dynamic_reconfigure); a change is validated first and applied atomically (strong
// guarantee: on ParamError the previous sets are kept).
//
// - N_t (control set, eq. (14)): the VPs that receive u^t_i = lambda H[q(k)]. An EMPTY N_t is
//   allowed: nobody is teledriven (all u^t_i = 0), the swarm keeps its formation/obstacle
//   behaviour only (Proposition 1 holds for any bounded u^t, including zero). Note that the
//   steady-state formulas (19)-(22) divide by N_t and are then undefined.
// - N_s (sensing set, eq. (15)): the UAVs whose y_i are averaged into y. N_s must be
//   NON-EMPTY because y = 1/(lambda N_s) sum_{i in N_s} y_i divides by N_s.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "swarm_teleop/core/common.hpp"
#include "swarm_teleop/core/uav_id.hpp"

namespace swarm_teleop {
namespace core {

class AgentSets {
 public:
  /// num_agents N in [1, 100000]. Initially N_t = N_s = {1..N} (all agents).
  explicit AgentSets(int num_agents);

  /// Replaces N_t. ids: 1-based, each in [1, N], no duplicates, any order, may be empty.
  /// Throws ParamError naming "sets.control" on violation (sets unchanged).
  void setControlSet(const std::vector<int>& ids);
  /// Replaces N_s. ids: 1-based, each in [1, N], no duplicates, NON-empty.
  /// Throws ParamError naming "sets.sensing" on violation (sets unchanged).
  void setSensingSet(const std::vector<int>& ids);

  /// Membership tests; an id outside [1, N] is simply not a member (false).
  bool inControl(UavId id) const;
  bool inSensing(UavId id) const;

  int numAgents() const { return n_; }
  /// N_t = |N_t| (may be 0).
  int numControl() const { return static_cast<int>(control_ids_.size()); }
  /// N_s = |N_s| (>= 1).
  int numSensing() const { return static_cast<int>(sensing_ids_.size()); }
  /// Members, sorted ascending, 1-based.
  const std::vector<int>& control() const { return control_ids_; }
  const std::vector<int>& sensing() const { return sensing_ids_; }

  /// Validates ids against N without changing anything; throws ParamError naming `key`.
  static void validateIds(const std::string& key, const std::vector<int>& ids, int num_agents,
                          bool allow_empty);

 private:
  int n_;
  std::vector<int> control_ids_;
  std::vector<int> sensing_ids_;
  std::vector<std::uint8_t> in_control_;  // by UavId::index()
  std::vector<std::uint8_t> in_sensing_;
};

}  // namespace core
}  // namespace swarm_teleop
