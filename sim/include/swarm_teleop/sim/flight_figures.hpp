// The ground-truth outcome figures of a flight (the summary.json fields of the scenario runner
// and sim_node's --truth-out), computed from the true UAV positions sampled by the caller
// (100 Hz in both): minimum inter-UAV distance over all pairs, maximum distance over the edges
// of G, separation episodes (an edge longer than d_s), minimum distance of a UAV centre to an
// obstacle surface, minimum altitude, and at the end the UAVs past a line and the formation's
// edge error. NED, SI.
//
// The minimum inter-UAV distance is exact at every sample without visiting every pair: only a
// pair closer than the smallest distance d seen so far can lower it, and such a pair is less
// than d apart in North, so a sweep over the UAVs sorted by North that looks only d ahead finds
// every one of them (O(N log N + N k) per sample, k the UAVs within d in North, instead of
// O(N^2); teams below kSweepFromUavs visit every pair).
//
// The pairs that are not edges of G, which eq. (11) does not keep apart (the proximity term (10')
// does): each one's closest approach is tracked from the first sample it is within kNonGTrack_m
// on (a spatial hash of the sample, cost linear in N, skipped while every UAV stays within half
// its clearance to its nearest non-G UAV of the last check); the farther ones are reported only
// as farther than that.
#pragma once

#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

#include "swarm_teleop/core/formation.hpp"
#include "swarm_teleop/core/obstacles.hpp"
#include "swarm_teleop/core/spatial_hash.hpp"

namespace swarm_teleop {
namespace sim {

class FlightFigures {
 public:
  /// separation_distance_m: d_s of eq. (11); pass_line_north_m: NaN = not reported.
  FlightFigures(const core::Formation& formation, const std::vector<core::Obstacle>& obstacles,
                double separation_distance_m, double pass_line_north_m);

  /// One sample of the true positions (formation order, NED).
  void observe(const std::vector<core::Vec3>& x_ned_m);
  /// The final positions: UAVs past the line and the formation's edge error.
  void finish(const std::vector<core::Vec3>& x_ned_m);

  double minInterdistance_m() const;       ///< NaN with fewer than 2 UAVs
  double maxEdgeDistance_m() const { return max_edge_m_; }
  std::uint64_t separations() const { return separations_; }
  double minObstacleClearance_m() const;   ///< NaN without obstacles
  double minAltitude_m() const { return min_altitude_m_; }
  int uavsPastLine() const { return past_line_; }   ///< -1 when no line was given
  double finalMaxEdgeError_m() const { return final_edge_error_m_; }
  std::uint64_t samples() const { return samples_; }

  /// A pair that is not an edge of G, at its closest approach.
  struct PairApproach {
    int i = 0, j = 0;     ///< 0-based, i < j
    double m = 0.0;       ///< the closest distance of the UAVs' centres [m]
    double t_s = 0.0;     ///< when (the sample's time) [s]
  };
  /// Every non-G pair that came within kNonGTrack_m, at its closest approach, closest first.
  std::vector<PairApproach> nonGApproaches() const;
  /// The smallest distance of a non-G pair [m]: +inf when none came within kNonGTrack_m, NaN
  /// when G is complete (every pair an edge).
  double minNonGDistance_m() const;

  /// Sample time for the approaches [s] (observe() does not know it).
  void setTime(double t_s) { t_s_ = t_s; }

  static constexpr std::size_t kSweepFromUavs = 32;
  static constexpr double kNonGTrack_m = 2.0;

 private:
  void lowerMinInterdistance(const std::vector<core::Vec3>& x_ned_m);
  void trackNonGPairs(const std::vector<core::Vec3>& x_ned_m);
  bool inG(std::size_t i, std::size_t j) const;

  core::Formation formation_;
  std::vector<core::Obstacle> obstacles_;
  double d_sep_m_, pass_line_m_;
  std::vector<unsigned char> separated_;
  double min_sq_ = std::numeric_limits<double>::infinity();
  double max_edge_m_ = 0.0;
  double min_clearance_m_ = std::numeric_limits<double>::infinity();
  double min_altitude_m_ = std::numeric_limits<double>::infinity();
  std::uint64_t separations_ = 0, samples_ = 0;
  int past_line_ = -1;
  double final_edge_error_m_ = 0.0;
  std::vector<std::pair<double, std::uint32_t>> by_north_;  // (North [m], UAV index), sorted
  std::vector<std::uint64_t> edge_keys_;                    // i * N + j (i < j) of G, sorted
  std::vector<std::vector<int>> nbr_;                       // N_i on G (a few each)
  bool complete_g_ = false;                                 // every pair is an edge
  core::SpatialHash hash_;
  std::vector<PairApproach> approaches_;                    // by key, see key_of_
  std::vector<std::uint64_t> approach_keys_;                // sorted, parallel to approaches_
  std::vector<core::Vec3> track_anchor_;                    // the positions at the last full check
  std::vector<double> track_budget_m_;                      // how far each may move before the next
  bool track_anchored_ = false;
  double t_s_ = 0.0;
};

}  // namespace sim
}  // namespace swarm_teleop
