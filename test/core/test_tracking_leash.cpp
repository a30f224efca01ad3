// The leash of u^t (core/tracking_leash.hpp): untouched below e_0 (bit for bit), the component away
// from the UAV scaled by a smoothstep to zero at e_1, the rest kept, never larger than u^t, zero
// without a fresh UAV state; parameters naming the key.
#include "swarm_teleop/core/tracking_leash.hpp"

#include <gtest/gtest.h>

#include "core/test_support.hpp"

#include <cmath>
#include <functional>
#include <random>

using namespace swarm_teleop::core;

using swarm_teleop::core::testing::randomVec3;

TEST(TrackingLeash, UntouchedWithinTheFreeRadius) {
  const TrackingLeash leash;
  std::mt19937 rng(1);
  for (int k = 0; k < 10000; ++k) {
    const Vec3 x = randomVec3(rng, 5.0);
    Vec3 e = randomVec3(rng, 1.0);
    e *= leash.params().free_m * std::uniform_real_distribution<double>(0.0, 1.0)(rng) / std::max(1e-9, e.norm());
    const Vec3 ut = randomVec3(rng, 2.0);
    ASSERT_EQ(leash.apply(ut, x + e, x), ut) << "case " << k;
  }
}

TEST(TrackingLeash, TheAwayComponentYieldsAndTheRestIsKept) {
  const TrackingLeash leash;
  const TrackingLeashParams& p = leash.params();
  std::mt19937 rng(2);
  for (int k = 0; k < 20000; ++k) {
    const Vec3 x = randomVec3(rng, 5.0);
    const Vec3 dir = randomVec3(rng, 1.0).normalized();
    const double err = std::uniform_real_distribution<double>(0.0, 2.0 * p.stop_m)(rng);
    const Vec3 vp = x + err * dir;
    const Vec3 ut = randomVec3(rng, 2.0);
    const Vec3 out = leash.apply(ut, vp, x);
    ASSERT_LE(out.norm(), ut.norm() + 1e-12);
    const double away_in = ut.dot(dir), away_out = out.dot(dir);
    const Vec3 across_in = ut - away_in * dir, across_out = out - away_out * dir;
    ASSERT_LT((across_in - across_out).norm(), 1e-12) << "the part across the error is kept";
    if (away_in <= 0.0 || err <= p.free_m) {
      ASSERT_NEAR(away_out, away_in, 1e-12) << "toward the UAV, or within e_0: kept";
    } else {
      ASSERT_NEAR(away_out, leash.sigma(err) * away_in, 1e-12);
      if (err >= p.stop_m) {
        ASSERT_NEAR(away_out, 0.0, 1e-12) << "beyond e_1 nothing drags the VP away";
      }
    }
  }
  // sigma: 1 at e_0, 0 at e_1, monotone, C^1 (zero slope at both ends).
  EXPECT_EQ(leash.sigma(p.free_m), 1.0);
  EXPECT_EQ(leash.sigma(p.stop_m), 0.0);
  double last = 1.0;
  for (double e = p.free_m; e <= p.stop_m; e += 1e-4) {
    ASSERT_LE(leash.sigma(e), last + 1e-15);
    last = leash.sigma(e);
  }
  const double h = 1e-7;
  EXPECT_LT(std::abs(leash.sigma(p.free_m + h) - 1.0) / h, 1e-3);
  EXPECT_LT(std::abs(leash.sigma(p.stop_m - h)) / h, 1e-3);
}

TEST(TrackingLeash, OffIsEquation14AsItIs) {
  TrackingLeashParams off;
  off.enabled = false;  // eq. (14) as the paper has it
  const TrackingLeash paper(off);
  EXPECT_EQ(paper.apply(Vec3(1, 2, 3), Vec3(5, 0, 0), Vec3::Zero()), Vec3(1, 2, 3));
  const TrackingLeash leash;
  EXPECT_EQ(leash.apply(Vec3(1, 0, 0), Vec3(5, 0, 0), Vec3::Zero()), Vec3::Zero()) << "5 m behind: nothing away";
  EXPECT_EQ(leash.sigma(std::nan("")), 0.0);
}

TEST(TrackingLeash, BadParametersNameTheKey) {
  auto msg = [](const std::function<void(TrackingLeashParams&)>& edit) {
    TrackingLeashParams p;
    edit(p);
    try {
      TrackingLeash l(p);
    } catch (const ParamError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(msg([](TrackingLeashParams& p) { p.free_m = 0.0; }).find("vp.leash_free_m"), std::string::npos);
  EXPECT_NE(msg([](TrackingLeashParams& p) { p.stop_m = std::nan(""); }).find("vp.leash_stop_m"), std::string::npos);
  EXPECT_NE(msg([](TrackingLeashParams& p) { p.free_m = 0.5; }).find("must be < vp.leash_stop_m"), std::string::npos);
  EXPECT_EQ(msg([](TrackingLeashParams&) {}), "");
}
