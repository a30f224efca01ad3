// Replays the fuzz corpus (test/fuzz/corpus/<harness>/*) through each harness, in make test,
// built with the project's compiler (no sanitizer: that is make fuzz's job). A harness aborts on
// a broken invariant, which fails this test. Also checks that the corpus is not empty and that
// valid messages (made here with the links' own encoders) are accepted, so that the harnesses
// reach past the decoders. SWARM_FUZZ_WRITE_SEEDS=DIR writes those valid messages as seed files.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "swarm_teleop/links/lcm_conversions.hpp"
#include "swarm_teleop_lcm/haptic_state_t.hpp"
#include "swarm_teleop_lcm/imu_t.hpp"
#include "swarm_teleop_lcm/mocap_t.hpp"
#include "swarm_teleop_lcm/rotor_command_t.hpp"

using swarm_teleop::core::UavId;

extern "C" int fuzz_lcm_links(const std::uint8_t* data, std::size_t size);
extern "C" int fuzz_ros_adapters(const std::uint8_t* data, std::size_t size);
extern "C" int fuzz_system_config(const std::uint8_t* data, std::size_t size);

namespace fs = std::filesystem;
namespace l = swarm_teleop::links;
namespace wire = swarm_teleop::wire;

namespace {

std::vector<std::uint8_t> readFile(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

std::size_t replay(const std::string& name, int (*harness)(const std::uint8_t*, std::size_t)) {
  const fs::path dir = fs::path("test/fuzz/corpus") / name;  // tests run from the package root
  std::size_t n = 0;
  if (!fs::is_directory(dir)) return 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    const auto bytes = readFile(e.path());
    if (std::getenv("SWARM_FUZZ_VERBOSE") != nullptr) std::fprintf(stderr, "[fuzz corpus] %s\n", e.path().c_str());
    harness(bytes.data(), bytes.size());
    ++n;
  }
  std::printf("[fuzz corpus] %s: %zu inputs replayed\n", name.c_str(), n);
  return n;
}

template <typename Msg>
std::vector<std::uint8_t> withKind(std::uint8_t kind, const Msg& m) {
  std::vector<std::uint8_t> out(1 + static_cast<std::size_t>(m.getEncodedSize()));
  out[0] = kind;
  m.encode(out.data() + 1, 0, m.getEncodedSize());
  return out;
}

void maybeWrite(const std::string& name, const std::vector<std::uint8_t>& bytes) {
  const char* dir = std::getenv("SWARM_FUZZ_WRITE_SEEDS");
  if (dir == nullptr) return;
  fs::create_directories(fs::path(dir) / "lcm_links");
  std::ofstream(fs::path(dir) / "lcm_links" / name, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()),
                                                                            static_cast<std::streamsize>(bytes.size()));
}

}  // namespace

TEST(FuzzCorpus, LcmLinks) { EXPECT_GT(replay("lcm_links", fuzz_lcm_links), 10u); }
TEST(FuzzCorpus, RosAdapters) { EXPECT_GT(replay("ros_adapters", fuzz_ros_adapters), 10u); }
TEST(FuzzCorpus, SystemConfig) { EXPECT_GT(replay("system_config", fuzz_system_config), 5u); }

// Valid messages of the links' own encoders are accepted by the decoders the harness drives, and
// run through the harness (seed files with SWARM_FUZZ_WRITE_SEEDS).
TEST(FuzzCorpus, ValidSeedsReachTheValidation) {
  wire::ImuSample imu;
  imu.stamp_s = 1.0, imu.seq = 3, imu.valid = true;
  imu.accel_body_mps2 = swarm_teleop::core::Vec3(0.1, -0.2, -9.8);
  wire::MocapSample mo;
  mo.stamp_s = 1.0, mo.seq = 4;
  mo.pos_ned_m = swarm_teleop::core::Vec3(1, 2, -1.5);
  l::RotorCommand rc;
  rc.stamp_s = 1.0, rc.seq = 5;
  rc.rotor_force_N = swarm_teleop::core::Vec4::Constant(3.0);
  l::HapticDeviceState hs;
  hs.stamp_s = 1.0, hs.seq = 6;
  const auto a = withKind(0, l::toLcm(imu, UavId(1)));
  const auto b = withKind(1, l::toLcm(mo, UavId(1)));
  const auto c = withKind(2, l::toLcm(rc, UavId(1)));
  const auto d = withKind(3, l::toLcm(hs));
  const auto e = withKind(8, l::toLcm(mo, UavId(1)));  // the mocap receiver
  for (const auto* v : {&a, &b, &c, &d, &e}) fuzz_lcm_links(v->data(), v->size());
  wire::ImuSample si;
  EXPECT_EQ(l::fromLcm(l::toLcm(imu, UavId(1)), UavId(1), wire::ImuLimits{}, &si), swarm_teleop::core::Rejection::kNone);
  wire::MocapSample sm;
  EXPECT_EQ(l::fromLcm(l::toLcm(mo, UavId(1)), UavId(1), wire::MocapLimits{}, &sm), swarm_teleop::core::Rejection::kNone);
  maybeWrite("imu", a), maybeWrite("mocap", b), maybeWrite("rotor", c), maybeWrite("haptic_state", d),
      maybeWrite("mocap_receiver", e);
}
