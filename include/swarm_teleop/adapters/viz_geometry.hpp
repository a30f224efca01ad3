// What rviz draws, computed without ROS (viz_node is the thin ROS wrapper; tested by
// test/adapters/test_viz_geometry.cpp).
//
// 1. Obstacles (core/obstacles.hpp, world NED) -> rviz marker shapes (world ENU, REP-103).
//    rviz draws a CUBE / SPHERE / CYLINDER centred at a pose with full extents `scale` along the
//    pose's own axes (a CYLINDER's axis is its z). The conversions are exact:
//    * box: centre c_ned, half extents (hx, hy, hz) along its own axes, yaw psi about +e3 (Down;
//      NED yaw turns North toward East). Its own x axis (cos psi, sin psi, 0)_NED is
//      (sin psi, cos psi, 0)_ENU and its own y axis (-sin psi, cos psi, 0)_NED is
//      (cos psi, -sin psi, 0)_ENU, i.e. the ENU box whose own x is the NED box's y:
//      ENU half extents (hy, hx, hz), ENU yaw -psi (about +z Up), centre nedToEnu(c_ned).
//      (The same set of points: test_viz_geometry checks that the 8 corners map to the 8 corners
//      and that random points are inside one exactly when they are inside the other.)
//    * sphere: centre nedToEnu(c), diameter 2R.
//    * cylinder (vertical pole): centre nedToEnu((N, E, (z_min + z_max)/2)), scale
//      (2R, 2R, z_max - z_min); vertical in both frames, no rotation.
//    * plane (a half-space, infinite): a square slab of side `plane_size_m` and thickness
//      `plane_thickness_m` whose top face lies in the plane, top face normal = the outward
//      normal (into free space) in ENU, centred at the plane's point: the slab is on the
//      obstacle side, so it never pokes into free space.
// 2. Edge colour of an edge of G (eq. (11)): how close the UAV-UAV distance d is to a barrier
//    of phi^c. strain = 0 at d = d_des, rising linearly to 1 at d_col (collision distance) below
//    and at d_sep (separation distance) above, 1 beyond both (and for a non-finite d: the safe
//    reading of an unknown distance is "alarm"). Colour: green (strain 0) -> yellow (0.5) ->
//    red (1): r = min(1, 2 s), g = min(1, 2 (1 - s)), b = 0; r is non-decreasing and g
//    non-increasing in s, and s is non-decreasing in |d - d_des| on either side of d_des.
//
// Units: metres, radians; colours in [0, 1]. Frames as named (_ned / _enu).
#pragma once

#include <Eigen/Geometry>

#include <array>

#include "swarm_teleop/core/common.hpp"
#include "swarm_teleop/core/obstacles.hpp"

namespace swarm_teleop {
namespace adapters {

/// A marker shape in world ENU, as rviz's visualization_msgs/Marker wants it.
struct VizShape {
  enum class Type : std::uint8_t { kCube, kSphere, kCylinder };
  Type type = Type::kCube;
  core::Vec3 center_enu_m = core::Vec3::Zero();                        ///< marker pose position
  Eigen::Quaterniond orientation_enu = Eigen::Quaterniond::Identity();  ///< marker pose orientation
  core::Vec3 scale_m = core::Vec3::Ones();  ///< FULL extents along the pose's own axes [m], > 0
};

/// Display sizes of the (infinite) planes.
struct VizPlaneParams {
  double size_m = 30.0;       ///< side of the drawn square [m], (0, 1e4]
  double thickness_m = 0.02;  ///< slab thickness [m], (0, 10]
  /// Throws core::ParamError naming "viz.plane_size_m" / "viz.plane_thickness_m".
  void validate() const;
};

/// The shape of `o` in world ENU (see the header comment). Never throws for a valid Obstacle
/// (core::Obstacle's factories validate); `plane` must be valid (validated here, ParamError).
VizShape obstacleShapeEnu(const core::Obstacle& o, const VizPlaneParams& plane = {});

/// The 8 corners of a CUBE-type shape (center +- R (scale / 2)), ENU [m], in the order of the
/// sign bits (x: bit 0, y: bit 1, z: bit 2; a set bit = +).
std::array<core::Vec3, 8> cubeCornersEnu(const VizShape& s);

/// Colour (r, g, b) in [0, 1].
struct VizColour {
  double r = 0.0, g = 0.0, b = 0.0;
};

/// Limits of phi^c for one edge: d_col < d_des < d_sep, all finite and > 0.
struct EdgeLimits {
  double collision_m = 0.7;   ///< d_col [m]
  double desired_m = 2.0;     ///< d_des [m]
  double separation_m = 4.0;  ///< d_sep [m]
  /// Throws core::ParamError naming "viz.edge.collision_m" / "viz.edge.desired_m" /
  /// "viz.edge.separation_m" unless 0 < d_col < d_des < d_sep < inf.
  void validate() const;
};

/// strain in [0, 1] (see the header comment); limits must be valid (not re-checked: call
/// EdgeLimits::validate() once at set-up). Non-finite d -> 1.
double edgeStrain(double distance_m, const EdgeLimits& limits);
/// Green -> yellow -> red for strain 0 -> 0.5 -> 1 (strain clamped to [0, 1]; NaN -> red).
VizColour strainColour(double strain);
/// The colour of UAV i (0-based, wraps after 8): the one palette of rviz (viz_node) and of the
/// OSMesa snapshots (render/), so a UAV has the same colour in every picture. Green and red are
/// left to the graph edges.
VizColour uavPaletteColour(int i);

/// strainColour(edgeStrain(d, limits)).
inline VizColour edgeColour(double distance_m, const EdgeLimits& limits) {
  return strainColour(edgeStrain(distance_m, limits));
}

}  // namespace adapters
}  // namespace swarm_teleop
