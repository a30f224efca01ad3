// LCM hardware links: the conversions between the links' structs and the LCM messages, their
// validation, and the decoding of untrusted payloads. The channels, the URLs, the preflight, the
// inbox, the pool of instances: test_channels, test_lcm_urls, test_preflight, test_inbox,
// test_lcm_links_pool; the pacer and the SimBridge: test_lcm_bridge.cpp.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "swarm_teleop/links/lcm_conversions.hpp"

using swarm_teleop::core::UavId;

namespace st = swarm_teleop;
namespace ll = swarm_teleop::links;
namespace wire = swarm_teleop::wire;
namespace msg = swarm_teleop_lcm;
using st::core::Rejection;
using st::core::Vec3;
using st::core::Vec4;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

template <typename Msg>
Msg wireRoundTrip(const Msg& m) {
  std::vector<unsigned char> buf(static_cast<std::size_t>(m.getEncodedSize()));
  EXPECT_EQ(m.encode(buf.data(), 0, static_cast<int>(buf.size())), static_cast<int>(buf.size()));
  Msg out;
  EXPECT_TRUE(ll::decodeLcm(buf.data(), static_cast<std::uint32_t>(buf.size()), &out));
  return out;
}

Vec3 randVec(std::mt19937_64& rng, double a) {
  std::uniform_real_distribution<double> u(-a, a);
  return Vec3(u(rng), u(rng), u(rng));
}

}  // namespace

// ---------------------------------------------------------------- conversions

TEST(LcmConversions, ImuRoundTripThroughTheWireIsExact) {
  std::mt19937_64 rng(11);
  const wire::ImuLimits lim;
  int n = 0;
  for (int k = 0; k < 2000; ++k) {
    st::wire::ImuSample s;
    s.stamp_s = 1e-6 * static_cast<double>(rng() % 4000000000ULL);  // whole microseconds
    s.accel_body_mps2 = randVec(rng, lim.accel_range_mps2);
    s.gyro_body_rps = randVec(rng, lim.gyro_range_rps);
    s.accel_saturated = (rng() & 1) != 0;
    s.gyro_saturated = (rng() & 1) != 0;
    s.valid = (rng() & 1) != 0;
    s.seq = 1 + rng() % 1000000;
    const int id = 1 + static_cast<int>(rng() % 64);
    const msg::imu_t m = wireRoundTrip(ll::toLcm(s, UavId(id)));
    st::wire::ImuSample back;
    ASSERT_EQ(ll::fromLcm(m, UavId(id), lim, &back), Rejection::kNone);
    EXPECT_NEAR(back.stamp_s, s.stamp_s, 1e-9);
    EXPECT_EQ(back.accel_body_mps2, s.accel_body_mps2);
    EXPECT_EQ(back.gyro_body_rps, s.gyro_body_rps);
    EXPECT_EQ(back.accel_saturated, s.accel_saturated);
    EXPECT_EQ(back.gyro_saturated, s.gyro_saturated);
    EXPECT_EQ(back.valid, s.valid);
    EXPECT_EQ(back.seq, s.seq);
    ++n;
  }
  std::printf("imu round trips: %d exact\n", n);
}

TEST(LcmConversions, MocapHapticAndRotorRoundTrips) {
  std::mt19937_64 rng(12);
  for (int k = 0; k < 1000; ++k) {
    st::wire::MocapSample s;
    s.stamp_s = 1e-6 * static_cast<double>(rng() % 100000000ULL);
    s.pos_ned_m = randVec(rng, 100.0);
    s.rpy_rad = randVec(rng, 3.0);
    s.seq = 1 + rng() % 1000;
    st::wire::MocapSample ms;
    ASSERT_EQ(ll::fromLcm(wireRoundTrip(ll::toLcm(s, UavId(3))), UavId(3), wire::MocapLimits{}, &ms), Rejection::kNone);
    EXPECT_EQ(ms.pos_ned_m, s.pos_ned_m);
    EXPECT_EQ(ms.rpy_rad, s.rpy_rad);
    EXPECT_NEAR(ms.stamp_s, s.stamp_s, 1e-9);

    ll::HapticDeviceState h;
    h.stamp_s = 1e-6 * static_cast<double>(rng() % 100000000ULL);
    h.q_m = randVec(rng, 0.06);
    h.qdot_mps = randVec(rng, 1.0);
    h.human_force_N = randVec(rng, 20.0);
    h.applied_force_N = randVec(rng, 10.0);
    h.hand_on = (rng() & 1u) != 0;
    h.seq = 1 + rng() % 1000;
    ll::HapticDeviceState hs;
    ASSERT_EQ(ll::fromLcm(wireRoundTrip(ll::toLcm(h)), ll::HapticStateLimits{}, &hs), Rejection::kNone);
    EXPECT_EQ(hs.q_m, h.q_m);
    EXPECT_EQ(hs.qdot_mps, h.qdot_mps);
    EXPECT_EQ(hs.human_force_N, h.human_force_N);
    EXPECT_EQ(hs.applied_force_N, h.applied_force_N);
    EXPECT_EQ(hs.hand_on, h.hand_on);
    EXPECT_EQ(hs.seq, h.seq);

    ll::RotorCommand c;
    c.stamp_s = h.stamp_s;
    std::uniform_real_distribution<double> u(0.0, 9.0);
    c.rotor_force_N = Vec4(u(rng), u(rng), u(rng), u(rng));
    c.seq = h.seq;
    ll::RotorCommand cs;
    ASSERT_EQ(ll::fromLcm(wireRoundTrip(ll::toLcm(c, UavId(2))), UavId(2), ll::RotorLimits{}, &cs), Rejection::kNone);
    EXPECT_EQ(cs.rotor_force_N, c.rotor_force_N);

    ll::HapticForceCommand f;
    f.force_N = randVec(rng, 100.0);
    f.seq = h.seq;
    ll::HapticForceCommand fs;
    ASSERT_EQ(ll::fromLcm(wireRoundTrip(ll::toLcm(f)), ll::HapticForceLimits{}, &fs), Rejection::kNone);
    EXPECT_EQ(fs.force_N, f.force_N);
  }
}

TEST(LcmConversions, UtimeRounding) {
  EXPECT_EQ(ll::toUtime(0.0), 0);
  EXPECT_EQ(ll::toUtime(1.0), 1000000);
  EXPECT_EQ(ll::toUtime(0.0004), 400);        // 1 / 2500 s, not exact in binary
  EXPECT_EQ(ll::toUtime(12.3456785), 12345679);  // nearest
  EXPECT_EQ(ll::toUtime(-1.0), 0);
  EXPECT_EQ(ll::toUtime(kNaN), 0);
  EXPECT_DOUBLE_EQ(ll::fromUtime(2500000), 2.5);
}

// Every field of every inbound type: NaN and Inf are kNonFinite, the output is untouched.
TEST(LcmValidation, NonFiniteAnywhereIsRejectedAndNothingIsWritten) {
  int cases = 0;
  for (double bad : {kNaN, kInf, -kInf}) {
    for (int f = 0; f < 6; ++f) {
      msg::imu_t m = ll::toLcm(st::wire::ImuSample{}, UavId(1));
      m.seq = 1;
      (f < 3 ? m.accel_body_mps2[f] : m.gyro_body_rps[f - 3]) = bad;
      st::wire::ImuSample out;
      out.seq = 777;
      EXPECT_EQ(ll::fromLcm(m, UavId(1), wire::ImuLimits{}, &out), Rejection::kNonFinite);
      EXPECT_EQ(out.seq, 777u);
      ++cases;
    }
    for (int f = 0; f < 6; ++f) {
      msg::mocap_t m{};
      m.uav_id = 1;
      m.seq = 1;
      (f < 3 ? m.pos_ned_m[f] : m.rpy_rad[f - 3]) = bad;
      st::wire::MocapSample out;
      out.seq = 777;
      EXPECT_EQ(ll::fromLcm(m, UavId(1), wire::MocapLimits{}, &out), Rejection::kNonFinite);
      EXPECT_EQ(out.seq, 777u);
      ++cases;
    }
    for (int f = 0; f < 4; ++f) {
      msg::rotor_command_t m{};
      m.uav_id = 1;
      m.seq = 1;
      m.rotor_force_N[f] = bad;
      ll::RotorCommand out;
      out.seq = 777;
      EXPECT_EQ(ll::fromLcm(m, UavId(1), ll::RotorLimits{}, &out), Rejection::kNonFinite);
      EXPECT_EQ(out.seq, 777u);
      ++cases;
    }
    for (int f = 0; f < 12; ++f) {
      msg::haptic_state_t m{};
      m.seq = 1;
      double* fields[4] = {m.q_m, m.qdot_mps, m.human_force_N, m.applied_force_N};
      fields[f / 3][f % 3] = bad;
      ll::HapticDeviceState out;
      out.seq = 777;
      EXPECT_EQ(ll::fromLcm(m, ll::HapticStateLimits{}, &out), Rejection::kNonFinite);
      EXPECT_EQ(out.seq, 777u);
      ++cases;
    }
    for (int f = 0; f < 3; ++f) {
      msg::haptic_force_t m{};
      m.seq = 1;
      m.force_N[f] = bad;
      ll::HapticForceCommand out;
      out.seq = 777;
      EXPECT_EQ(ll::fromLcm(m, ll::HapticForceLimits{}, &out), Rejection::kNonFinite);
      EXPECT_EQ(out.seq, 777u);
      ++cases;
    }
  }
  std::printf("non-finite cases rejected: %d\n", cases);
}

TEST(LcmValidation, WrongUavIdSeqAndFlagsAreMalformed) {
  msg::imu_t imu = ll::toLcm(st::wire::ImuSample{}, UavId(2));
  imu.seq = 5;
  st::wire::ImuSample s;
  EXPECT_EQ(ll::fromLcm(imu, UavId(2), wire::ImuLimits{}, &s), Rejection::kNone);
  EXPECT_EQ(ll::fromLcm(imu, UavId(1), wire::ImuLimits{}, &s), Rejection::kMalformed);
  imu.flags = 8;  // unknown bit
  EXPECT_EQ(ll::fromLcm(imu, UavId(2), wire::ImuLimits{}, &s), Rejection::kMalformed);
  imu.flags = 0;
  imu.seq = 0;
  EXPECT_EQ(ll::fromLcm(imu, UavId(2), wire::ImuLimits{}, &s), Rejection::kMalformed);

  msg::rotor_command_t rc{};
  rc.uav_id = 3;
  rc.seq = 1;
  ll::RotorCommand c;
  EXPECT_EQ(ll::fromLcm(rc, UavId(3), ll::RotorLimits{}, &c), Rejection::kNone);
  EXPECT_EQ(ll::fromLcm(rc, UavId(4), ll::RotorLimits{}, &c), Rejection::kMalformed);
  rc.uav_id = 0;
  EXPECT_EQ(ll::fromLcm(rc, UavId(0 + 1), ll::RotorLimits{}, &c), Rejection::kMalformed);

  msg::mocap_t mc{};
  mc.uav_id = 7;
  mc.seq = 1;
  st::wire::MocapSample ms;
  EXPECT_EQ(ll::fromLcm(mc, UavId(6), wire::MocapLimits{}, &ms), Rejection::kMalformed);

  // A payload of another type (fingerprint mismatch) or a truncated one does not decode.
  msg::haptic_force_t hf{};
  hf.seq = 1;
  std::vector<unsigned char> buf(static_cast<std::size_t>(hf.getEncodedSize()));
  hf.encode(buf.data(), 0, static_cast<int>(buf.size()));
  msg::rotor_command_t wrong;
  EXPECT_FALSE(ll::decodeLcm(buf.data(), static_cast<std::uint32_t>(buf.size()), &wrong));
  msg::haptic_force_t trunc;
  EXPECT_FALSE(ll::decodeLcm(buf.data(), static_cast<std::uint32_t>(buf.size() - 1), &trunc));
}

TEST(LcmValidation, RangesAtTheirEdges) {
  const wire::ImuLimits il;
  msg::imu_t imu = ll::toLcm(st::wire::ImuSample{}, UavId(1));
  imu.seq = 1;
  st::wire::ImuSample s;
  imu.accel_body_mps2[2] = -(il.accel_range_mps2 + il.accel_resolution_mps2);
  EXPECT_EQ(ll::fromLcm(imu, UavId(1), il, &s), Rejection::kNone);
  imu.accel_body_mps2[2] = std::nextafter(imu.accel_body_mps2[2], -1e9);
  EXPECT_EQ(ll::fromLcm(imu, UavId(1), il, &s), Rejection::kOutOfRange);
  imu.accel_body_mps2[2] = 0.0;
  imu.gyro_body_rps[0] = il.gyro_range_rps + 1.01 * il.gyro_resolution_rps;
  EXPECT_EQ(ll::fromLcm(imu, UavId(1), il, &s), Rejection::kOutOfRange);
  imu.gyro_body_rps[0] = 0.0;
  imu.utime = -1;
  EXPECT_EQ(ll::fromLcm(imu, UavId(1), il, &s), Rejection::kOutOfRange);

  // Rotor forces: within the tolerance accepted and clamped; beyond it rejected.
  st::core::QuadrotorParams qp;
  const ll::RotorLimits rl = ll::RotorLimits::from(qp);
  msg::rotor_command_t rc{};
  rc.uav_id = 1;
  rc.seq = 1;
  ll::RotorCommand c;
  rc.rotor_force_N[0] = qp.rotor_force_max_N + 0.5 * rl.tolerance_N;
  rc.rotor_force_N[1] = -0.5 * rl.tolerance_N;
  ASSERT_EQ(ll::fromLcm(rc, UavId(1), rl, &c), Rejection::kNone);
  EXPECT_EQ(c.rotor_force_N(0), qp.rotor_force_max_N);
  EXPECT_EQ(c.rotor_force_N(1), qp.rotor_force_min_N);
  rc.rotor_force_N[2] = qp.rotor_force_max_N + 2.0 * rl.tolerance_N;
  EXPECT_EQ(ll::fromLcm(rc, UavId(1), rl, &c), Rejection::kOutOfRange);
  rc.rotor_force_N[2] = -1.0;
  EXPECT_EQ(ll::fromLcm(rc, UavId(1), rl, &c), Rejection::kOutOfRange);

  msg::haptic_force_t hf{};
  hf.seq = 1;
  ll::HapticForceCommand f;
  hf.force_N[1] = 100.0;
  EXPECT_EQ(ll::fromLcm(hf, ll::HapticForceLimits{}, &f), Rejection::kNone);
  hf.force_N[1] = -100.001;
  EXPECT_EQ(ll::fromLcm(hf, ll::HapticForceLimits{}, &f), Rejection::kOutOfRange);

  msg::haptic_state_t hs{};
  hs.seq = 1;
  ll::HapticDeviceState d;
  hs.q_m[0] = 1.5;
  EXPECT_EQ(ll::fromLcm(hs, ll::HapticStateLimits{}, &d), Rejection::kOutOfRange);
  hs.q_m[0] = 0.0;
  hs.hand_on = 2;  // the presence bit is 0 or 1
  EXPECT_EQ(ll::fromLcm(hs, ll::HapticStateLimits{}, &d), Rejection::kMalformed);
  hs.hand_on = 1;
  EXPECT_EQ(ll::fromLcm(hs, ll::HapticStateLimits{}, &d), Rejection::kNone);
  EXPECT_TRUE(d.hand_on);

  msg::mocap_t mc{};
  mc.uav_id = 1;
  mc.seq = 1;
  st::wire::MocapSample ms;
  mc.rpy_rad[2] = 7.0;
  EXPECT_EQ(ll::fromLcm(mc, UavId(1), wire::MocapLimits{}, &ms), Rejection::kOutOfRange);
  mc.rpy_rad[2] = 0.0;
  mc.pos_ned_m[0] = 2e4;
  EXPECT_EQ(ll::fromLcm(mc, UavId(1), wire::MocapLimits{}, &ms), Rejection::kOutOfRange);
}

// ---------------------------------------------------------------- decoding

// A string length field of 0 or below made lcm-gen's decoder throw (std::string::assign with
// length - 1): decodeLcm must call that malformed, leave the message as it was, and never throw.
TEST(LcmValidation, BadStringLengthIsMalformedNotAThrow) {
  st::links::LockstepReport r;
  r.name = "vp_node";
  r.seq = 1;
  const swarm_teleop_lcm::lockstep_ack_t good = st::links::toLcm(r);
  std::vector<std::uint8_t> buf(static_cast<std::size_t>(good.getEncodedSize()));
  ASSERT_EQ(good.encode(buf.data(), 0, static_cast<int>(buf.size())), static_cast<int>(buf.size()));
  for (std::int32_t len : {0, -1, -100000, std::numeric_limits<std::int32_t>::min()}) {
    std::vector<std::uint8_t> bad = buf;
    for (int k = 0; k < 4; ++k) bad[8 + k] = static_cast<std::uint8_t>(static_cast<std::uint32_t>(len) >> (24 - 8 * k));  // after the 8-byte hash, big-endian
    swarm_teleop_lcm::lockstep_ack_t m = good;
    bool ok = true;
    EXPECT_NO_THROW(ok = st::links::decodeLcm(bad.data(), static_cast<std::uint32_t>(bad.size()), &m)) << "length " << len;
    EXPECT_FALSE(ok) << "length " << len;
    EXPECT_EQ(m.name, "vp_node");  // untouched
  }
  swarm_teleop_lcm::lockstep_ack_t m;
  EXPECT_TRUE(st::links::decodeLcm(buf.data(), static_cast<std::uint32_t>(buf.size()), &m));
  EXPECT_EQ(m.name, "vp_node");
}
