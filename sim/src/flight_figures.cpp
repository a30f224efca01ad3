#include "swarm_teleop/sim/flight_figures.hpp"

#include <algorithm>
#include <cmath>

namespace swarm_teleop {
namespace sim {

FlightFigures::FlightFigures(const core::Formation& formation, const std::vector<core::Obstacle>& obstacles,
                             double separation_distance_m, double pass_line_north_m)
    : formation_(formation),
      obstacles_(obstacles),
      d_sep_m_(separation_distance_m),
      pass_line_m_(pass_line_north_m),
      separated_(formation.edges.size(), 0) {}

void FlightFigures::observe(const std::vector<core::Vec3>& x) {
  ++samples_;
  for (std::size_t e = 0; e < formation_.edges.size(); ++e) {
    const auto& ed = formation_.edges[e];
    const double d = (x[ed.i] - x[ed.j]).norm();
    max_edge_m_ = std::max(max_edge_m_, d);
    const bool sep = d > d_sep_m_;
    if (sep && !separated_[e]) ++separations_;  // an episode counts once
    separated_[e] = sep;
  }
  const std::size_t n = x.size();
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 1; j < n; ++j) min_sq_ = std::min(min_sq_, (x[i] - x[j]).squaredNorm());
    for (const auto& o : obstacles_) min_clearance_m_ = std::min(min_clearance_m_, o.distance_m(x[i]));
    min_altitude_m_ = std::min(min_altitude_m_, -x[i].z());
  }
}

void FlightFigures::finish(const std::vector<core::Vec3>& x) {
  if (std::isfinite(pass_line_m_)) {
    past_line_ = 0;
    for (const auto& xi : x) past_line_ += xi.x() > pass_line_m_;
  }
  final_edge_error_m_ = 0.0;
  for (const auto& e : formation_.edges)
    final_edge_error_m_ = std::max(final_edge_error_m_, std::abs((x[e.i] - x[e.j]).norm() - e.desired_m));
}

double FlightFigures::minInterdistance_m() const {
  return formation_.num_agents < 2 ? std::numeric_limits<double>::quiet_NaN() : std::sqrt(min_sq_);
}

double FlightFigures::minObstacleClearance_m() const {
  return obstacles_.empty() ? std::numeric_limits<double>::quiet_NaN() : min_clearance_m_;
}

}  // namespace sim
}  // namespace swarm_teleop
