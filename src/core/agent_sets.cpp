#include "swarm_teleop/core/agent_sets.hpp"

#include <algorithm>
#include <sstream>

namespace swarm_teleop {
namespace core {

namespace {
void assign(const std::vector<int>& ids, std::vector<int>* sorted,
            std::vector<std::uint8_t>* flags) {
  std::vector<int> s = ids;
  std::sort(s.begin(), s.end());
  std::fill(flags->begin(), flags->end(), std::uint8_t{0});
  for (int id : s) (*flags)[UavId(id).index()] = 1;
  *sorted = std::move(s);
}
}  // namespace

AgentSets::AgentSets(int num_agents) : n_(num_agents) {
  if (num_agents < 1 || num_agents > 100000) {
    std::ostringstream os;
    os << "uavs.count = " << num_agents << " is out of range [1, 100000]";
    throw ParamError(os.str());
  }
  in_control_.assign(static_cast<std::size_t>(n_), 1);
  in_sensing_.assign(static_cast<std::size_t>(n_), 1);
  for (int i = 1; i <= n_; ++i) {
    control_ids_.push_back(i);
    sensing_ids_.push_back(i);
  }
}

void AgentSets::validateIds(const std::string& key, const std::vector<int>& ids,
                            int num_agents, bool allow_empty) {
  if (ids.empty() && !allow_empty) {
    throw ParamError(key + " is empty; it must contain at least one id in [1, " +
                     std::to_string(num_agents) + "] (y in eq. (15) divides by N_s)");
  }
  std::vector<std::uint8_t> seen(static_cast<std::size_t>(std::max(num_agents, 0)), 0);
  for (int id : ids) {
    if (!UavId(id).inTeam(num_agents)) {
      std::ostringstream os;
      os << key << " contains id " << id << ", out of range [1, " << num_agents
         << "] (ids are 1-based)";
      throw ParamError(os.str());
    }
    auto& s = seen[UavId(id).index()];
    if (s) {
      std::ostringstream os;
      os << key << " contains id " << id << " twice (duplicates are not allowed)";
      throw ParamError(os.str());
    }
    s = 1;
  }
}

void AgentSets::setControlSet(const std::vector<int>& ids) {
  validateIds("sets.control", ids, n_, /*allow_empty=*/true);
  assign(ids, &control_ids_, &in_control_);
}

void AgentSets::setSensingSet(const std::vector<int>& ids) {
  validateIds("sets.sensing", ids, n_, /*allow_empty=*/false);
  assign(ids, &sensing_ids_, &in_sensing_);
}

bool AgentSets::inControl(UavId id) const { return id.inTeam(n_) && in_control_[id.index()] != 0; }
bool AgentSets::inSensing(UavId id) const { return id.inTeam(n_) && in_sensing_[id.index()] != 0; }

}  // namespace core
}  // namespace swarm_teleop
