// Tier 2: the scenario runner (the whole loop: Bullet plant, sensors, the three control layers,
// PSPM, the network) reproduces the paper's experiments and Theorem 1's steady states.
// Every figure asserted is printed. Runs from the package source directory (config/...).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "swarm_teleop/sim/scenario.hpp"
#include "swarm_teleop/sim/scenario_run.hpp"

namespace {

using swarm_teleop::core::Vec3;
using swarm_teleop::sim::loadScenario;
using swarm_teleop::sim::RunOptions;
using swarm_teleop::sim::RunSummary;
using swarm_teleop::sim::runScenario;
using swarm_teleop::sim::Scenario;
using swarm_teleop::sim::ScenarioError;

std::string scenarioFile(const char* name) { return std::string("config/scenarios/") + name + ".yaml"; }

RunSummary run(const Scenario& sc) {
  RunOptions opt;
  opt.log_rate_hz = 0.0;
  return runScenario(sc, opt);
}

void printCommon(const char* what, const RunSummary& s) {
  std::printf("[%s] collisions %llu, separations %llu, min inter-UAV %.3f m, max edge %.3f m, "
              "min clearance %.3f m, max tracking %.4f m, final edge error %.4f m, min E %.4f J, "
              "int f^T qdot %.4f J, CF RMS %.3f deg (max %.3f), past line %d, %.0f UAV-s/s\n",
              what, static_cast<unsigned long long>(s.collisions),
              static_cast<unsigned long long>(s.separations), s.min_interdistance_m,
              s.max_edge_distance_m, s.min_obstacle_clearance_m, s.max_tracking_error_m,
              s.final_max_edge_error_m, s.min_energy_reservoir_J, s.master_energy_in_J,
              s.cf_rms_error_deg, s.cf_max_error_deg, s.uavs_past_line, s.uav_seconds_per_wall_second);
}

double relErr(const Vec3& measured, const Vec3& predicted) {
  return (measured - predicted).norm() / predicted.norm();
}

// ---- Experiment 1 (Section III-D): the square through the 2.5 m gap, several noise seeds.
TEST(Experiment1, SquarePassesTheGapWithoutCollisionAndRestoresItself) {
  for (int seed : {1, 2, 3}) {
    const Scenario sc = loadScenario(scenarioFile("square_passage"), {"seed=" + std::to_string(seed)});
    const RunSummary s = run(sc);
    printCommon(("square_passage seed " + std::to_string(seed)).c_str(), s);
    EXPECT_EQ(s.uavs_past_line, 4) << "all four UAVs through the gap";
    EXPECT_EQ(s.collisions, 0u);
    EXPECT_EQ(s.separations, 0u);
    EXPECT_GT(s.min_interdistance_m, sc.vp.inter_vp.collision_distance_m);
    EXPECT_LT(s.max_edge_distance_m, sc.vp.inter_vp.separation_distance_m);
    EXPECT_LT(s.max_tracking_error_m, 0.1) << "paper: under 5 % of the 2 m edge";
    EXPECT_LT(s.final_max_edge_error_m, 0.05) << "the square is restored after the passage";
    EXPECT_GE(s.min_energy_reservoir_J, 0.0);
    EXPECT_LT(s.cf_rms_error_deg, 1.0);
    EXPECT_EQ(s.rejected_inputs, 0u);
  }
}

// ---- Experiment 2: the tetrahedron over the ground obstacle without contact.
TEST(Experiment2, TetrahedronCrossesTheGroundObstacleWithoutContact) {
  const Scenario sc = loadScenario(scenarioFile("tetrahedron_ground_obstacle"));
  const RunSummary s = run(sc);
  printCommon("tetrahedron_ground_obstacle", s);
  EXPECT_EQ(s.uavs_past_line, 4);
  EXPECT_EQ(s.collisions, 0u);
  EXPECT_EQ(s.separations, 0u);
  EXPECT_GT(s.min_obstacle_clearance_m, sc.plant.quadrotor.collision_radius_m);
  EXPECT_LT(s.max_tracking_error_m, 0.1);
  EXPECT_GE(s.min_energy_reservoir_J, 0.0);
}

// ---- Theorem 1, point 2a: (19) and (20) in free flight, N_t = {1, 2} != N_s, K_f != 0.
TEST(Theorem1, FreeFlightSteadyStateMatches19And20) {
  const Scenario sc = loadScenario(scenarioFile("free_flight"));
  const RunSummary s = run(sc);
  printCommon("free_flight", s);
  ASSERT_TRUE(s.steady.valid);
  const double lambda = sc.teleop.lambda, Nt = sc.control_set.size(), Ns = sc.sensing_set.size();
  ASSERT_EQ(Ns, 4.0);
  const Vec3 K = sc.pspm.K_Npm, Kf = sc.pspm.Kf_Npm;
  const Vec3 sx = s.steady.sum_xdot_mps;
  const Vec3 q19 = sx / (lambda * Nt);
  const Vec3 f20 = (Kf / (lambda * Nt) + K / lambda * (Ns - Nt) / (Nt * Ns)).cwiseProduct(sx);
  std::printf("[free_flight] sum x_dot = (%.4f, %.4f, %.4f) m/s, |x_dot_i| max %.3f m/s, |q_dot| max %.4f\n",
              sx.x(), sx.y(), sx.z(), s.steady.max_speed_mps, s.steady.max_qdot_mps);
  std::printf("[free_flight] (19) q = (%.5f, %.5f, %.5f) predicted (%.5f, %.5f, %.5f): %.2f %%\n",
              s.steady.q_m.x(), s.steady.q_m.y(), s.steady.q_m.z(), q19.x(), q19.y(), q19.z(),
              100 * relErr(s.steady.q_m, q19));
  std::printf("[free_flight] (20) f = (%.4f, %.4f, %.4f) predicted (%.4f, %.4f, %.4f): %.2f %%\n",
              s.steady.f_N.x(), s.steady.f_N.y(), s.steady.f_N.z(), f20.x(), f20.y(), f20.z(),
              100 * relErr(s.steady.f_N, f20));
  EXPECT_GT(sx.norm(), 0.5) << "the team must actually fly";
  EXPECT_LT(relErr(s.steady.q_m, q19), 0.05);
  EXPECT_LT(relErr(s.steady.f_N, f20), 0.05);
  EXPECT_GT(s.steady.min_E_J, 0.0) << "Theorem 1 assumes E(k) > 0";
}

// ---- Theorem 1, point 2b: (21) and (22) with the team stopped by a wall.
TEST(Theorem1, WallPushSteadyStateMatches21And22) {
  const Scenario sc = loadScenario(scenarioFile("wall_push"));
  const RunSummary s = run(sc);
  printCommon("wall_push", s);
  ASSERT_TRUE(s.steady.valid);
  const double lambda = sc.teleop.lambda, Nt = sc.control_set.size(), Ns = sc.sensing_set.size();
  const Vec3 K = sc.pspm.K_Npm, Kf = sc.pspm.Kf_Npm;
  const Vec3 so = s.steady.sum_uo_mps;
  const Vec3 q21 = -so / (lambda * Nt);
  const Vec3 f22 = -(Kf / (lambda * Nt) + K / lambda * (Ns + Nt) / (Nt * Ns)).cwiseProduct(so);
  std::printf("[wall_push] sum u_o = (%.4f, %.4f, %.4f) m/s, |x_dot_i| max %.4f m/s\n", so.x(), so.y(), so.z(),
              s.steady.max_speed_mps);
  std::printf("[wall_push] (21) q = (%.5f, %.5f, %.5f) predicted (%.5f, %.5f, %.5f): %.2f %%\n",
              s.steady.q_m.x(), s.steady.q_m.y(), s.steady.q_m.z(), q21.x(), q21.y(), q21.z(),
              100 * relErr(s.steady.q_m, q21));
  std::printf("[wall_push] (22) f = (%.4f, %.4f, %.4f) predicted (%.4f, %.4f, %.4f): %.2f %%\n",
              s.steady.f_N.x(), s.steady.f_N.y(), s.steady.f_N.z(), f22.x(), f22.y(), f22.z(),
              100 * relErr(s.steady.f_N, f22));
  EXPECT_GT(so.norm(), 0.3) << "the wall must actually push back";
  EXPECT_LT(s.steady.max_speed_mps, 0.05) << "stopped: x_dot -> 0";
  EXPECT_EQ(s.collisions, 0u);
  EXPECT_LT(relErr(s.steady.q_m, q21), 0.05);
  EXPECT_LT(relErr(s.steady.f_N, f22), 0.05);
}

// ---- Theorem 1, point 1 and the PSPM: E(k) >= 0 and (17) whatever the network does.
TEST(Theorem1, ReservoirStaysNonNegativeOverABadNetwork) {
  // The last case starves the reservoir (E0 = 0.01 J, E_max = 0.02 J) over a slow link, so that
  // PSPM has to modulate y(k); E(k) >= 0 must hold all the same.
  for (const char* net : {"delay_ms=20", "delay_ms=150", "jitter_ms=80", "loss=0.3", "reorder=0.3",
                          "duplicate=0.3", "delay_ms=250"}) {
    const bool starve = std::string(net) == "delay_ms=250";
    std::vector<std::string> o = {"network.jitter_ms=30", std::string("network.") + net};
    if (starve) o.insert(o.end(), {"pspm.E0=0.01", "pspm.E_max=0.02", "network.loss=0.2"});
    const Scenario sc = loadScenario(scenarioFile("square_passage"), o);
    const RunSummary s = run(sc);
    std::printf("[network 30 ms jitter + %s%s] min E %.4f J, int f^T qdot %.4f J (E0 %.2f J), PSPM "
                "%llu passed / %llu modulated, lost %llu, reordered %llu, duplicated %llu, past line %d, collisions %llu\n",
                net, starve ? " + E0 0.01 J, E_max 0.02 J, loss 0.2" : "", s.min_energy_reservoir_J, s.master_energy_in_J, sc.pspm.E0_J,
                static_cast<unsigned long long>(s.pspm_passthrough),
                static_cast<unsigned long long>(s.pspm_modulated),
                static_cast<unsigned long long>(s.uplink.lost + s.downlink.lost),
                static_cast<unsigned long long>(s.uplink.reordered + s.downlink.reordered),
                static_cast<unsigned long long>(s.uplink.duplicated + s.downlink.duplicated),
                s.uavs_past_line, static_cast<unsigned long long>(s.collisions));
    EXPECT_GE(s.min_energy_reservoir_J, 0.0) << net;
    // (17) with d^2 = E(0): the master can give back at most what the reservoir started with.
    EXPECT_GE(s.master_energy_in_J, -sc.pspm.E0_J) << net;
    EXPECT_EQ(s.separations, 0u) << net;
    if (starve) {
      EXPECT_GT(s.pspm_modulated, 0u) << "a starved reservoir must modulate";
    }
  }
}

// ---- The filter against the truth, with the paper's sensors (quantised, noisy, biased IMU).
TEST(Filter, RollPitchErrorAgainstTruthBothVariants) {
  for (bool aided : {true, false}) {
    const Scenario sc = loadScenario(scenarioFile("free_flight"),
                                     {std::string("filter.aided=") + (aided ? "true" : "false"), "duration_s=10"});
    const RunSummary s = run(sc);
    std::printf("[filter %s] RMS %.3f deg, max %.3f deg over %llu attitude ticks x 4 UAVs\n",
                aided ? "aided (extension)" : "paper III-B", s.cf_rms_error_deg, s.cf_max_error_deg,
                static_cast<unsigned long long>(s.ticks_attitude));
    EXPECT_LT(s.cf_rms_error_deg, aided ? 0.6 : 3.0);
    EXPECT_GT(s.cf_rms_error_deg, 0.0);
  }
}

// ---- Exact rates: every loop ticked exactly rate * duration (+1 at t = 0) times.
TEST(Runner, LoopsTickAtExactRates) {
  const Scenario sc = loadScenario(scenarioFile("free_flight"), {"duration_s=3"});
  const RunSummary s = run(sc);
  EXPECT_EQ(s.ticks_physics, 3000u);
  EXPECT_EQ(s.ticks_master, 7501u);
  EXPECT_EQ(s.ticks_attitude, 1501u);
  EXPECT_EQ(s.ticks_vp, 451u);
  EXPECT_EQ(s.ticks_position, 361u);
}

// ---- Determinism: same inputs -> byte-identical log; another seed -> another log.
std::string logOf(const Scenario& sc) {
  std::FILE* f = std::tmpfile();
  RunOptions opt;
  opt.log = f;
  runScenario(sc, opt);
  std::fflush(f);
  std::string out;
  std::rewind(f);
  char buf[65536];
  for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, f)) > 0;) out.append(buf, n);
  std::fclose(f);
  return out;
}

TEST(Runner, DeterministicByteForByte) {
  const std::vector<std::string> o = {"duration_s=3", "network.jitter_ms=10", "network.loss=0.1",
                                      "network.reorder=0.1", "plant.wind.turbulence_std_N=0.3"};
  const std::string a = logOf(loadScenario(scenarioFile("square_passage"), o));
  const std::string b = logOf(loadScenario(scenarioFile("square_passage"), o));
  auto o2 = o;
  o2.push_back("seed=99");
  const std::string c = logOf(loadScenario(scenarioFile("square_passage"), o2));
  std::printf("[determinism] log of %zu bytes; identical: %s; other seed differs: %s\n", a.size(),
              a == b ? "yes" : "no", a != c ? "yes" : "no");
  EXPECT_GT(a.size(), 100000u);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
}

// ---- Strict loading: every error names the key.
void expectError(const char* scenario, const std::vector<std::string>& sets, const std::string& key) {
  try {
    loadScenario(scenarioFile(scenario), sets);
    ADD_FAILURE() << "no error for " << key;
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
  }
}

TEST(ScenarioLoader, ErrorsNameTheKey) {
  expectError("square_passage", {"pspm.Kx=1"}, "pspm.Kx");
  expectError("square_passage", {"network.loss=2"}, "network.loss");
  expectError("square_passage", {"teleop.lambda=abc"}, "teleop.lambda");
  expectError("square_passage", {"teleop.lambda=.nan"}, "teleop.lambda");
  expectError("square_passage", {"uavs.count=5"}, "uavs.count");
  expectError("square_passage", {"sets.control=[1,9]"}, "sets.control");
  expectError("square_passage", {"sets.sensing=[]"}, "sets.sensing");
  expectError("square_passage", {"feedback.mode=loud"}, "feedback.mode");
  expectError("square_passage", {"pspm.K_f=[1,2]"}, "pspm.K_f");
  expectError("square_passage", {"operator.script=[{t_s: 2}, {t_s: 1}]"}, "operator.script");
  expectError("square_passage", {"obstacles=[{type: blob}]"}, "obstacles[0].type");
  expectError("square_passage", {"rates.physics_hz=500"}, "rates.physics_hz");
  expectError("square_passage", {"novel=1"}, "novel");
  expectError("square_passage", {"bad"}, "key=value");
  try {
    loadScenario("config/scenarios/does_not_exist.yaml");
    ADD_FAILURE() << "no error for a missing file";
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("does_not_exist.yaml"), std::string::npos);
  }
}

TEST(ScenarioLoader, OverridesReachTheParameters) {
  const Scenario sc = loadScenario(scenarioFile("swarm"), {"uavs.count=25", "pspm.K_f=[1,2,3]", "pspm.K=50",
                                                           "sets.control=[1,5]", "feedback.mode=leader",
                                                           "network.delay_ms=42"});
  EXPECT_EQ(sc.formation.num_agents, 25);
  EXPECT_EQ(sc.pspm.Kf_Npm, Vec3(1, 2, 3));
  EXPECT_EQ(sc.pspm.K_Npm, Vec3::Constant(50));
  EXPECT_EQ(sc.control_set, (std::vector<int>{1, 5}));
  EXPECT_EQ(sc.sensing_set.size(), 25u);
  EXPECT_EQ(sc.feedback.mode, swarm_teleop::core::FeedbackMode::kLeader);
  EXPECT_DOUBLE_EQ(sc.network.delay_s, 0.042);
  const std::string json = swarm_teleop::sim::resolvedParamsJson(sc);
  EXPECT_NE(json.find("\"delay_ms\": 42"), std::string::npos) << json.substr(0, 400);
  EXPECT_NE(json.find("\"count\": 25"), std::string::npos);
}

}  // namespace
