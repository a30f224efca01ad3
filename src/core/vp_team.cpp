#include "swarm_teleop/core/vp_team.hpp"

#include <sstream>

namespace swarm_teleop {
namespace core {

VpTeam::VpTeam(const VpParams& params, const Formation& formation,
               const std::vector<Vec3>& initial_positions_ned_m)
    : formation_(formation) {
  params.validate();
  formation_.validate();
  const double a = params.inter_vp.collision_distance_m;
  const double b = params.inter_vp.separation_distance_m;
  for (std::size_t k = 0; k < formation_.edges.size(); ++k) {
    const double d = formation_.edges[k].desired_m;
    if (!(d > a && d < b)) {
      std::ostringstream os;
      os << "formation.edges[" << k << "].desired_m = " << d << " is out of range (" << a
         << ", " << b << ") = (inter_vp.collision_distance_m, inter_vp.separation_distance_m)";
      throw ParamError(os.str());
    }
  }
  const int n = formation_.num_agents;
  if (static_cast<int>(initial_positions_ned_m.size()) != n) {
    std::ostringstream os;
    os << "vp_team.initial_positions_ned_m has " << initial_positions_ned_m.size()
       << " entries, expected formation.num_agents = " << n;
    throw ParamError(os.str());
  }
  const auto lists = formation_.neighbourLists();
  vps_.reserve(static_cast<std::size_t>(n));
  offset_.assign(static_cast<std::size_t>(n) + 1, 0);
  for (int i = 0; i < n; ++i) {
    const auto& li = lists[static_cast<std::size_t>(i)];
    std::vector<NeighbourSpec> specs;
    specs.reserve(li.size());
    for (const NeighbourRef& r : li) {
      specs.push_back({r.j, r.desired_m});
      nbr_index_.push_back(r.j);
    }
    offset_[static_cast<std::size_t>(i) + 1] = nbr_index_.size();
    requireAllInRange("vp_team.initial_positions_ned_m[" + std::to_string(i) + "]",
                      initial_positions_ned_m[static_cast<std::size_t>(i)], -1e6, 1e6);
    vps_.emplace_back(params, i, initial_positions_ned_m[static_cast<std::size_t>(i)],
                      std::move(specs));
  }
  nbr_pos_.assign(nbr_index_.size(), Vec3::Zero());
  prev_pos_.assign(static_cast<std::size_t>(n), Vec3::Zero());
  ut_buf_.assign(static_cast<std::size_t>(n), Vec3::Zero());
}

void VpTeam::reset(const std::vector<Vec3>& positions) {
  if (positions.size() != vps_.size()) {
    throw ParamError("vp_team.reset: positions has " + std::to_string(positions.size()) +
                     " entries, expected " + std::to_string(vps_.size()));
  }
  for (std::size_t i = 0; i < vps_.size(); ++i) vps_[i].reset(positions[i]);
}

void VpTeam::step(double dt, const Vec3* ut, const Obstacle* obstacles,
                  std::size_t n_obstacles) {
  const std::size_t n = vps_.size();
  // Sample p(k) of everyone first: all VPs then integrate from the same snapshot.
  for (std::size_t i = 0; i < n; ++i) prev_pos_[i] = vps_[i].state().p_ned_m;
  for (std::size_t c = 0; c < nbr_index_.size(); ++c) {
    nbr_pos_[c] = prev_pos_[static_cast<std::size_t>(nbr_index_[c])];
  }
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t o = offset_[i];
    vps_[i].step(dt, ut[i], nbr_pos_.data() + o, offset_[i + 1] - o, obstacles, n_obstacles);
  }
}

void VpTeam::step(double dt, const std::vector<Vec3>& ut,
                  const std::vector<Obstacle>& obstacles) {
  if (ut.size() != vps_.size()) {
    // Malformed command vector: hold all (counted by every VP as an out-of-range dt step).
    for (auto& vp : vps_) vp.step(-1.0, Vec3::Zero(), nullptr, 0, nullptr, 0);
    return;
  }
  step(dt, ut.data(), obstacles.data(), obstacles.size());
}

void VpTeam::stepControlSet(double dt, const Vec3& ut,
                            const std::vector<unsigned char>& in_control_set,
                            const std::vector<Obstacle>& obstacles) {
  for (std::size_t i = 0; i < vps_.size(); ++i) {
    ut_buf_[i] = (i < in_control_set.size() && in_control_set[i]) ? ut : Vec3(Vec3::Zero());
  }
  step(dt, ut_buf_.data(), obstacles.data(), obstacles.size());
}

double VpTeam::totalPotential(const Obstacle* obstacles, std::size_t n_obstacles) const {
  double v = 0.0;
  // 1/2 sum_i sum_{j in N_i} phi^c_ij = sum over each undirected edge once.
  for (std::size_t i = 0; i < vps_.size(); ++i) {
    const VirtualPoint& vp = vps_[i];
    const Vec3& pi = vp.state().p_ned_m;
    for (std::size_t k = 0; k < vp.neighbours().size(); ++k) {
      const int j = vp.neighbours()[k].id;
      if (j <= static_cast<int>(i)) continue;
      v += vp.edgePotential(k).value((pi - vps_[static_cast<std::size_t>(j)].state().p_ned_m)
                                         .squaredNorm());
    }
    for (std::size_t r = 0; r < n_obstacles; ++r) {
      v += vp.obstaclePotential().value(obstacles[r].distance_m(pi));
    }
  }
  return v;
}

}  // namespace core
}  // namespace swarm_teleop
