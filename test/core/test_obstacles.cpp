// Closest points p^o of eq. (12) for every obstacle shape: for random shapes and random points
// (outside and inside) the returned point lies on the surface, the signed distance equals
// +-||p - closest||, the outward normal is unit and consistent, and brute-force sampling of
// the surface finds no closer point.
#include "swarm_teleop/core/obstacles.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <functional>
#include <random>

using namespace swarm_teleop::core;

namespace {

std::uniform_real_distribution<double> U01(0.0, 1.0);

double uni(std::mt19937& rng, double lo, double hi) { return lo + (hi - lo) * U01(rng); }

Vec3 randomUnit(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Vec3 v;
  do { v = Vec3(n(rng), n(rng), n(rng)); } while (v.norm() < 1e-3);
  return v.normalized();
}

Obstacle randomObstacle(std::mt19937& rng, ObstacleKind kind) {
  const Vec3 c(uni(rng, -3, 3), uni(rng, -3, 3), uni(rng, -3, 3));
  switch (kind) {
    case ObstacleKind::kPlane: return Obstacle::plane(c, randomUnit(rng) * uni(rng, 0.5, 3.0));
    case ObstacleKind::kBox:
      return Obstacle::box(c, Vec3(uni(rng, 0.1, 2), uni(rng, 0.1, 2), uni(rng, 0.1, 2)),
                           uni(rng, -4, 4));
    case ObstacleKind::kSphere: return Obstacle::sphere(c, uni(rng, 0.1, 2.0));
    case ObstacleKind::kCylinder: {
      const double z0 = uni(rng, -3, 1);
      return Obstacle::cylinder(Vec2(c.x(), c.y()), uni(rng, 0.1, 1.5), z0, z0 + uni(rng, 0.2, 4));
    }
  }
  return Obstacle::sphere(c, 1.0);
}

/// A uniformly random point on the obstacle's surface (plane: within 6 m of `near`).
Vec3 surfaceSample(std::mt19937& rng, const Obstacle& o, const Vec3& near) {
  const Vec3 c = o.center_ned_m(), s = o.size_m();
  switch (o.kind()) {
    case ObstacleKind::kPlane: {
      const Vec3 n = s;
      const Vec3 t1 = n.unitOrthogonal(), t2 = n.cross(t1);
      const Vec3 base = near - n.dot(near - c) * n;
      return base + uni(rng, -6, 6) * t1 + uni(rng, -6, 6) * t2;
    }
    case ObstacleKind::kSphere: return c + s.x() * randomUnit(rng);
    case ObstacleKind::kBox: {
      Vec3 q(uni(rng, -s.x(), s.x()), uni(rng, -s.y(), s.y()), uni(rng, -s.z(), s.z()));
      const int face = static_cast<int>(U01(rng) * 3.0) % 3;
      q(face) = U01(rng) < 0.5 ? -s(face) : s(face);
      const double cy = std::cos(o.yaw_rad()), sy = std::sin(o.yaw_rad());
      return c + Vec3(cy * q.x() - sy * q.y(), sy * q.x() + cy * q.y(), q.z());
    }
    case ObstacleKind::kCylinder: {
      const double R = s.x(), hz = s.z();
      const double side_area = 2.0 * kPi * R * 2.0 * hz, cap_area = kPi * R * R;
      const double pick = U01(rng) * (side_area + 2.0 * cap_area);
      const double ang = uni(rng, 0, 2.0 * kPi);
      if (pick < side_area) {
        return Vec3(c.x() + R * std::cos(ang), c.y() + R * std::sin(ang), c.z() + uni(rng, -hz, hz));
      }
      const double rr = R * std::sqrt(U01(rng));
      return Vec3(c.x() + rr * std::cos(ang), c.y() + rr * std::sin(ang),
                  c.z() + (pick < side_area + cap_area ? -hz : hz));
    }
  }
  return c;
}

std::string errorOf(const std::function<void()>& f) {
  try { f(); } catch (const ParamError& e) { return e.what(); }
  return "";
}

}  // namespace

TEST(Obstacles, ClosestPointOnSurfaceDistanceConsistentAndNoCloserSurfaceSample) {
  std::mt19937 rng(20240601);
  const ObstacleKind kinds[] = {ObstacleKind::kPlane, ObstacleKind::kBox, ObstacleKind::kSphere,
                                ObstacleKind::kCylinder};
  int n_out = 0, n_in = 0;
  double worst_gap = std::numeric_limits<double>::infinity();
  for (ObstacleKind kind : kinds) {
    for (int c = 0; c < 60; ++c) {
      const Obstacle o = randomObstacle(rng, kind);
      for (int k = 0; k < 40; ++k) {
        // Points around the obstacle; every 4th pushed inside, every 4th exactly on a
        // sampled surface point (rounding puts those on either side: must stay finite).
        Vec3 p = o.center_ned_m() + Vec3(uni(rng, -5, 5), uni(rng, -5, 5), uni(rng, -5, 5));
        if (k % 4 == 1) {
          const Vec3 sp = surfaceSample(rng, o, p);
          p = sp - o.outwardNormal(sp) * uni(rng, 0.0, 0.3) * o.size_m().minCoeff();
        } else if (k % 4 == 3) {
          p = surfaceSample(rng, o, p);
          ASSERT_NEAR(o.distance_m(p), 0.0, 1e-9);
        }
        const ObstacleQuery q = o.query(p);
        ASSERT_TRUE(q.closest_ned_m.allFinite() && q.normal_ned.allFinite() &&
                    std::isfinite(q.distance_m)) << toString(kind) << " p=" << p.transpose();
        // On the surface: the closest point has signed distance 0.
        ASSERT_NEAR(o.distance_m(q.closest_ned_m), 0.0, 1e-9) << toString(kind);
        // Distance = +-||p - closest||, sign = outside/inside.
        ASSERT_NEAR(std::abs(q.distance_m), (p - q.closest_ned_m).norm(), 1e-9);
        ASSERT_NEAR(q.normal_ned.norm(), 1.0, 1e-12);
        // closest + distance * n == p (outside: n = (p - closest)/dist; inside: n points out).
        ASSERT_LT((q.closest_ned_m + q.distance_m * q.normal_ned - p).norm(), 1e-9)
            << toString(kind) << " d=" << q.distance_m;
        if (q.distance_m > 1e-9) ++n_out; else if (q.distance_m < -1e-9) ++n_in;
        // Brute force: no surface sample is closer than |distance|.
        const double dist = std::abs(q.distance_m);
        for (int m = 0; m < 300; ++m) {
          const Vec3 sp = surfaceSample(rng, o, p);
          const double ds = (sp - p).norm();
          worst_gap = std::min(worst_gap, ds - dist);
          ASSERT_GE(ds, dist - 1e-9) << toString(kind) << " p=" << p.transpose()
                                     << " sample " << sp.transpose();
        }
      }
    }
  }
  std::printf("closest points: %d outside, %d inside queries; min(sample dist - dist) = %.3g\n",
              n_out, n_in, worst_gap);
  EXPECT_GT(n_out, 1000);
  EXPECT_GT(n_in, 1000);
  EXPECT_GE(worst_gap, -1e-9);
}

TEST(Obstacles, InsideNormalsWellDefinedEvenAtCentres) {
  std::mt19937 rng(3);
  const std::vector<Obstacle> shapes = {
      Obstacle::sphere(Vec3(1, 2, 3), 1.0),
      Obstacle::box(Vec3(1, 2, 3), Vec3(1, 1, 1), 0.3),
      Obstacle::box(Vec3(0, 0, 0), Vec3(2, 0.5, 1), 0.0),
      Obstacle::cylinder(Vec2(1, 2), 0.5, -3.0, 0.0),
      Obstacle::cylinder(Vec2(0, 0), 2.0, -0.2, 0.2)};
  for (const Obstacle& o : shapes) {
    const Vec3 c = o.center_ned_m();
    const ObstacleQuery q = o.query(c);
    EXPECT_LT(q.distance_m, 0.0) << toString(o.kind());
    EXPECT_NEAR(q.normal_ned.norm(), 1.0, 1e-12);
    // Following the normal by |distance| + eps leaves the obstacle.
    EXPECT_GT(o.distance_m(c + (std::abs(q.distance_m) + 1e-6) * q.normal_ned), 0.0);
    // Random inside points: the same holds.
    for (int k = 0; k < 2000; ++k) {
      const Vec3 p = c + Vec3(uni(rng, -2, 2), uni(rng, -2, 2), uni(rng, -2, 2));
      const ObstacleQuery qi = o.query(p);
      if (qi.distance_m >= 0.0) continue;
      ASSERT_GT(o.distance_m(p + (std::abs(qi.distance_m) + 1e-6) * qi.normal_ned), 0.0);
      ASSERT_TRUE(o.contains(p));
    }
  }
  // The plane: inside = behind the normal.
  const Obstacle ground = Obstacle::plane(Vec3::Zero(), Vec3(0, 0, -1));
  EXPECT_NEAR(ground.distance_m(Vec3(3, 4, -1.5)), 1.5, 1e-12);   // 1.5 m altitude
  EXPECT_NEAR(ground.distance_m(Vec3(3, 4, 0.2)), -0.2, 1e-12);   // below ground
  EXPECT_EQ(ground.closestPoint(Vec3(3, 4, -1.5)), Vec3(3, 4, 0));
}

TEST(Obstacles, WallWithGapGeometry) {
  const auto wall = makeWallWithGap(0.0, 0.3, 0.0, 10.0, 4.0, 0.5, 2.5);
  ASSERT_EQ(wall.size(), 2u);
  // Centre of the gap: 1.25 m from both gap edges.
  EXPECT_NEAR(wall[0].distance_m(Vec3(0, 0.5, -1.5)), 1.25, 1e-12);
  EXPECT_NEAR(wall[1].distance_m(Vec3(0, 0.5, -1.5)), 1.25, 1e-12);
  EXPECT_LT(wall[0].distance_m(Vec3(0, -3, -1.5)), 0.0);
  EXPECT_LT(wall[1].distance_m(Vec3(0, 4, -1.5)), 0.0);
  EXPECT_NEAR(wall[0].distance_m(Vec3(-2, -3, -1.5)), 2.0 - 0.15, 1e-12);
  EXPECT_NEAR(wall[1].distance_m(Vec3(0, 4, -5.0)), 1.0, 1e-12);  // 1 m above the 4 m wall
  EXPECT_NE(errorOf([] { makeWallWithGap(0, 0.3, 0, 2, 4, 1.5, 2.5); }).find("wall.gap_center_east_m"),
            std::string::npos);
  EXPECT_NE(errorOf([] { makeWallWithGap(0, -1, 0, 10, 4, 0, 2.5); }).find("wall.thickness_m"),
            std::string::npos);
}

TEST(Obstacles, BadParametersNameTheKey) {
  const double nan = std::nan("");
  EXPECT_NE(errorOf([] { Obstacle::plane(Vec3::Zero(), Vec3::Zero()); }).find("obstacle.plane.normal_ned"),
            std::string::npos);
  EXPECT_NE(errorOf([&] { Obstacle::plane(Vec3(nan, 0, 0), Vec3::UnitZ()); }).find("obstacle.plane.point_ned_m[0]"),
            std::string::npos);
  EXPECT_NE(errorOf([] { Obstacle::box(Vec3::Zero(), Vec3(1, -1, 1)); }).find("obstacle.box.half_extents_m[1]"),
            std::string::npos);
  EXPECT_NE(errorOf([&] { Obstacle::box(Vec3::Zero(), Vec3(1, 1, 1), nan); }).find("obstacle.box.yaw_rad"),
            std::string::npos);
  EXPECT_NE(errorOf([] { Obstacle::sphere(Vec3::Zero(), 0.0); }).find("obstacle.sphere.radius_m"),
            std::string::npos);
  EXPECT_NE(errorOf([] { Obstacle::cylinder(Vec2::Zero(), 1.0, 0.0, -1.0); }).find("obstacle.cylinder.z_max_ned_m"),
            std::string::npos);
  EXPECT_NE(errorOf([&] { Obstacle::cylinder(Vec2(0, std::numeric_limits<double>::infinity()), 1.0, -1, 0); })
                .find("obstacle.cylinder.center_ne_m[1]"),
            std::string::npos);
}
