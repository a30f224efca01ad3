// The figures of summary.json that a run accumulates over time (docs/scenarios.md): the
// complementary filter's roll / pitch error against the truth at every attitude step, and at
// the 100 Hz figure ticks the distances (FlightFigures), the largest VP tracking error, the
// first time every UAV is past the pass line and Theorem 1's steady-state averages over
// [report.steady_from_s, end]. NED world frame, SI units (m, m/s, N, J, rad); the filter's
// errors are reported in degrees. It is shown plain values (FigureSample), so that the runner
// reads the plant and the stacks and this only counts.
#pragma once

#include <cstdint>
#include <vector>

#include "swarm_teleop/core/common.hpp"
#include "swarm_teleop/core/complementary_filter.hpp"
#include "swarm_teleop/sim/flight_figures.hpp"
#include "swarm_teleop/sim/scenario.hpp"
#include "swarm_teleop/sim/scenario_run.hpp"

namespace swarm_teleop {
namespace sim {

/// What one figure tick shows the accumulator; per UAV vectors by index (UavId::index()).
struct FigureSample {
  double t_s = 0.0;                          ///< simulated time [s]
  std::vector<core::Vec3> x_ned_m;           ///< true positions
  std::vector<core::Vec3> vp_ned_m;          ///< VP positions p_i
  std::vector<core::Vec3> v_ned_mps;         ///< true velocities x_dot_i
  std::vector<core::Vec3> uo_ned_mps;        ///< obstacle terms u^o_i
  core::Vec3 q_m = core::Vec3::Zero();       ///< device position, device frame [m]
  core::Vec3 qdot_mps = core::Vec3::Zero();  ///< device velocity [m/s]
  core::Vec3 f_N = core::Vec3::Zero();       ///< the hand's force on the device [N]
  double E_J = 0.0;                          ///< PSPM reservoir E(k) [J]
};

class RunSummaryAccumulator {
 public:
  /// sc: formation, obstacles, separation distance, report; E0_J: the reservoir's start [J]
  /// (the first min_energy_reservoir_J).
  RunSummaryAccumulator(const Scenario& sc, double E0_J);

  /// The filter's estimate against the true roll / pitch [rad], once per attitude step and UAV.
  void filterError(const core::RollPitchEstimate& est, const Eigen::Vector2d& true_rp_rad);
  /// One 100 Hz figure tick: distances, tracking, pass line, and in the steady window the sums,
  /// maxima and minimum of Theorem 1.
  void observe(const FigureSample& s);
  /// Writes the accumulated figures into S at the end: x_end_ned_m the final true positions,
  /// g_edges the edges of G (each pair once).
  void finish(const std::vector<core::Vec3>& x_end_ned_m, std::uint64_t g_edges);

  /// Separation episodes up to the last observe() (FlightFigures::separations()).
  std::uint64_t separationsSoFar() const { return figures_.separations(); }

  RunSummary S;  ///< the counters and wall times the runner adds to directly

 private:
  const Scenario& sc_;
  FlightFigures figures_;
  bool steady_on_;
  long steady_n_ = 0;
  SteadyState steady_;
  double cf_sq_ = 0.0, cf_max_ = 0.0;  // [rad^2], [rad]
  std::uint64_t cf_n_ = 0;
};

}  // namespace sim
}  // namespace swarm_teleop
