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
      separated_(formation.edges.size(), 0) {
  const std::uint64_t n = static_cast<std::uint64_t>(std::max(0, formation.num_agents));
  for (const auto& e : formation_.edges) {
    const std::uint64_t a = static_cast<std::uint64_t>(std::min(e.i, e.j)), b = static_cast<std::uint64_t>(std::max(e.i, e.j));
    edge_keys_.push_back(a * n + b);
  }
  std::sort(edge_keys_.begin(), edge_keys_.end());
  edge_keys_.erase(std::unique(edge_keys_.begin(), edge_keys_.end()), edge_keys_.end());
  complete_g_ = edge_keys_.size() == n * (n - (n > 0 ? 1 : 0)) / 2;
  nbr_.resize(static_cast<std::size_t>(n));
  for (const auto& e : formation_.edges) {
    nbr_[static_cast<std::size_t>(e.i)].push_back(e.j);
    nbr_[static_cast<std::size_t>(e.j)].push_back(e.i);
  }
}

bool FlightFigures::inG(std::size_t i, std::size_t j) const {
  const std::vector<int>& ni = nbr_[i];
  return std::find(ni.begin(), ni.end(), static_cast<int>(j)) != ni.end();
}

void FlightFigures::trackNonGPairs(const std::vector<core::Vec3>& x) {
  if (complete_g_ || x.size() < 2) return;
  // Skipped while provably spread out: no UAV has moved half its clearance (to its nearest non-G
  // UAV beyond the tracking radius, at the last check) since then, so no non-G pair can be within
  // the radius and nothing would be recorded.
  if (track_anchored_ && track_anchor_.size() == x.size()) {
    bool spread = true;
    for (std::size_t i = 0; i < x.size() && spread; ++i)
      spread = (x[i] - track_anchor_[i]).squaredNorm() <= track_budget_m_[i] * track_budget_m_[i];
    if (spread) return;
  }
  const double cell = 2.0 * kNonGTrack_m;  // a clearance up to one radius is known
  track_anchored_ = hash_.build(x, cell);
  if (!track_anchored_) return;
  track_anchor_ = x;
  track_budget_m_.assign(x.size(), 0.0);
  const std::uint64_t n = static_cast<std::uint64_t>(x.size());
  const double track2 = kNonGTrack_m * kNonGTrack_m;
  for (std::size_t i = 0; i < x.size(); ++i) {
    double nearest2 = cell * cell;
    hash_.forEachNear(i, [&](std::size_t j) {
      if (j == i || inG(i, j)) return;
      const double d2 = (x[i] - x[j]).squaredNorm();
      nearest2 = std::min(nearest2, d2);
      if (j < i || !(d2 < track2)) return;
      const std::uint64_t key = i * n + j;
      const auto it = std::lower_bound(approach_keys_.begin(), approach_keys_.end(), key);
      const std::size_t k = static_cast<std::size_t>(it - approach_keys_.begin());
      const double d = std::sqrt(d2);
      if (it == approach_keys_.end() || *it != key) {
        approach_keys_.insert(it, key);
        approaches_.insert(approaches_.begin() + static_cast<std::ptrdiff_t>(k),
                           PairApproach{static_cast<int>(i), static_cast<int>(j), d, t_s_});
      } else if (d < approaches_[k].m) {
        approaches_[k].m = d;
        approaches_[k].t_s = t_s_;
      }
    });
    track_budget_m_[i] = 0.5 * std::max(0.0, std::sqrt(nearest2) - kNonGTrack_m);
  }
}

std::vector<FlightFigures::PairApproach> FlightFigures::nonGApproaches() const {
  std::vector<PairApproach> v = approaches_;
  std::stable_sort(v.begin(), v.end(), [](const PairApproach& a, const PairApproach& b) { return a.m < b.m; });
  return v;
}

double FlightFigures::minNonGDistance_m() const {
  if (complete_g_ || formation_.num_agents < 2) return std::numeric_limits<double>::quiet_NaN();
  double m = std::numeric_limits<double>::infinity();
  for (const PairApproach& a : approaches_) m = std::min(m, a.m);
  return m;
}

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
  lowerMinInterdistance(x);
  trackNonGPairs(x);
  for (const auto& xi : x) {
    for (const auto& o : obstacles_) min_clearance_m_ = std::min(min_clearance_m_, o.distance_m(xi));
    min_altitude_m_ = std::min(min_altitude_m_, -xi.z());
  }
}

void FlightFigures::lowerMinInterdistance(const std::vector<core::Vec3>& x) {
  const std::size_t n = x.size();
  // Each pair as the all-pairs loop below computes it (lower index first), so that both paths
  // give the same bits.
  const auto pairSq = [&](std::size_t i, std::size_t j) {
    return i < j ? (x[i] - x[j]).squaredNorm() : (x[j] - x[i]).squaredNorm();
  };
  // The sweep's reach: the smallest distance so far, widened by a hair so that the rounding of
  // the square root can never hide a pair that would lower it.
  const double reach_m = std::sqrt(min_sq_) * (1.0 + 1e-9);
  bool finite = std::isfinite(reach_m) && n >= kSweepFromUavs && n <= 0xFFFFFFFFu;
  for (std::size_t i = 0; i < n && finite; ++i) finite = core::allFinite(x[i]);
  if (finite) {
    by_north_.resize(n);
    for (std::size_t i = 0; i < n; ++i) by_north_[i] = {x[i].x(), static_cast<std::uint32_t>(i)};
    std::sort(by_north_.begin(), by_north_.end());
    for (std::size_t a = 0; a < n; ++a) {
      for (std::size_t b = a + 1; b < n && by_north_[b].first - by_north_[a].first < reach_m; ++b) {
        min_sq_ = std::min(min_sq_, pairSq(by_north_[a].second, by_north_[b].second));
      }
    }
    return;
  }
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 1; j < n; ++j) min_sq_ = std::min(min_sq_, (x[i] - x[j]).squaredNorm());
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
