// The run's figures accumulated over time (run_summary_accumulator.hpp).
#include "swarm_teleop/sim/run_summary_accumulator.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "swarm_teleop/core/rotation.hpp"

namespace swarm_teleop {
namespace sim {

namespace {

constexpr double kRadToDeg = 180.0 / core::kPi;

}  // namespace

RunSummaryAccumulator::RunSummaryAccumulator(const Scenario& sc, double E0_J)
    : sc_(sc),
      figures_(sc.formation, sc.obstacles, sc.vp.inter_vp.separation_distance_m, sc.report.pass_line_north_m),
      steady_on_(std::isfinite(sc.report.steady_from_s)) {
  S.num_uavs = sc.numUavs();
  S.min_energy_reservoir_J = E0_J;
  steady_.min_E_J = std::numeric_limits<double>::infinity();
}

void RunSummaryAccumulator::filterError(const core::RollPitchEstimate& est, const Eigen::Vector2d& true_rp_rad) {
  const double er = est.roll_rad - true_rp_rad.x(), ep = est.pitch_rad - true_rp_rad.y();
  cf_sq_ += er * er + ep * ep;
  cf_max_ = std::max({cf_max_, std::abs(er), std::abs(ep)});
  cf_n_ += 2;
}

void RunSummaryAccumulator::observe(const FigureSample& s) {
  const double t = s.t_s;
  const std::size_t N = s.x_ned_m.size();
  figures_.setTime(t);
  figures_.observe(s.x_ned_m);
  if (S.all_past_line_s < 0.0 && std::isfinite(sc_.report.pass_line_north_m) &&
      std::all_of(s.x_ned_m.begin(), s.x_ned_m.end(),
                  [&](const core::Vec3& x) { return x.x() > sc_.report.pass_line_north_m; }))
    S.all_past_line_s = t;
  for (std::size_t i = 0; i < N; ++i)
    S.max_tracking_error_m = std::max(S.max_tracking_error_m, (s.vp_ned_m[i] - s.x_ned_m[i]).norm());
  if (!steady_on_ || t < sc_.report.steady_from_s) return;
  core::Vec3 sx = core::Vec3::Zero(), so = core::Vec3::Zero();
  for (std::size_t i = 0; i < N; ++i) {
    const core::Vec3& v = s.v_ned_mps[i];
    sx += v;
    so += s.uo_ned_mps[i];
    steady_.max_speed_mps = std::max(steady_.max_speed_mps, v.norm());
  }
  steady_.q_m += s.q_m;
  steady_.f_N += s.f_N;
  steady_.sum_xdot_mps += sx;
  steady_.sum_uo_mps += so;
  steady_.max_qdot_mps = std::max(steady_.max_qdot_mps, s.qdot_mps.norm());
  steady_.min_E_J = std::min(steady_.min_E_J, s.E_J);
  ++steady_n_;
}

void RunSummaryAccumulator::finish(const std::vector<core::Vec3>& x_end_ned_m, std::uint64_t g_edges) {
  figures_.finish(x_end_ned_m);
  S.min_interdistance_m = figures_.minInterdistance_m();
  const std::uint64_t n = static_cast<std::uint64_t>(sc_.numUavs());
  S.non_g_pairs = n * (n - 1) / 2 - g_edges;
  S.min_non_g_interdistance_m = figures_.minNonGDistance_m();
  S.non_g_approaches = figures_.nonGApproaches();
  if (S.non_g_approaches.size() > RunSummary::kMaxNonGApproachesListed)
    S.non_g_approaches.resize(RunSummary::kMaxNonGApproachesListed);
  S.max_edge_distance_m = figures_.maxEdgeDistance_m();
  S.separations = figures_.separations();
  S.min_obstacle_clearance_m = figures_.minObstacleClearance_m();
  S.min_uav_altitude_m = figures_.minAltitude_m();
  S.uavs_past_line = figures_.uavsPastLine();
  S.final_max_edge_error_m = figures_.finalMaxEdgeError_m();
  S.cf_rms_error_deg = cf_n_ ? std::sqrt(cf_sq_ / cf_n_) * kRadToDeg : 0.0;
  S.cf_max_error_deg = cf_max_ * kRadToDeg;
  if (steady_on_ && steady_n_ > 0) {
    steady_.valid = true;
    steady_.from_s = sc_.report.steady_from_s;
    steady_.q_m /= steady_n_;
    steady_.f_N /= steady_n_;
    steady_.sum_xdot_mps /= steady_n_;
    steady_.sum_uo_mps /= steady_n_;
    S.steady = steady_;
  }
}

}  // namespace sim
}  // namespace swarm_teleop
