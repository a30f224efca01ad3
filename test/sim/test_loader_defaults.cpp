// Defaults in one place: a scenario that gives only its name loads to exactly the defaults of
// the structs (the loaders read their defaults from the structs, never from literals of their
// own), for every key of the plant, the operator, the rates, the sensors, the device and both
// emulated links. A key whose file unit differs from the struct's (deg, ms, g) keeps the struct's
// value bit for bit. check_loader_defaults.py guards the loaders' sources against new literals.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <string>

#include "swarm_teleop/sim/scenario.hpp"

namespace sim = swarm_teleop::sim;
namespace config = swarm_teleop::config;
namespace wire = swarm_teleop::wire;

namespace {

sim::Scenario loadNameOnly() {
  const std::string path = "/tmp/test_loader_defaults_" + std::to_string(::getpid()) + ".yaml";
  { std::ofstream(path) << "name: defaults_only\n"; }
  sim::Scenario sc = sim::loadScenario(path);
  std::remove(path.c_str());
  return sc;
}

void expectLinkDefaults(const wire::NetworkLinkParams& got, const char* which) {
  const wire::NetworkLinkParams want = config::SystemConfig::emulatedLinkDefaults();
  SCOPED_TRACE(which);
  EXPECT_EQ(got.delay_s, want.delay_s);
  EXPECT_EQ(got.delay_s, 0.020);  // the documented default (docs/scenarios.md)
  EXPECT_EQ(got.jitter_s, want.jitter_s);
  EXPECT_EQ(got.loss, want.loss);
  EXPECT_EQ(got.reorder, want.reorder);
  EXPECT_EQ(got.reorder_extra_s, want.reorder_extra_s);
  EXPECT_EQ(got.duplicate, want.duplicate);
  EXPECT_EQ(got.dup_lag_s, want.dup_lag_s);
  EXPECT_EQ(got.burst_len, want.burst_len);
  EXPECT_EQ(got.outage_at_s, want.outage_at_s);
  EXPECT_EQ(got.outage_s, want.outage_s);
}

}  // namespace

TEST(LoaderDefaults, PlantAndOperatorAreTheStructDefaults) {
  const sim::Scenario sc = loadNameOnly();
  const sim::BulletQuadrotorParams q;
  EXPECT_EQ(sc.plant.quadrotor.drag_coeff_Nspm, q.drag_coeff_Nspm);
  EXPECT_EQ(sc.plant.quadrotor.collision_radius_m, q.collision_radius_m);
  const sim::ImuParams imu;
  EXPECT_EQ(sc.plant.imu.accel_noise_std_mps2, imu.accel_noise_std_mps2);
  EXPECT_EQ(sc.plant.imu.accel_bias_std_mps2, imu.accel_bias_std_mps2);
  EXPECT_EQ(sc.plant.imu.gyro_noise_std_rps, imu.gyro_noise_std_rps);
  EXPECT_EQ(sc.plant.imu.gyro_bias_std_rps, imu.gyro_bias_std_rps);
  EXPECT_EQ(sc.plant.imu.gyro_bias_walk_rps_per_sqrt_s, imu.gyro_bias_walk_rps_per_sqrt_s);
  const sim::MocapParams mocap;
  EXPECT_EQ(sc.plant.mocap.position_noise_std_m, mocap.position_noise_std_m);
  EXPECT_EQ(sc.plant.mocap.attitude_noise_std_rad, mocap.attitude_noise_std_rad);
  EXPECT_EQ(sc.plant.mocap.dropout, mocap.dropout);
  const sim::WindParams wind;
  EXPECT_EQ(sc.plant.wind.turbulence_std_N, wind.turbulence_std_N);
  EXPECT_EQ(sc.plant.wind.turbulence_tau_s, wind.turbulence_tau_s);
  EXPECT_TRUE(sc.plant.wind.mean_force_ned_N.isZero());
  EXPECT_TRUE(sc.plant.wind.gusts.empty());
  EXPECT_EQ(sc.plant.device.viscous_damping_Nspm, swarm_teleop::core::HapticDeviceParams{}.viscous_damping_Nspm);
  const sim::BulletWorldParams world;
  EXPECT_EQ(sc.plant.world.free_flight_shortcut, world.free_flight_shortcut);
  EXPECT_EQ(sc.plant.world.shortcut_clearance_m, world.shortcut_clearance_m);
  const sim::HumanHandParams hand;
  EXPECT_EQ(sc.plant.hand.stiffness_Npm, hand.stiffness_Npm);
  EXPECT_EQ(sc.plant.hand.damping_Nspm, hand.damping_Nspm);
  EXPECT_EQ(sc.plant.hand.max_force_N, hand.max_force_N);
}

TEST(LoaderDefaults, SystemSectionsAreTheStructDefaults) {
  const sim::Scenario sc = loadNameOnly();
  const config::SystemConfig d;
  EXPECT_EQ(sc.duration_s, d.duration_s);
  EXPECT_EQ(sc.seed, d.seed);
  EXPECT_EQ(sc.rates.physics_hz, d.rates.physics_hz);
  EXPECT_EQ(sc.rates.master_hz, d.rates.master_hz);
  EXPECT_EQ(sc.rates.attitude_hz, d.rates.attitude_hz);
  EXPECT_EQ(sc.rates.vp_hz, d.rates.vp_hz);
  EXPECT_EQ(sc.rates.position_hz, d.rates.position_hz);
  EXPECT_EQ(sc.imu_limits.accel_resolution_mps2, d.imu_limits.accel_resolution_mps2);
  EXPECT_EQ(sc.imu_limits.accel_range_mps2, d.imu_limits.accel_range_mps2);
  EXPECT_EQ(sc.imu_limits.gyro_resolution_rps, d.imu_limits.gyro_resolution_rps);
  EXPECT_EQ(sc.imu_limits.gyro_range_rps, d.imu_limits.gyro_range_rps);
  EXPECT_EQ(sc.mocap.latency_s, d.mocap.latency_s);
  EXPECT_EQ(sc.device.half_edge_m, d.device.half_edge_m);
  EXPECT_EQ(sc.device.force_limit_N, d.device.force_limit_N);
  expectLinkDefaults(sc.network, "network");
  expectLinkDefaults(sc.team_network, "team_network");
}

// A value given in the file's unit is converted (the default path is not the only one).
TEST(LoaderDefaults, AKeyInItsFileUnitIsConverted) {
  const std::string path = "/tmp/test_loader_units_" + std::to_string(::getpid()) + ".yaml";
  { std::ofstream(path) << "name: units\nnetwork: {delay_ms: 35}\nplant: {mocap: {attitude_noise_std_deg: 0.5}}\n"; }
  const sim::Scenario sc = sim::loadScenario(path);
  std::remove(path.c_str());
  EXPECT_DOUBLE_EQ(sc.network.delay_s, 0.035);
  EXPECT_DOUBLE_EQ(sc.plant.mocap.attitude_noise_std_rad, 0.5 * swarm_teleop::core::kPi / 180.0);
  EXPECT_EQ(sc.team_network.delay_s, 0.020);
}
