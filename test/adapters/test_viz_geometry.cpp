// viz_geometry: the rviz shapes of the obstacles are the same physical sets as the core's NED
// obstacles (corners map to corners; random points are inside one exactly when inside the
// other), and the edge colour of G is monotone and red at phi^c's barriers.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <random>

#include "core/test_support.hpp"
#include "swarm_teleop/adapters/frames.hpp"
#include "swarm_teleop/adapters/viz_geometry.hpp"

namespace {

using namespace swarm_teleop;
using adapters::EdgeLimits;
using adapters::VizShape;
using core::Mat3;
using core::Obstacle;
using core::Vec3;
using core::testing::randomVec3;

// Inside test of an rviz shape, computed from the marker's own definition (pose + full scale).
bool insideShapeEnu(const VizShape& s, const Vec3& p_enu) {
  const Vec3 local = s.orientation_enu.toRotationMatrix().transpose() * (p_enu - s.center_enu_m);
  const Vec3 h = 0.5 * s.scale_m;
  switch (s.type) {
    case VizShape::Type::kCube:
      return std::abs(local.x()) <= h.x() && std::abs(local.y()) <= h.y() && std::abs(local.z()) <= h.z();
    case VizShape::Type::kSphere:
      return local.norm() <= h.x();
    case VizShape::Type::kCylinder:
      return std::hypot(local.x(), local.y()) <= h.x() && std::abs(local.z()) <= h.z();
  }
  return false;
}

// Fraction of random points classified differently by the ENU shape and the NED obstacle
// (points within 1e-9 m of the surface are skipped: the classification there is rounding).
int countMismatches(const Obstacle& o, const VizShape& s, std::mt19937& rng, int n, double spread,
                    int* tested_inside) {
  int bad = 0;
  *tested_inside = 0;
  const Vec3 c_enu = adapters::nedToEnu(o.center_ned_m());
  for (int k = 0; k < n; ++k) {
    const Vec3 p_enu = c_enu + randomVec3(rng, spread);
    const double d = o.distance_m(adapters::enuToNed(p_enu));
    if (std::abs(d) < 1e-9) continue;
    const bool in_ned = d < 0.0, in_enu = insideShapeEnu(s, p_enu);
    if (in_ned) ++*tested_inside;
    if (in_ned != in_enu) ++bad;
  }
  return bad;
}

TEST(VizGeometry, BoxCornersMapToTheSameEightCorners) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  double worst = 0.0, worst_surface = 0.0;
  for (int trial = 0; trial < 500; ++trial) {
    const Vec3 c = randomVec3(rng, 10.0);
    const Vec3 h(0.05 + 3.0 * u(rng), 0.05 + 3.0 * u(rng), 0.05 + 3.0 * u(rng));
    const double yaw = -7.0 + 14.0 * u(rng);
    const Obstacle box = Obstacle::box(c, h, yaw);
    const VizShape s = adapters::obstacleShapeEnu(box);
    ASSERT_EQ(s.type, VizShape::Type::kCube);
    EXPECT_NEAR(s.orientation_enu.norm(), 1.0, 1e-12);
    // NED corners from the core's definition: c + Rz(yaw) (+-hx, +-hy, +-hz), yaw about +e3.
    const Mat3 Rz = Eigen::AngleAxisd(yaw, Vec3::UnitZ()).toRotationMatrix();
    const auto enu = adapters::cubeCornersEnu(s);
    std::array<bool, 8> used{};
    for (int k = 0; k < 8; ++k) {
      const Vec3 sign((k & 1) ? 1.0 : -1.0, (k & 2) ? 1.0 : -1.0, (k & 4) ? 1.0 : -1.0);
      const Vec3 corner_enu = adapters::nedToEnu(c + Rz * h.cwiseProduct(sign));
      int best = -1;
      double best_d = std::numeric_limits<double>::infinity();
      for (int m = 0; m < 8; ++m) {
        const double d = (enu[static_cast<std::size_t>(m)] - corner_enu).norm();
        if (d < best_d) best_d = d, best = m;
      }
      worst = std::max(worst, best_d);
      EXPECT_LT(best_d, 1e-9) << "trial " << trial << " corner " << k;
      EXPECT_FALSE(used[static_cast<std::size_t>(best)]) << "two NED corners on one ENU corner";
      used[static_cast<std::size_t>(best)] = true;
      // The ENU corner, back in NED, is on the core box's surface.
      worst_surface = std::max(worst_surface,
                               std::abs(box.distance_m(adapters::enuToNed(enu[static_cast<std::size_t>(k)]))));
    }
  }
  std::printf("box corners: worst corner mismatch %.3g m, worst |distance| of ENU corners %.3g m\n", worst,
              worst_surface);
  EXPECT_LT(worst_surface, 1e-9);
}

TEST(VizGeometry, BoxSwapsExtentsAndNegatesYaw) {
  // A box 4 m long North (hx = 2), 1 m wide East (hy = 0.5), yawed 30 deg toward East.
  const double yaw = 30.0 * core::kPi / 180.0;
  const VizShape s = adapters::obstacleShapeEnu(Obstacle::box(Vec3(1, 2, -3), Vec3(2, 0.5, 1), yaw));
  EXPECT_NEAR((s.center_enu_m - Vec3(2, 1, 3)).norm(), 0.0, 1e-15);
  EXPECT_NEAR((s.scale_m - Vec3(1, 4, 2)).norm(), 0.0, 1e-15);  // (hy, hx, hz) * 2
  const Mat3 R = s.orientation_enu.toRotationMatrix();
  EXPECT_NEAR((R * Vec3::UnitZ() - Vec3::UnitZ()).norm(), 0.0, 1e-12);  // a pure yaw
  EXPECT_NEAR(std::atan2(R(1, 0), R(0, 0)), -yaw, 1e-12);               // ENU yaw = -30 deg
  // Its long axis (ENU y of the marker) points 30 deg East of North: (sin 30, cos 30, 0) in ENU.
  const Vec3 long_axis = s.orientation_enu * Vec3::UnitY();
  EXPECT_NEAR(std::abs(long_axis.dot(Vec3(0.5, std::sqrt(3.0) / 2.0, 0.0))), 1.0, 1e-12);
  std::printf("box: ENU scale (%.2f, %.2f, %.2f), long axis ENU (%.3f, %.3f, %.3f)\n", s.scale_m.x(),
              s.scale_m.y(), s.scale_m.z(), long_axis.x(), long_axis.y(), long_axis.z());
}

TEST(VizGeometry, PassageWallIsLongAlongEastInEnu) {
  // Experiment 1's wall (square_passage.yaml): normal to North, 0.2 m thick, 16 m long, 4 m high.
  const auto wall = core::makeWallWithGap(0.0, 0.2, 0.0, 8.0, 4.0, 0.0, 2.5);
  ASSERT_EQ(wall.size(), 2u);
  for (const auto& b : wall) {
    const VizShape s = adapters::obstacleShapeEnu(b);
    EXPECT_NEAR(s.scale_m.y(), 0.2, 1e-12);  // thickness along ENU y = North
    EXPECT_NEAR(s.scale_m.x(), 8.0 - 1.25, 1e-9);  // each half of the 16 m wall minus half the gap
    EXPECT_NEAR(s.scale_m.z(), 4.0, 1e-12);
    EXPECT_NEAR(s.center_enu_m.z(), 2.0, 1e-12);  // ground to 4 m: centre 2 m up
    EXPECT_NEAR(std::abs(s.center_enu_m.x()), 1.25 + 0.5 * (8.0 - 1.25), 1e-9);
    std::printf("wall half: ENU centre (%.3f, %.3f, %.3f), scale (%.3f, %.3f, %.3f)\n", s.center_enu_m.x(),
                s.center_enu_m.y(), s.center_enu_m.z(), s.scale_m.x(), s.scale_m.y(), s.scale_m.z());
  }
}

TEST(VizGeometry, ShapesContainExactlyTheObstaclesPoints) {
  std::mt19937 rng(12);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int total_bad = 0, total_inside = 0, total = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const Vec3 c = randomVec3(rng, 5.0);
    const double a = 0.2 + 2.0 * u(rng), b = 0.2 + 2.0 * u(rng), h = 0.2 + 2.0 * u(rng);
    const Obstacle shapes[] = {Obstacle::box(c, Vec3(a, b, h), -4.0 + 8.0 * u(rng)), Obstacle::sphere(c, a),
                               Obstacle::cylinder(c.head<2>(), a, c.z() - h, c.z() + b)};
    for (const Obstacle& o : shapes) {
      int inside = 0;
      const int bad = countMismatches(o, adapters::obstacleShapeEnu(o), rng, 2000, 3.0, &inside);
      EXPECT_EQ(bad, 0) << core::toString(o.kind()) << " trial " << trial;
      total_bad += bad;
      total_inside += inside;
      total += 2000;
    }
  }
  std::printf("inside/outside agreement: %d points, %d inside, %d mismatches\n", total, total_inside, total_bad);
  EXPECT_GT(total_inside, total / 20);  // the test really probes the insides
}

TEST(VizGeometry, PlaneSlabTopFaceIsThePlaneAndLiesOnTheObstacleSide) {
  std::mt19937 rng(13);
  const adapters::VizPlaneParams pp{20.0, 0.05};
  double worst = 0.0;
  for (int k = 0; k < 200; ++k) {
    Vec3 n = randomVec3(rng, 1.0);
    if (n.norm() < 0.1) continue;
    const Vec3 p = randomVec3(rng, 5.0);
    const Obstacle plane = Obstacle::plane(p, n);
    const VizShape s = adapters::obstacleShapeEnu(plane, pp);
    ASSERT_EQ(s.type, VizShape::Type::kCube);
    const Vec3 top_enu = s.center_enu_m + s.orientation_enu * Vec3(0, 0, 0.5 * pp.thickness_m);
    worst = std::max(worst, std::abs(plane.distance_m(adapters::enuToNed(top_enu))));
    EXPECT_NEAR(plane.distance_m(adapters::enuToNed(s.center_enu_m)), -0.5 * pp.thickness_m, 1e-9);
    // Every corner of the slab is on the obstacle side (distance <= 0): nothing pokes into free space.
    for (const Vec3& q : adapters::cubeCornersEnu(s)) EXPECT_LE(plane.distance_m(adapters::enuToNed(q)), 1e-9);
  }
  std::printf("plane slab: worst |distance| of the top face centre %.3g m\n", worst);
  EXPECT_LT(worst, 1e-9);
  // The floor (NED normal up) is a horizontal slab just below z = 0 in ENU.
  const VizShape floor = adapters::obstacleShapeEnu(Obstacle::plane(Vec3::Zero(), Vec3(0, 0, -1)), pp);
  EXPECT_NEAR((floor.center_enu_m - Vec3(0, 0, -0.025)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((floor.orientation_enu * Vec3::UnitZ() - Vec3::UnitZ()).norm(), 0.0, 1e-12);
  core::testing::expectParamError([] { adapters::VizPlaneParams{-1.0, 0.1}.validate(); }, "viz.plane_size_m");
  core::testing::expectParamError([] { adapters::VizPlaneParams{1.0, 0.0}.validate(); }, "viz.plane_thickness_m");
}

TEST(VizGeometry, EdgeColourIsMonotoneAndRedAtTheBarriers) {
  const EdgeLimits L{0.7, 2.0, 4.0};
  L.validate();
  // At d_des: pure green; at and beyond d_col / d_sep: pure red.
  const auto green = adapters::edgeColour(2.0, L);
  EXPECT_EQ(green.r, 0.0);
  EXPECT_EQ(green.g, 1.0);
  for (double d : {0.7, 0.5, 0.0, 4.0, 5.0, std::numeric_limits<double>::quiet_NaN(),
                   std::numeric_limits<double>::infinity()}) {
    const auto c = adapters::edgeColour(d, L);
    EXPECT_EQ(c.r, 1.0) << d;
    EXPECT_EQ(c.g, 0.0) << d;
    EXPECT_EQ(adapters::edgeStrain(d, L), 1.0) << d;
  }
  // Monotone: moving away from d_des on either side never makes the colour greener.
  int steps = 0;
  double prev_r = 0.0, prev_g = 1.0, prev_s = 0.0;
  for (double d = 2.0; d <= 4.5; d += 0.001, ++steps) {
    const double s = adapters::edgeStrain(d, L);
    const auto c = adapters::strainColour(s);
    EXPECT_GE(s, prev_s);
    EXPECT_GE(c.r, prev_r);
    EXPECT_LE(c.g, prev_g);
    prev_s = s, prev_r = c.r, prev_g = c.g;
  }
  prev_r = 0.0, prev_g = 1.0, prev_s = 0.0;
  for (double d = 2.0; d >= 0.0; d -= 0.001, ++steps) {
    const double s = adapters::edgeStrain(d, L);
    const auto c = adapters::strainColour(s);
    EXPECT_GE(s, prev_s);
    EXPECT_GE(c.r, prev_r);
    EXPECT_LE(c.g, prev_g);
    prev_s = s, prev_r = c.r, prev_g = c.g;
  }
  // Half-way to either barrier is yellow.
  const auto y1 = adapters::edgeColour(1.35, L), y2 = adapters::edgeColour(3.0, L);
  EXPECT_NEAR(y1.r, 1.0, 1e-12);
  EXPECT_NEAR(y1.g, 1.0, 1e-12);
  EXPECT_NEAR(y2.r, 1.0, 1e-12);
  EXPECT_NEAR(y2.g, 1.0, 1e-12);
  std::printf("edge colour: %d distances swept; strain at 1.0 m %.3f, at 2.83 m %.3f\n", steps,
              adapters::edgeStrain(1.0, L), adapters::edgeStrain(2.83, L));
  core::testing::expectParamError([] { EdgeLimits{0.7, 0.5, 4.0}.validate(); }, "viz.edge.desired_m");
  core::testing::expectParamError([] { EdgeLimits{0.7, 2.0, 2.0}.validate(); }, "viz.edge.separation_m");
  core::testing::expectParamError([] { EdgeLimits{0.0, 2.0, 4.0}.validate(); }, "viz.edge.collision_m");
}

}  // namespace
