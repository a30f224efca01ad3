// The system configuration apart from the plant (config/system_config.hpp, sim/scenario.hpp):
// the flight nodes' loader reads only the system part and never the simulator's sections; a
// system-only file plus a plant file is exactly the full scenario; the system's sensor limits and
// latency are what the simulated hardware gets.
#include <gtest/gtest.h>

#include <dirent.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include "swarm_teleop/config/system_config.hpp"
#include "swarm_teleop/sim/scenario.hpp"

using swarm_teleop::core::UavId;

namespace st = swarm_teleop;

namespace {

const std::string kScenario = "config/scenarios/square_passage.yaml";
const std::string kSystem = "config/system/square_passage.yaml";
const std::string kPlant = "config/plant/square_passage.yaml";

std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const st::config::ScenarioError& e) {
    return e.what();
  }
  return "";
}

std::vector<std::string> scenarioFiles() {
  std::vector<std::string> files;
  DIR* d = opendir("config/scenarios");
  if (!d) return files;
  while (dirent* e = readdir(d)) {
    const std::string n = e->d_name;
    if (n.size() > 5 && n.substr(n.size() - 5) == ".yaml") files.push_back("config/scenarios/" + n);
  }
  closedir(d);
  return files;
}

}  // namespace

TEST(SystemConfig, SystemOnlyFileHasEverythingTheNodesRead) {
  const st::config::SystemConfig sys = st::config::loadSystemConfig(kSystem);
  EXPECT_EQ(sys.name, "square_passage");
  ASSERT_EQ(sys.numUavs(), 4);
  EXPECT_EQ(sys.obstacles.size(), st::sim::loadScenario(kScenario).obstacles.size());
  // The start is the formation placed at uavs.start_ned_m: centroid (-6, 0, -1.5).
  st::core::Vec3 c = st::core::Vec3::Zero();
  for (int id = 1; id <= 4; ++id) c += sys.startPosition_ned_m(UavId(id)) / 4.0;
  EXPECT_NEAR((c - st::core::Vec3(-6.0, 0.0, -1.5)).norm(), 0.0, 1e-12);
  EXPECT_DOUBLE_EQ(sys.vp.obstacle.gain_m4ps, 0.015);
  // It really has no simulator section: the full loader sees no operator script there.
  EXPECT_TRUE(st::sim::loadScenario(kSystem).plant.hand.script.empty());
}

TEST(SystemConfig, SystemPlusPlantIsTheFullScenario) {
  const st::sim::Scenario full = st::sim::loadScenario(kScenario);
  const st::sim::Scenario split = st::sim::loadScenario(kSystem, {}, {kPlant});
  EXPECT_EQ(split.resolved_yaml, full.resolved_yaml);
  EXPECT_EQ(st::config::loadSystemConfig(kSystem).resolved_yaml,
            st::config::loadSystemConfig(kScenario).resolved_yaml);
  EXPECT_EQ(split.plant.hand.script.size(), 3u);
}

TEST(SystemConfig, TheNodesLoaderNeverReadsTheSimulatorsSections) {
  // A broken plant section stops the simulator, naming the key, and not the nodes.
  const std::vector<std::string> bad_plant{"plant.imu.accel_noise_std_mps2=-1", "plant.bogus=1",
                                           "operator.stiffness_Npm=nope", "report.bogus=2"};
  const std::vector<std::string> key{"plant.imu.accel_noise_std_mps2", "plant.bogus", "operator.stiffness_Npm",
                                     "report.bogus"};
  for (std::size_t i = 0; i < bad_plant.size(); ++i) {
    SCOPED_TRACE(bad_plant[i]);
    EXPECT_EQ(errorOf([&] { st::config::loadSystemConfig(kScenario, {bad_plant[i]}); }), "");
    const std::string e = errorOf([&] { st::sim::loadScenario(kScenario, {bad_plant[i]}); });
    EXPECT_NE(e.find(key[i]), std::string::npos) << e;
  }
  // The system part is as strict in both loaders.
  for (const auto& loader : {0, 1}) {
    const std::string e = errorOf([&] {
      if (loader == 0) st::config::loadSystemConfig(kSystem, {"vp.bogus=1"});
      else st::sim::loadScenario(kSystem, {"vp.bogus=1"});
    });
    EXPECT_NE(e.find("vp.bogus: unknown key"), std::string::npos) << e;
  }
  // A noise key in the old place (sensors) is an unknown system key, naming it.
  const std::string e = errorOf([&] { st::config::loadSystemConfig(kSystem, {"sensors.imu.accel_noise_std_mps2=0.1"}); });
  EXPECT_NE(e.find("sensors.imu.accel_noise_std_mps2: unknown key"), std::string::npos) << e;
}

TEST(SystemConfig, ASectionBelongsToOneFile) {
  const std::string e = errorOf([&] { st::sim::loadScenario(kScenario, {}, {kPlant}); });
  EXPECT_NE(e.find("already given by"), std::string::npos) << e;
  const std::string missing = errorOf([&] { st::sim::loadScenario(kSystem, {}, {"config/plant/none.yaml"}); });
  EXPECT_NE(missing.find("config/plant/none.yaml: cannot open file"), std::string::npos) << missing;
}

// A map or a list as a key (valid YAML, in no key of this schema) and absurd nesting are errors
// naming the place, in both loaders and in --set, never another exception (found by the fuzz
// harness test/fuzz/fuzz_system_config.cpp: a map key escaped as YAML::TypedBadConversion).
TEST(SystemConfig, NonScalarKeysAndDeepNestingAreErrorsNamingThePlace) {
  const std::string f = "/tmp/swarm_teleop_test_shape_" + std::to_string(::getpid()) + ".yaml";
  auto write = [&](const std::string& text) { std::ofstream(f) << text; };
  write("name: x\nuavs: {&formation: {type: square}}\n");
  std::string e = errorOf([&] { st::config::loadSystemConfig(f); });
  EXPECT_NE(e.find("uavs: a key must be a plain name"), std::string::npos) << e;
  e = errorOf([&] { st::sim::loadScenario(f, {}, {}); });
  EXPECT_NE(e.find("a key must be a plain name"), std::string::npos) << e;
  write("name: x\n? [1, 2]\n: 3\n");
  e = errorOf([&] { st::config::loadSystemConfig(f); });
  EXPECT_NE(e.find("<root>: a key must be a plain name"), std::string::npos) << e;
  write("name: x\nvp: " + std::string(40, '[') + std::string(40, ']') + "\n");
  e = errorOf([&] { st::config::loadSystemConfig(f); });
  EXPECT_NE(e.find("nested more than 32 levels deep"), std::string::npos) << e;
  e = errorOf([&] { st::config::loadSystemConfig(kSystem, {"vp={{a: 1}: 2}"}); });
  EXPECT_NE(e.find("--set vp: a key must be a plain name"), std::string::npos) << e;
  std::remove(f.c_str());
}

TEST(SystemConfig, TheSimulatedHardwareIsAsTheSystemSpecifiesIt) {
  const st::sim::Scenario sc = st::sim::loadScenario(
      kSystem, {"sensors.mocap.latency_ms=12", "sensors.imu.accel_range_g=4", "vehicle.mass_kg=1.7",
                "device.half_edge_m=0.05", "plant.imu.gyro_noise_std_rps=0.01"},
      {kPlant});
  EXPECT_DOUBLE_EQ(sc.mocap.latency_s, 0.012);
  EXPECT_DOUBLE_EQ(sc.plant.mocap.latency_s, 0.012);
  EXPECT_DOUBLE_EQ(sc.imu_limits.accel_range_mps2, 4.0 * st::core::kGravity_mps2);
  EXPECT_DOUBLE_EQ(sc.plant.imu.limits().accel_range_mps2, sc.imu_limits.accel_range_mps2);
  EXPECT_DOUBLE_EQ(sc.plant.quadrotor.vehicle.mass_kg, 1.7);
  EXPECT_DOUBLE_EQ(sc.position.quad.mass_kg, 1.7);
  EXPECT_DOUBLE_EQ(sc.plant.device.half_edge_m, 0.05);
  EXPECT_DOUBLE_EQ(sc.plant.imu.gyro_noise_std_rps, 0.01);
  ASSERT_EQ(sc.plant.initial_states.size(), 4u);
  for (int id = 1; id <= 4; ++id)
    EXPECT_EQ(sc.plant.initial_states[id - 1].pos_ned_m, sc.startPosition_ned_m(UavId(id)));
}

TEST(SystemConfig, EveryShippedScenarioLoadsInBothLoaders) {
  const auto files = scenarioFiles();
  ASSERT_GE(files.size(), 5u);
  for (const auto& f : files) {
    SCOPED_TRACE(f);
    const std::string e1 = errorOf([&] { st::config::loadSystemConfig(f); });
    const std::string e2 = errorOf([&] { st::sim::loadScenario(f); });
    EXPECT_EQ(e1, "");
    EXPECT_EQ(e2, "");
  }
}
