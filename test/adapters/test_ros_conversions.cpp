// The one conversion place: NED/FRD (core) <-> ENU/FLU (ROS). Properties, not examples:
// round trips are exact, the rotation conversion agrees with the vector conversions, the
// roll/pitch/yaw shortcut agrees with the rotation matrices, and bad messages are rejected
// without touching the output.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "core/test_support.hpp"
#include "swarm_teleop/adapters/frames.hpp"
#include "swarm_teleop/adapters/ros_conversions.hpp"
#include "swarm_teleop/core/rotation.hpp"

using swarm_teleop::core::UavId;

namespace {

using namespace swarm_teleop;
using core::Mat3;
using core::Rejection;
using core::Vec3;
using core::testing::randomVec3;

Vec3 randomRpy(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  return Vec3(3.0 * u(rng), 1.5 * u(rng), 3.1 * u(rng));
}

TEST(Frames, VectorConversionsAreInvolutionsAndMatchTheMatrices) {
  std::mt19937 rng(1);
  for (int k = 0; k < 1000; ++k) {
    const Vec3 v = randomVec3(rng, 10.0);
    EXPECT_EQ(adapters::enuToNed(adapters::nedToEnu(v)), v);
    EXPECT_EQ(adapters::fluToFrd(adapters::frdToFlu(v)), v);
    EXPECT_LT((adapters::nedToEnu(v) - adapters::nedEnuSwap() * v).norm(), 1e-15);
  }
  EXPECT_EQ(adapters::nedToEnu(Vec3(1, 0, 0)), Vec3(0, 1, 0));   // North -> ENU y
  EXPECT_EQ(adapters::nedToEnu(Vec3(0, 0, -1)), Vec3(0, 0, 1));  // Up stays up
}

TEST(Frames, RotationConversionMapsBodyVectorsConsistently) {
  std::mt19937 rng(2);
  double worst_vec = 0, worst_rpy = 0;
  for (int k = 0; k < 2000; ++k) {
    const Vec3 rpy = randomRpy(rng);
    const Mat3 R_ned = core::rotationFromEuler(rpy);
    const Mat3 R_enu = adapters::rotationNedFrdToEnuFlu(R_ned);
    EXPECT_LT((R_enu.transpose() * R_enu - Mat3::Identity()).norm(), 1e-12);
    EXPECT_NEAR(R_enu.determinant(), 1.0, 1e-12);
    // A body vector seen in the world is the same physical vector in either convention.
    const Vec3 b = randomVec3(rng, 3.0);
    worst_vec = std::max(worst_vec, (R_enu * adapters::frdToFlu(b) - adapters::nedToEnu(R_ned * b)).norm());
    // The rpy shortcut equals the matrix conversion.
    const Vec3 rpy_enu = adapters::rpyNedToEnu(rpy);
    const Mat3 R_from_rpy = core::rotationFromEuler(rpy_enu);
    worst_rpy = std::max(worst_rpy, (R_from_rpy - R_enu).norm());
    EXPECT_LT((adapters::rotationEnuFluToNedFrd(R_enu) - R_ned).norm(), 1e-12);
  }
  std::printf("[frames] worst body-vector mismatch %.2e, worst rpy-vs-matrix %.2e\n", worst_vec, worst_rpy);
  EXPECT_LT(worst_vec, 1e-12);
  EXPECT_LT(worst_rpy, 1e-12);
  // Level, heading North in NED = level, yaw +90 deg in ENU.
  EXPECT_NEAR(adapters::rpyNedToEnu(Vec3::Zero()).z(), core::kPi / 2, 1e-15);
}

TEST(RosConversions, RoundTripsAreExactToRounding) {
  std::mt19937 rng(3);
  for (int k = 0; k < 500; ++k) {
    core::VpState vp;
    vp.p_ned_m = randomVec3(rng, 20);
    vp.dp_ned_mps = randomVec3(rng, 3);
    vp.ddp_ned_mps2 = randomVec3(rng, 5);
    core::PositionReference ref;
    ASSERT_EQ(adapters::fromMsg(adapters::toMsg(vp, UavId(3), k + 1, ros::Time(1.5)), &ref), Rejection::kNone);
    EXPECT_EQ(ref.p_ned_m, vp.p_ned_m);
    EXPECT_EQ(ref.dp_ned_mps, vp.dp_ned_mps);
    EXPECT_EQ(ref.ddp_ned_mps2, vp.ddp_ned_mps2);

    core::AttitudeSetpoint sp{5.0 + k * 0.01, 0.3 * std::sin(k), 0.3 * std::cos(k), 2.0 * std::sin(0.3 * k)};
    core::AttitudeSetpoint back;
    bool motors = false;
    ASSERT_EQ(adapters::fromMsg(adapters::toMsg(sp, true, ros::Time(2.0)), &back, &motors), Rejection::kNone);
    EXPECT_TRUE(motors);
    EXPECT_DOUBLE_EQ(back.thrust_N, sp.thrust_N);
    EXPECT_NEAR(back.roll_rad, sp.roll_rad, 1e-12);
    EXPECT_NEAR(back.pitch_rad, sp.pitch_rad, 1e-12);
    EXPECT_NEAR(core::wrapAngle(back.yaw_rad - sp.yaw_rad), 0.0, 1e-12);

    const Vec3 rpy = randomRpy(rng);
    const Vec3 x = randomVec3(rng, 20), v = randomVec3(rng, 3);
    core::UavState st;
    ASSERT_EQ(adapters::fromOdometry(adapters::toOdometry(x, v, core::rotationFromEuler(rpy), UavId(2), ros::Time(3.0)), &st),
              Rejection::kNone);
    EXPECT_LT((st.pos_ned_m - x).norm(), 1e-12);
    EXPECT_LT((st.vel_ned_mps - v).norm(), 1e-12);
    EXPECT_LT((core::rotationFromEuler(Vec3(st.roll_rad, st.pitch_rad, st.yaw_rad)) -
               core::rotationFromEuler(rpy)).norm(), 1e-9);

    core::HapticFeedbackSample y{UavId(2), static_cast<std::uint64_t>(k + 1), randomVec3(rng, 2), randomVec3(rng, 1)}, yb;
    ASSERT_EQ(adapters::fromMsg(adapters::toMsg(y, ros::Time(4.0)), 4, &yb), Rejection::kNone);
    EXPECT_EQ(yb.vel_ned_mps, y.vel_ned_mps);
    EXPECT_EQ(yb.obstacle_ned_mps, y.obstacle_ned_mps);
    EXPECT_EQ(yb.seq, y.seq);
  }
}

TEST(RosConversions, BadMessagesAreRejectedAndChangeNothing) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  core::PositionReference ref;
  ref.p_ned_m = Vec3(1, 2, 3);
  swarm_teleop::VpState vm = adapters::toMsg(core::VpState{}, UavId(1), 1, ros::Time(1));
  vm.acceleration.y = nan;
  EXPECT_EQ(adapters::fromMsg(vm, &ref), Rejection::kNonFinite);
  EXPECT_EQ(ref.p_ned_m, Vec3(1, 2, 3));

  swarm_teleop::AttitudeSetpoint am = adapters::toMsg(core::AttitudeSetpoint{10, 0, 0, 0}, true, ros::Time(1));
  am.roll_rad = std::numeric_limits<double>::infinity();
  core::AttitudeSetpoint sp{1, 2, 3, 4};
  bool motors = false;
  EXPECT_EQ(adapters::fromMsg(am, &sp, &motors), Rejection::kNonFinite);
  EXPECT_EQ(sp.thrust_N, 1.0);

  core::HapticFeedbackSample y{UavId(1), 1, Vec3::Zero(), Vec3::Zero()}, out{};
  swarm_teleop::HapticFeedback hm = adapters::toMsg(y, ros::Time(1));
  hm.id = 9;
  EXPECT_EQ(adapters::fromMsg(hm, 4, &out), Rejection::kMalformed);
  for (std::uint32_t id : {0u, 0x80000001u, 0xFFFFFFFFu}) {  // 2^31 + 1 cast to int is negative: must not pass
    hm.id = id;
    EXPECT_EQ(adapters::fromMsg(hm, 4, &out), Rejection::kMalformed) << "id " << id;
    EXPECT_EQ(out.id.value(), 0);
  }
  hm.id = 1;
  hm.seq = 0;
  EXPECT_EQ(adapters::fromMsg(hm, 4, &out), Rejection::kMalformed);

  nav_msgs::Odometry om = adapters::toOdometry(Vec3::Zero(), Vec3::Zero(), Mat3::Identity(), UavId(1), ros::Time(1));
  om.pose.pose.orientation.w = om.pose.pose.orientation.x = om.pose.pose.orientation.y = om.pose.pose.orientation.z = 0.0;
  core::UavState st;
  EXPECT_EQ(adapters::fromOdometry(om, &st), Rejection::kMalformed);
}

}  // namespace
