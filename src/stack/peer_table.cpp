#include "swarm_teleop/stack/peer_table.hpp"

#include <algorithm>
#include <limits>
#include <string>

namespace swarm_teleop {
namespace stack {

void PeerTableParams::validate() const { core::requireAbove("team.peer_stale_s", stale_s, 0.0, 60.0); }

PeerTable::PeerTable(const PeerTableParams& params, int own_index, const std::vector<core::Vec3>& start_ned_m)
    : p_((params.validate(), params)), own_(own_index), pos_(start_ned_m) {
  if (own_ < 0 || own_ >= size())
    throw core::ParamError("team.own_index = " + std::to_string(own_) + " is out of range [0, " +
                           std::to_string(size()) + ")");
  for (std::size_t i = 0; i < pos_.size(); ++i)
    core::requireAllInRange("team.start_ned_m[" + std::to_string(i) + "]", pos_[i], -1e6, 1e6);
  rx_s_.assign(pos_.size(), -std::numeric_limits<double>::infinity());
  seq_.assign(pos_.size(), 0);
  heard_.assign(pos_.size(), 0);
  near_.reserve(pos_.size());
}

core::Rejection PeerTable::observe(double t_s, int index, std::uint64_t seq, const core::Vec3& p) {
  core::Rejection r = core::Rejection::kNone;
  if (index < 0 || index >= size() || index == own_) {
    r = core::Rejection::kMalformed;
  } else if (!p.allFinite()) {
    r = core::Rejection::kNonFinite;
  } else if (p.cwiseAbs().maxCoeff() > 1e6) {
    r = core::Rejection::kOutOfRange;
  } else {
    const std::size_t k = static_cast<std::size_t>(index);
    if (heard_[k] && seq <= seq_[k] && seq_[k] - seq <= kReorderWindow) r = core::Rejection::kStale;
  }
  health_.count(r);
  if (r != core::Rejection::kNone) return r;
  const std::size_t k = static_cast<std::size_t>(index);
  pos_[k] = p;
  rx_s_[k] = t_s;
  seq_[k] = seq;
  heard_[k] = 1;
  return r;
}

bool PeerTable::fresh(double t_s, int index) const {
  return t_s - rx_s_[static_cast<std::size_t>(index)] <= p_.stale_s;
}

const std::vector<core::VpPeer>& PeerTable::near(double t_s, const core::Vec3& p, double reach_m) {
  near_.clear();
  const double reach2 = reach_m * reach_m;
  bool stale = false;
  for (int i = 0; i < size(); ++i) {
    if (i == own_) continue;
    const core::Vec3& q = pos_[static_cast<std::size_t>(i)];
    if (!((q - p).squaredNorm() < reach2)) continue;
    near_.push_back(core::VpPeer{i, q});
    stale = stale || !fresh(t_s, i);
  }
  if (stale) ++stale_steps_;
  return near_;
}

int PeerTable::unheard() const {
  int n = 0;
  for (std::size_t i = 0; i < heard_.size(); ++i) n += (static_cast<int>(i) != own_ && !heard_[i]);
  return n;
}

}  // namespace stack
}  // namespace swarm_teleop
