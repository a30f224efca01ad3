// Tests of the shared core vocabulary: parameter validation messages and input counters.
#include <gtest/gtest.h>

#include <limits>

#include "swarm_teleop/core/common.hpp"

using namespace swarm_teleop::core;

TEST(Common, RequireInRangeNamesKeyValueAndRange) {
  try {
    requireInRange("position.kp_p", -1.0, 0.0, 100.0);
    FAIL() << "expected ParamError";
  } catch (const ParamError& e) {
    const std::string w = e.what();
    EXPECT_NE(w.find("position.kp_p"), std::string::npos) << w;
    EXPECT_NE(w.find("-1"), std::string::npos) << w;
    EXPECT_NE(w.find("[0, 100]"), std::string::npos) << w;
  }
  EXPECT_NO_THROW(requireInRange("k", 0.0, 0.0, 100.0));
  EXPECT_NO_THROW(requireInRange("k", 100.0, 0.0, 100.0));
}

TEST(Common, NonFiniteParametersAreRejected) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_THROW(requireInRange("a", nan, -1, 1), ParamError);
  EXPECT_THROW(requireInRange("a", inf, -1e300, inf), ParamError);
  EXPECT_THROW(requireAbove("b", nan, 0.0), ParamError);
  EXPECT_THROW(requireAbove("b", 0.0, 0.0), ParamError);  // strictly above
  EXPECT_NO_THROW(requireAbove("b", 1e-9, 0.0));
  Vec3 v(1.0, nan, 0.0);
  try {
    requireAllInRange("pspm.K", v, 0.0, 10.0);
    FAIL();
  } catch (const ParamError& e) {
    EXPECT_NE(std::string(e.what()).find("pspm.K[1]"), std::string::npos) << e.what();
  }
}

TEST(Common, InputHealthCountsEachReason) {
  InputHealth h;
  h.count(Rejection::kNone);
  h.count(Rejection::kNonFinite);
  h.count(Rejection::kNonFinite);
  h.count(Rejection::kOutOfRange);
  h.count(Rejection::kStale);
  h.count(Rejection::kMalformed);
  EXPECT_EQ(h.accepted, 1u);
  EXPECT_EQ(h.non_finite, 2u);
  EXPECT_EQ(h.rejected(), 5u);
  EXPECT_EQ(h.last, Rejection::kMalformed);
  EXPECT_STREQ(toString(Rejection::kStale), "stale");
}

TEST(Common, ClampNormKeepsDirection) {
  const Vec3 v(3.0, 4.0, 0.0);
  const Vec3 c = clampNorm(v, 1.0);
  EXPECT_NEAR(c.norm(), 1.0, 1e-15);
  EXPECT_NEAR(c.x() / c.y(), 0.75, 1e-15);
  EXPECT_EQ(clampNorm(v, 10.0), v);
  EXPECT_EQ(clampNorm(Vec3::Zero(), 0.0), Vec3::Zero());
}
