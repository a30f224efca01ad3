#include "swarm_teleop/adapters/viz_geometry.hpp"

#include <algorithm>
#include <cmath>

#include "swarm_teleop/adapters/frames.hpp"

namespace swarm_teleop {
namespace adapters {

using core::Vec3;

void VizPlaneParams::validate() const {
  core::requireAbove("viz.plane_size_m", size_m, 0.0, 1e4);
  core::requireAbove("viz.plane_thickness_m", thickness_m, 0.0, 10.0);
}

void EdgeLimits::validate() const {
  core::requireAbove("viz.edge.collision_m", collision_m, 0.0);
  core::requireAbove("viz.edge.desired_m", desired_m, collision_m);
  core::requireAbove("viz.edge.separation_m", separation_m, desired_m);
}

VizShape obstacleShapeEnu(const core::Obstacle& o, const VizPlaneParams& plane) {
  VizShape s;
  const Vec3& c = o.center_ned_m();
  const Vec3& z = o.size_m();
  switch (o.kind()) {
    case core::ObstacleKind::kBox: {
      // The ENU box whose own x axis is the NED box's own y axis (see the header): half extents
      // swap x <-> y, and the yaw changes sign (NED yaw is about Down, ENU yaw about Up, and the
      // swap of the reference axis North -> East is absorbed by swapping the extents).
      s.type = VizShape::Type::kCube;
      s.center_enu_m = nedToEnu(c);
      s.scale_m = 2.0 * Vec3(z.y(), z.x(), z.z());
      s.orientation_enu = Eigen::Quaterniond(Eigen::AngleAxisd(-o.yaw_rad(), Vec3::UnitZ()));
      break;
    }
    case core::ObstacleKind::kSphere:
      s.type = VizShape::Type::kSphere;
      s.center_enu_m = nedToEnu(c);
      s.scale_m = Vec3::Constant(2.0 * z.x());
      break;
    case core::ObstacleKind::kCylinder:
      // center_ned_m() is already (N, E, (z_min + z_max)/2) and size (R, R, half height).
      s.type = VizShape::Type::kCylinder;
      s.center_enu_m = nedToEnu(c);
      s.scale_m = Vec3(2.0 * z.x(), 2.0 * z.x(), 2.0 * z.z());
      break;
    case core::ObstacleKind::kPlane: {
      plane.validate();
      // size_m() of a plane is its unit outward normal. The slab's own +z is the outward normal
      // and its top face is the plane: the centre sits half a thickness on the obstacle side.
      const Vec3 n_enu = nedToEnu(z).normalized();
      s.type = VizShape::Type::kCube;
      s.center_enu_m = nedToEnu(c) - 0.5 * plane.thickness_m * n_enu;
      s.scale_m = Vec3(plane.size_m, plane.size_m, plane.thickness_m);
      s.orientation_enu = Eigen::Quaterniond::FromTwoVectors(Vec3::UnitZ(), n_enu);
      break;
    }
  }
  s.orientation_enu.normalize();
  return s;
}

std::array<Vec3, 8> cubeCornersEnu(const VizShape& s) {
  std::array<Vec3, 8> out;
  const core::Mat3 R = s.orientation_enu.toRotationMatrix();
  for (int k = 0; k < 8; ++k) {
    const Vec3 sign((k & 1) ? 1.0 : -1.0, (k & 2) ? 1.0 : -1.0, (k & 4) ? 1.0 : -1.0);
    out[static_cast<std::size_t>(k)] = s.center_enu_m + R * (0.5 * s.scale_m.cwiseProduct(sign));
  }
  return out;
}

double edgeStrain(double d, const EdgeLimits& L) {
  if (!std::isfinite(d)) return 1.0;  // unknown distance: alarm, never a reassuring green
  const double s = d <= L.desired_m ? (L.desired_m - d) / (L.desired_m - L.collision_m)
                                    : (d - L.desired_m) / (L.separation_m - L.desired_m);
  return std::clamp(s, 0.0, 1.0);
}

VizColour strainColour(double strain) {
  const double s = std::isfinite(strain) ? std::clamp(strain, 0.0, 1.0) : 1.0;
  VizColour c;
  c.r = std::min(1.0, 2.0 * s);
  c.g = std::min(1.0, 2.0 * (1.0 - s));
  c.b = 0.0;
  return c;
}

VizColour uavPaletteColour(int i) {
  static const VizColour kPalette[] = {{0.12, 0.47, 0.71}, {1.00, 0.50, 0.05},
                                       {0.58, 0.40, 0.74}, {0.09, 0.75, 0.81},
                                       {0.89, 0.47, 0.76}, {0.55, 0.34, 0.29},
                                       {0.74, 0.74, 0.13}, {0.22, 0.22, 0.58}};  // no grey: the floor is grey
  constexpr int n = static_cast<int>(sizeof(kPalette) / sizeof(kPalette[0]));
  return kPalette[((i % n) + n) % n];
}

}  // namespace adapters
}  // namespace swarm_teleop
