// Property tests of the inter-VP potential phi^c (eq. 11) and the VP-obstacle potential
// phi^o (eq. 12): analytic gradients against central finite differences of the values,
// minimum at d_des, exact zero at and beyond d, steepness, saturation, parameter errors.
#include "swarm_teleop/core/inter_vp_potential.hpp"
#include "swarm_teleop/core/obstacle_potential.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <functional>
#include <random>

using namespace swarm_teleop::core;

namespace {

Vec3 randomUnit(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Vec3 v;
  do { v = Vec3(n(rng), n(rng), n(rng)); } while (v.norm() < 1e-3);
  return v.normalized();
}

InterVpParams randomInterParams(std::mt19937& rng, double* desired) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  InterVpParams p;
  p.collision_distance_m = 0.2 + 0.8 * u(rng);
  *desired = p.collision_distance_m + 0.3 + 3.0 * u(rng);
  p.separation_distance_m = *desired + 0.3 + 3.0 * u(rng);
  p.stiffness_ps = 0.2 + 5.0 * u(rng);
  p.max_gradient_mps = 2.0 + 30.0 * u(rng);
  return p;
}

std::string errorOf(const std::function<void()>& f) {
  try { f(); } catch (const ParamError& e) { return e.what(); }
  return "";
}

}  // namespace

TEST(InterVpPotential, GradientMatchesFiniteDifferencesOfValue) {
  std::mt19937 rng(12345);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int checked = 0;
  double worst = 0.0;
  for (int c = 0; c < 200; ++c) {
    double d_des = 0.0;
    const InterVpParams prm = randomInterParams(rng, &d_des);
    const InterVpPotential pot(prm, d_des);
    for (int k = 0; k < 25; ++k) {
      // Distances across the whole range, including the saturated linear parts, avoiding a
      // 1e-3 m band around the C^1 kinks r_lo, r_hi where the FD straddles two formulas.
      const double r = 0.05 + (prm.separation_distance_m + 1.0) * u(rng);
      if (std::abs(r - pot.saturationLow_m()) < 1e-3 ||
          std::abs(r - pot.saturationHigh_m()) < 1e-3) continue;
      const Vec3 pj = Vec3(u(rng), u(rng), u(rng)) * 10.0 - Vec3::Constant(5.0);
      const Vec3 pi = pj + r * randomUnit(rng);
      const Vec3 g = pot.gradient(pi - pj);
      const double h = 1e-6;
      Vec3 fd;
      for (int a = 0; a < 3; ++a) {
        Vec3 e = Vec3::Zero();
        e(a) = h;
        fd(a) = (pot.value((pi + e - pj).squaredNorm()) - pot.value((pi - e - pj).squaredNorm())) /
                (2.0 * h);
      }
      // FD error ~ h^2 psi''' + eps psi / h: relative to the local gradient scale.
      const double scale = 1.0 + g.norm() + 1e-3 * std::abs(pot.value(r * r));
      const double err = (fd - g).norm() / scale;
      worst = std::max(worst, err);
      ASSERT_LT(err, 2e-5) << "r=" << r << " d_des=" << d_des << " g=" << g.transpose()
                           << " fd=" << fd.transpose();
      ASSERT_LE(g.norm(), prm.max_gradient_mps * (1.0 + 1e-12));
      ++checked;
    }
  }
  std::printf("phi^c: %d gradient checks, worst scaled FD error %.3g\n", checked, worst);
  EXPECT_GT(checked, 4000);
}

TEST(InterVpPotential, MinimalExactlyAtDesiredDistanceAndMonotoneAround) {
  std::mt19937 rng(777);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int c = 0; c < 500; ++c) {
    double d_des = 0.0;
    const InterVpParams prm = randomInterParams(rng, &d_des);
    const InterVpPotential pot(prm, d_des);
    EXPECT_EQ(pot.valueOfDistance(d_des), 0.0);
    EXPECT_EQ(pot.derivativeOfDistance(d_des), 0.0);
    EXPECT_EQ(pot.gradient(Vec3(d_des, 0, 0)).norm(), 0.0);
    // Strictly below at d_des than at its neighbours; repulsive below, attractive above.
    for (double eps : {1e-4, 1e-2, 0.1}) {
      EXPECT_GT(pot.valueOfDistance(d_des - eps), 0.0);
      EXPECT_GT(pot.valueOfDistance(d_des + eps), 0.0);
    }
    for (int k = 0; k < 20; ++k) {
      const double r1 = d_des * u(rng), r2 = d_des * u(rng);
      const double lo = std::min(r1, r2), hi = std::max(r1, r2);
      if (hi - lo < 1e-9) continue;
      EXPECT_LT(pot.derivativeOfDistance(hi), 0.0);                     // repulsive
      EXPECT_GE(pot.valueOfDistance(lo), pot.valueOfDistance(hi));       // decreasing to d
      EXPECT_GE(-pot.derivativeOfDistance(lo), -pot.derivativeOfDistance(hi) - 1e-12);
      const double s1 = d_des + (prm.separation_distance_m + 1.0 - d_des) * u(rng);
      const double s2 = d_des + (prm.separation_distance_m + 1.0 - d_des) * u(rng);
      const double a = std::min(s1, s2), b = std::max(s1, s2);
      if (b - a < 1e-9) continue;
      EXPECT_GT(pot.derivativeOfDistance(a), 0.0);                      // attractive
      EXPECT_LE(pot.valueOfDistance(a), pot.valueOfDistance(b));
      EXPECT_LE(pot.derivativeOfDistance(a), pot.derivativeOfDistance(b) + 1e-12);
    }
  }
}

TEST(InterVpPotential, SteepTowardCollisionAndSeparationAndSaturated) {
  // Defaults on the square of experiment 1 (sides 2 m, diagonals 2 sqrt 2 m).
  const InterVpParams prm;
  for (double d_des : {2.0, 2.0 * std::sqrt(2.0)}) {
    const InterVpPotential pot(prm, d_des);
    const double a = prm.collision_distance_m, b = prm.separation_distance_m;
    std::printf("phi^c d_des=%.3f: k=%.3f m^2/s, saturated below %.3f m and above %.3f m; "
                "|grad| at d_col+0.3: %.2f, at d_sep-0.3: %.2f m/s\n",
                d_des, pot.gain_m2ps(), pot.saturationLow_m(), pot.saturationHigh_m(),
                -pot.derivativeOfDistance(a + 0.3), pot.derivativeOfDistance(b - 0.3));
    EXPECT_GT(pot.saturationLow_m(), a);
    EXPECT_LT(pot.saturationLow_m(), d_des);
    EXPECT_GT(pot.saturationHigh_m(), d_des);
    EXPECT_LT(pot.saturationHigh_m(), b);
    // Barrier: the (unsaturated) slope grows without bound toward d_col and d_sep: the
    // saturation is reached strictly inside (d_col, d_sep), and the speed it gives exceeds
    // N_t * u_bar = 4 * 1 m/s (experiment 1) so that (13) holds when saturated.
    EXPECT_DOUBLE_EQ(pot.derivativeOfDistance(a + 1e-6), -prm.max_gradient_mps);
    EXPECT_DOUBLE_EQ(pot.derivativeOfDistance(b - 1e-6), prm.max_gradient_mps);
    EXPECT_GT(prm.max_gradient_mps, 4.0 * 1.0);
    // Steepness ratio: the slope near the barriers is much larger than near d_des.
    EXPECT_GT(-pot.derivativeOfDistance(a + 0.2), 20.0 * -pot.derivativeOfDistance(d_des - 0.2));
    EXPECT_GT(pot.derivativeOfDistance(b - 0.2), 5.0 * pot.derivativeOfDistance(d_des + 0.2));
    // Value continuous at the saturation points and consistent with the linear extension.
    for (double rs : {pot.saturationLow_m(), pot.saturationHigh_m()}) {
      EXPECT_NEAR(pot.valueOfDistance(rs - 1e-9), pot.valueOfDistance(rs + 1e-9), 1e-7);
    }
    EXPECT_NEAR(pot.valueOfDistance(0.1) - pot.valueOfDistance(0.2), 0.1 * prm.max_gradient_mps,
                1e-9);
  }
}

TEST(InterVpPotential, GradientExactlyAntisymmetricAndFiniteAtCoincidence) {
  std::mt19937 rng(99);
  const InterVpPotential pot(InterVpParams{}, 2.0);
  std::uniform_real_distribution<double> u(-5.0, 5.0);
  for (int k = 0; k < 10000; ++k) {
    const Vec3 x(u(rng), u(rng), u(rng));
    const Vec3 tie = randomUnit(rng);
    const Vec3 g1 = pot.gradient(x, tie);
    const Vec3 g2 = pot.gradient(-x, -tie);
    ASSERT_TRUE(g1.allFinite());
    ASSERT_EQ(g1, -g2);  // bit-exact: the Proposition 1 sum relies on it
  }
  const Vec3 g0 = pot.gradient(Vec3::Zero(), Vec3::UnitY());
  EXPECT_TRUE(g0.allFinite());
  EXPECT_DOUBLE_EQ(g0.y(), -InterVpParams{}.max_gradient_mps);  // pushes along +tie apart
  EXPECT_TRUE(std::isfinite(pot.value(0.0)));
}

TEST(InterVpPotential, BadParametersNameTheKey) {
  InterVpParams p;
  p.collision_distance_m = -1.0;
  EXPECT_NE(errorOf([&] { p.validate(); }).find("inter_vp.collision_distance_m"), std::string::npos);
  p = InterVpParams{};
  p.separation_distance_m = std::nan("");
  EXPECT_NE(errorOf([&] { p.validate(); }).find("inter_vp.separation_distance_m"), std::string::npos);
  p = InterVpParams{};
  p.separation_distance_m = 0.5;  // < d_col
  EXPECT_NE(errorOf([&] { p.validate(); }).find("inter_vp.separation_distance_m"), std::string::npos);
  p = InterVpParams{};
  p.stiffness_ps = 0.0;
  EXPECT_NE(errorOf([&] { p.validate(); }).find("inter_vp.stiffness_ps"), std::string::npos);
  p = InterVpParams{};
  p.max_gradient_mps = std::numeric_limits<double>::infinity();
  EXPECT_NE(errorOf([&] { p.validate(); }).find("inter_vp.max_gradient_mps"), std::string::npos);
  for (double bad : {0.7, 0.5, 4.0, 5.0, std::nan("")}) {
    EXPECT_NE(errorOf([&] { InterVpPotential(InterVpParams{}, bad); }).find("inter_vp.desired_m"),
              std::string::npos) << bad;
  }
  EXPECT_NO_THROW(InterVpParams{}.validate());
}

TEST(ObstaclePotential, GradientMatchesFiniteDifferencesOfValue) {
  std::mt19937 rng(4242);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int checked = 0;
  double worst = 0.0;
  for (int c = 0; c < 200; ++c) {
    ObstacleParams prm;
    prm.collision_margin_m = 0.1 + 0.5 * u(rng);
    prm.influence_distance_m = prm.collision_margin_m + 0.2 + 2.0 * u(rng);
    prm.gain_m4ps = 0.001 + 0.2 * u(rng);
    prm.max_gradient_mps = 2.0 + 30.0 * u(rng);
    const ObstaclePotential pot(prm);
    for (int k = 0; k < 25; ++k) {
      const double delta = -0.5 + (prm.influence_distance_m + 1.5) * u(rng);
      if (std::abs(delta - pot.saturationDistance_m()) < 1e-3 ||
          std::abs(delta - prm.influence_distance_m) < 1e-3) continue;
      // Radial geometry: VP at p, the obstacle's closest point at p - delta * n.
      const Vec3 n = randomUnit(rng);
      const double h = 1e-6;
      const Vec3 g = pot.gradient(delta, n);
      // phi^o(||p - p^o||) with p^o fixed (outside: delta > 0); the derivative along n equals
      // psi'(delta); check value FD along n and zero transverse component analytically.
      const double fd = (pot.value(delta + h) - pot.value(delta - h)) / (2.0 * h);
      const double scale = 1.0 + g.norm();
      const double err = std::abs(fd - g.dot(n)) / scale;
      worst = std::max(worst, err);
      ASSERT_LT(err, 2e-5) << "delta=" << delta;
      ASSERT_LT((g - g.dot(n) * n).norm(), 1e-12);
      ASSERT_LE(g.norm(), prm.max_gradient_mps * (1.0 + 1e-12));
      ASSERT_LE(pot.derivative(delta), 0.0);
      ++checked;
      // Full 3-D check against a point obstacle (outside only): d/dp of psi(||p - q||).
      if (delta > 0.05) {
        const Vec3 q = Vec3(u(rng), u(rng), u(rng));
        const Vec3 p = q + delta * n;
        Vec3 fd3;
        for (int a = 0; a < 3; ++a) {
          Vec3 e = Vec3::Zero();
          e(a) = h;
          fd3(a) = (pot.value((p + e - q).norm()) - pot.value((p - e - q).norm())) / (2.0 * h);
        }
        ASSERT_LT((fd3 - g).norm() / scale, 2e-5) << "delta=" << delta;
      }
    }
  }
  std::printf("phi^o: %d gradient checks, worst scaled FD error %.3g\n", checked, worst);
  EXPECT_GT(checked, 4000);
}

TEST(ObstaclePotential, ExactlyZeroAtAndBeyondInfluenceDistanceAndC1There) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const ObstacleParams prm;
  const ObstaclePotential pot(prm);
  const double d = prm.influence_distance_m;
  EXPECT_EQ(pot.value(d), 0.0);
  EXPECT_EQ(pot.derivative(d), 0.0);
  EXPECT_EQ(pot.gradient(d, Vec3::UnitX()), Vec3::Zero());
  for (int k = 0; k < 10000; ++k) {
    const double delta = d + 100.0 * u(rng) * u(rng);
    ASSERT_EQ(pot.value(delta), 0.0);
    ASSERT_EQ(pot.derivative(delta), 0.0);
  }
  // C^1 at d: value and slope go to zero continuously from below.
  EXPECT_LT(pot.value(d - 1e-4), 1e-8);
  EXPECT_LT(-pot.derivative(d - 1e-4), 1e-3);
  EXPECT_GT(pot.value(d - 1e-4), 0.0);
  // Monotone repulsive inside (r_c, d): value decreasing, |slope| decreasing with delta.
  for (int k = 0; k < 10000; ++k) {
    const double a = -0.5 + (d + 0.5) * u(rng), b = -0.5 + (d + 0.5) * u(rng);
    const double lo = std::min(a, b), hi = std::max(a, b);
    ASSERT_GE(pot.value(lo), pot.value(hi));
    ASSERT_GE(-pot.derivative(lo), -pot.derivative(hi) - 1e-12);
  }
}

TEST(ObstaclePotential, SteepTowardMarginSaturatedAndLinearInside) {
  const ObstacleParams prm;
  const ObstaclePotential pot(prm);
  const double rc = prm.collision_margin_m;
  std::printf("phi^o defaults: d=%.2f r_c=%.2f k=%.3f: |grad| %.2f / %.2f / %.2f m/s at "
              "r_c+0.4/0.3/0.2, saturated (%.1f m/s) below delta_sat=%.3f m\n",
              prm.influence_distance_m, rc, prm.gain_m4ps, -pot.derivative(rc + 0.4),
              -pot.derivative(rc + 0.3), -pot.derivative(rc + 0.2), prm.max_gradient_mps,
              pot.saturationDistance_m());
  EXPECT_GT(pot.saturationDistance_m(), rc);
  EXPECT_LT(pot.saturationDistance_m(), prm.influence_distance_m);
  EXPECT_GT(-pot.derivative(rc + 0.2), 10.0 * -pot.derivative(rc + 0.5));
  // A VP driven at 1 m/s toward an obstacle stops well outside the margin.
  EXPECT_GT(-pot.derivative(rc + 0.25), 1.0);
  // Saturated and linear at and inside the margin and inside the obstacle (delta < 0).
  for (double delta : {rc, 0.1, 0.0, -0.3, -5.0}) {
    EXPECT_EQ(pot.derivative(delta), -prm.max_gradient_mps);
    EXPECT_NEAR(pot.value(delta), pot.value(pot.saturationDistance_m()) +
                                      prm.max_gradient_mps * (pot.saturationDistance_m() - delta),
                1e-9);
  }
  EXPECT_NEAR(pot.value(pot.saturationDistance_m() - 1e-9),
              pot.value(pot.saturationDistance_m() + 1e-9), 1e-7);
}

TEST(ObstaclePotential, BadParametersNameTheKey) {
  ObstacleParams p;
  p.influence_distance_m = 0.0;
  EXPECT_NE(errorOf([&] { ObstaclePotential pot(p); }).find("obstacle_potential.influence_distance_m"),
            std::string::npos);
  p = ObstacleParams{};
  p.collision_margin_m = 2.0;  // > d
  EXPECT_NE(errorOf([&] { p.validate(); }).find("obstacle_potential.collision_margin_m"),
            std::string::npos);
  p = ObstacleParams{};
  p.gain_m4ps = std::nan("");
  EXPECT_NE(errorOf([&] { p.validate(); }).find("obstacle_potential.gain_m4ps"), std::string::npos);
  p = ObstacleParams{};
  p.max_gradient_mps = -3.0;
  EXPECT_NE(errorOf([&] { p.validate(); }).find("obstacle_potential.max_gradient_mps"),
            std::string::npos);
}
