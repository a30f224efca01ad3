// The run's accumulated figures (run_summary_accumulator.hpp) on synthetic samples (NED, SI):
// the filter's RMS and largest error [deg], the largest VP tracking error, the first time every
// UAV is past the pass line, and Theorem 1's steady-state window (nothing before steady_from_s;
// means, maxima and the reservoir's minimum over it), plus what finish() writes.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "swarm_teleop/core/rotation.hpp"
#include "swarm_teleop/sim/run_summary_accumulator.hpp"
#include "swarm_teleop/sim/scenario.hpp"

namespace {

namespace sim = swarm_teleop::sim;
using swarm_teleop::core::Vec3;

constexpr double kDeg = 180.0 / swarm_teleop::core::kPi;

sim::Scenario scenario(double steady_from_s, double pass_line_north_m) {
  sim::Scenario sc = sim::loadScenario("config/scenarios/free_flight.yaml");  // 4 UAVs, a 2 m square
  sc.report.steady_from_s = steady_from_s;
  sc.report.pass_line_north_m = pass_line_north_m;
  return sc;
}

/// The formation's nominal positions moved north_m north, every UAV moving at v, VP ahead by lead.
sim::FigureSample sample(const sim::Scenario& sc, double t_s, double north_m, const Vec3& v_ned_mps = Vec3::Zero(),
                         const Vec3& lead_m = Vec3::Zero()) {
  sim::FigureSample s;
  s.t_s = t_s;
  for (const Vec3& x : sc.formation.nominal_positions_ned_m) {
    s.x_ned_m.push_back(x + Vec3(north_m, 0.0, 0.0));
    s.vp_ned_m.push_back(s.x_ned_m.back() + lead_m);
    s.v_ned_mps.push_back(v_ned_mps);
    s.uo_ned_mps.push_back(Vec3(0.0, 0.0, -0.1));
  }
  return s;
}

}  // namespace

TEST(RunSummaryAccumulator, FilterErrorRmsAndMaxInDegrees) {
  const sim::Scenario sc = scenario(std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN());
  sim::RunSummaryAccumulator acc(sc, 1.0);
  swarm_teleop::core::RollPitchEstimate est;
  est.roll_rad = 0.11;
  est.pitch_rad = 0.18;
  acc.filterError(est, Eigen::Vector2d(0.10, 0.20));  // errors 0.01, -0.02
  est.roll_rad = -0.03;
  est.pitch_rad = 0.0;
  acc.filterError(est, Eigen::Vector2d(0.0, 0.0));  // errors -0.03, 0
  acc.finish(sc.formation.nominal_positions_ned_m, 4);
  EXPECT_NEAR(acc.S.cf_max_error_deg, 0.03 * kDeg, 1e-9);
  EXPECT_NEAR(acc.S.cf_rms_error_deg, std::sqrt((1e-4 + 4e-4 + 9e-4) / 4.0) * kDeg, 1e-9);
  EXPECT_FALSE(acc.S.steady.valid);  // no window asked
  EXPECT_EQ(acc.S.num_uavs, 4);
  EXPECT_EQ(acc.S.min_energy_reservoir_J, 1.0);
  EXPECT_EQ(acc.S.non_g_pairs, 6u - 4u);
}

TEST(RunSummaryAccumulator, NoFilterSampleGivesZeroRms) {
  const sim::Scenario sc = scenario(std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN());
  sim::RunSummaryAccumulator acc(sc, 0.0);
  acc.finish(sc.formation.nominal_positions_ned_m, 4);
  EXPECT_EQ(acc.S.cf_rms_error_deg, 0.0);
  EXPECT_EQ(acc.S.cf_max_error_deg, 0.0);
  EXPECT_EQ(acc.S.all_past_line_s, -1.0);  // no line
}

TEST(RunSummaryAccumulator, TrackingMaximumAndFirstTimeAllPastTheLine) {
  const sim::Scenario sc = scenario(std::numeric_limits<double>::quiet_NaN(), 0.5);
  sim::RunSummaryAccumulator acc(sc, 0.0);
  acc.observe(sample(sc, 0.00, 0.0, Vec3::Zero(), Vec3(0.3, 0.4, 0.0)));  // 0.5 m behind its VP
  acc.observe(sample(sc, 0.01, 0.0, Vec3::Zero(), Vec3(0.0, 0.1, 0.0)));
  EXPECT_NEAR(acc.S.max_tracking_error_m, 0.5, 1e-12);
  EXPECT_EQ(acc.S.all_past_line_s, -1.0);
  // Every UAV north of 0.5 m from t = 0.02 s on; the first time is kept.
  double lowest = std::numeric_limits<double>::infinity();
  for (const Vec3& x : sc.formation.nominal_positions_ned_m) lowest = std::min(lowest, x.x());
  acc.observe(sample(sc, 0.02, 0.5 - lowest + 1e-3));
  acc.observe(sample(sc, 0.03, 0.5 - lowest + 1.0));
  EXPECT_EQ(acc.S.all_past_line_s, 0.02);
  EXPECT_NEAR(acc.S.max_tracking_error_m, 0.5, 1e-12);
}

TEST(RunSummaryAccumulator, SteadyWindowMeansMaximaAndMinimum) {
  const sim::Scenario sc = scenario(1.0, std::numeric_limits<double>::quiet_NaN());
  sim::RunSummaryAccumulator acc(sc, 5.0);
  sim::FigureSample before = sample(sc, 0.99, 0.0, Vec3(9.0, 0.0, 0.0));  // outside the window
  before.E_J = -7.0;
  before.qdot_mps = Vec3(5.0, 0.0, 0.0);
  acc.observe(before);
  sim::FigureSample a = sample(sc, 1.00, 0.0, Vec3(0.1, 0.0, 0.0));
  a.q_m = Vec3(0.02, 0.0, 0.0);
  a.f_N = Vec3(1.0, 0.0, 0.0);
  a.qdot_mps = Vec3(0.0, 0.003, 0.004);
  a.E_J = 3.0;
  sim::FigureSample b = sample(sc, 1.01, 0.0, Vec3(0.3, 0.0, 0.4));
  b.q_m = Vec3(0.04, 0.0, 0.0);
  b.f_N = Vec3(3.0, 0.0, 0.0);
  b.qdot_mps = Vec3(0.001, 0.0, 0.0);
  b.E_J = 2.0;
  acc.observe(a);
  acc.observe(b);
  acc.finish(sc.formation.nominal_positions_ned_m, 4);
  const sim::SteadyState& st = acc.S.steady;
  ASSERT_TRUE(st.valid);
  EXPECT_EQ(st.from_s, 1.0);
  EXPECT_NEAR((st.q_m - Vec3(0.03, 0.0, 0.0)).norm(), 0.0, 1e-15);
  EXPECT_NEAR((st.f_N - Vec3(2.0, 0.0, 0.0)).norm(), 0.0, 1e-15);
  // Sums over the 4 UAVs, averaged over the 2 samples.
  EXPECT_NEAR((st.sum_xdot_mps - 4.0 * Vec3(0.2, 0.0, 0.2)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((st.sum_uo_mps - 4.0 * Vec3(0.0, 0.0, -0.1)).norm(), 0.0, 1e-12);
  EXPECT_NEAR(st.max_speed_mps, 0.5, 1e-12);  // not the 9 m/s before the window
  EXPECT_NEAR(st.max_qdot_mps, 0.005, 1e-12);
  EXPECT_EQ(st.min_E_J, 2.0);  // not the -7 J before the window
  EXPECT_EQ(acc.S.min_energy_reservoir_J, 5.0);  // the runner's, untouched
}

TEST(RunSummaryAccumulator, AWindowThatNeverOpensIsNotValid) {
  const sim::Scenario sc = scenario(10.0, std::numeric_limits<double>::quiet_NaN());
  sim::RunSummaryAccumulator acc(sc, 0.0);
  acc.observe(sample(sc, 9.99, 0.0, Vec3(1.0, 0.0, 0.0)));
  acc.finish(sc.formation.nominal_positions_ned_m, 4);
  EXPECT_FALSE(acc.S.steady.valid);
  EXPECT_EQ(acc.S.steady.max_speed_mps, 0.0);
}
