// Obstacle shapes and closest points for the VP-obstacle potential of eq. (12).
//
// eq. (12) uses p^o_r, "the position of the r-th obstacle"; for extended obstacles we take
// p^o_r = the point of the obstacle's surface closest to the VP, so ||p_i - p^o_r|| is the
// VP-obstacle clearance. Every shape returns the *signed* distance (negative inside), the
// closest surface point and a unit outward normal that is well defined everywhere, including
// inside the obstacle (there the normal points toward the nearest exit, so the saturated
// potential keeps pushing the VP out).
//
// Frame: world NED (e1 North, e2 East, e3 Down), metres. "Vertical" = along e3.
// Obstacle is a small value type (no heap, no virtual calls) so obstacle lists are plain
// std::vector<Obstacle> and queries are allocation-free.
#pragma once

#include "swarm_teleop/core/common.hpp"

#include <vector>

namespace swarm_teleop {
namespace core {

enum class ObstacleKind : std::uint8_t { kPlane, kBox, kSphere, kCylinder };
const char* toString(ObstacleKind k);

/// Result of a closest-point query.
struct ObstacleQuery {
  Vec3 closest_ned_m = Vec3::Zero();  ///< p^o of eq. (12): closest surface point [m], NED
  Vec3 normal_ned = Vec3::UnitX();    ///< unit outward normal at closest_ned_m (NED)
  /// Signed distance [m]: +||p - closest|| outside, -||p - closest|| inside, 0 on the surface.
  double distance_m = 0.0;
};

class Obstacle {
 public:
  /// Half-space {x : n.(x - point) <= 0}: the plane through `point_ned_m` [m] with unit
  /// outward normal `normal_ned` (pointing into free space; normalised here, norm in
  /// [1e-6, 1e6]). Ground at altitude 0 in NED: plane({0,0,0}, {0,0,-1}).
  static Obstacle plane(const Vec3& point_ned_m, const Vec3& normal_ned);
  /// Box with centre `center_ned_m` [m], half extents [m] (each in (0, 1e4]) along its own
  /// axes, rotated by `yaw_rad` (finite, about +e3, NED yaw: North toward East).
  static Obstacle box(const Vec3& center_ned_m, const Vec3& half_extents_m, double yaw_rad = 0.0);
  /// Ball of `radius_m` in (0, 1e4] around `center_ned_m` [m].
  static Obstacle sphere(const Vec3& center_ned_m, double radius_m);
  /// Vertical cylinder (pole): axis through `center_ne_m` = (North, East) [m], `radius_m` in
  /// (0, 1e4], spanning z_ned in [z_min_ned_m, z_max_ned_m] (NED down, z_min < z_max; a pole
  /// standing on the ground from 0 to 3 m altitude is z in [-3, 0]).
  static Obstacle cylinder(const Vec2& center_ne_m, double radius_m, double z_min_ned_m,
                           double z_max_ned_m);

  /// Signed distance, closest point and outward normal (see ObstacleQuery). p finite.
  ObstacleQuery query(const Vec3& p_ned_m) const;
  double distance_m(const Vec3& p_ned_m) const { return query(p_ned_m).distance_m; }
  Vec3 closestPoint(const Vec3& p_ned_m) const { return query(p_ned_m).closest_ned_m; }
  Vec3 outwardNormal(const Vec3& p_ned_m) const { return query(p_ned_m).normal_ned; }
  bool contains(const Vec3& p_ned_m) const { return distance_m(p_ned_m) <= 0.0; }

  ObstacleKind kind() const { return kind_; }
  /// plane: point on it; box/sphere: centre; cylinder: (N, E, (z_min+z_max)/2).
  const Vec3& center_ned_m() const { return c_; }
  /// plane: outward unit normal; box: half extents; sphere: (R,R,R); cylinder: (R, R, half height).
  const Vec3& size_m() const { return s_; }
  double yaw_rad() const { return yaw_; }

 private:
  Obstacle() = default;
  ObstacleKind kind_ = ObstacleKind::kSphere;
  Vec3 c_ = Vec3::Zero();
  Vec3 s_ = Vec3::Ones();
  double yaw_ = 0.0, cos_yaw_ = 1.0, sin_yaw_ = 0.0;
};

/// Experiment 1's passage: a wall normal to e1 (North) at north = `wall_north_m`, of thickness
/// `thickness_m` (> 0), spanning east in [-half_length_m, half_length_m] around `center_east_m`
/// and z_ned in [-height_m, 0] (ground to height), with one opening of width `gap_width_m`
/// (0 < gap < 2 half_length) centred at east = `gap_center_east_m`. Returns the two boxes.
std::vector<Obstacle> makeWallWithGap(double wall_north_m, double thickness_m,
                                      double center_east_m, double half_length_m,
                                      double height_m, double gap_center_east_m,
                                      double gap_width_m);

}  // namespace core
}  // namespace swarm_teleop
