#include "swarm_teleop/core/obstacles.hpp"

#include <algorithm>
#include <sstream>

namespace swarm_teleop {
namespace core {

const char* toString(ObstacleKind k) {
  switch (k) {
    case ObstacleKind::kPlane: return "plane";
    case ObstacleKind::kBox: return "box";
    case ObstacleKind::kSphere: return "sphere";
    case ObstacleKind::kCylinder: return "cylinder";
  }
  return "unknown";
}

namespace {
void requireFiniteVec(const std::string& key, const Vec3& v) {
  requireAllInRange(key, v, -1e6, 1e6);
}
}  // namespace

Obstacle Obstacle::plane(const Vec3& point_ned_m, const Vec3& normal_ned) {
  requireFiniteVec("obstacle.plane.point_ned_m", point_ned_m);
  requireFiniteVec("obstacle.plane.normal_ned", normal_ned);
  requireInRange("obstacle.plane.normal_ned.norm", normal_ned.norm(), 1e-6, 1e6);
  Obstacle o;
  o.kind_ = ObstacleKind::kPlane;
  o.c_ = point_ned_m;
  o.s_ = normal_ned.normalized();
  return o;
}

Obstacle Obstacle::box(const Vec3& center_ned_m, const Vec3& half_extents_m, double yaw_rad) {
  requireFiniteVec("obstacle.box.center_ned_m", center_ned_m);
  for (int k = 0; k < 3; ++k) {
    requireAbove("obstacle.box.half_extents_m[" + std::to_string(k) + "]", half_extents_m(k),
                 0.0, 1e4);
  }
  requireInRange("obstacle.box.yaw_rad", yaw_rad, -1e3, 1e3);
  Obstacle o;
  o.kind_ = ObstacleKind::kBox;
  o.c_ = center_ned_m;
  o.s_ = half_extents_m;
  o.yaw_ = yaw_rad;
  o.cos_yaw_ = std::cos(yaw_rad);
  o.sin_yaw_ = std::sin(yaw_rad);
  return o;
}

Obstacle Obstacle::sphere(const Vec3& center_ned_m, double radius_m) {
  requireFiniteVec("obstacle.sphere.center_ned_m", center_ned_m);
  requireAbove("obstacle.sphere.radius_m", radius_m, 0.0, 1e4);
  Obstacle o;
  o.kind_ = ObstacleKind::kSphere;
  o.c_ = center_ned_m;
  o.s_ = Vec3::Constant(radius_m);
  return o;
}

Obstacle Obstacle::cylinder(const Vec2& center_ne_m, double radius_m, double z_min_ned_m,
                            double z_max_ned_m) {
  requireAllInRange("obstacle.cylinder.center_ne_m", center_ne_m, -1e6, 1e6);
  requireAbove("obstacle.cylinder.radius_m", radius_m, 0.0, 1e4);
  requireInRange("obstacle.cylinder.z_min_ned_m", z_min_ned_m, -1e6, 1e6);
  requireInRange("obstacle.cylinder.z_max_ned_m", z_max_ned_m, -1e6, 1e6);
  if (!(z_min_ned_m < z_max_ned_m)) {
    std::ostringstream os;
    os << "obstacle.cylinder.z_max_ned_m = " << z_max_ned_m
       << " must be > obstacle.cylinder.z_min_ned_m = " << z_min_ned_m;
    throw ParamError(os.str());
  }
  Obstacle o;
  o.kind_ = ObstacleKind::kCylinder;
  o.c_ = Vec3(center_ne_m.x(), center_ne_m.y(), 0.5 * (z_min_ned_m + z_max_ned_m));
  o.s_ = Vec3(radius_m, radius_m, 0.5 * (z_max_ned_m - z_min_ned_m));
  return o;
}

ObstacleQuery Obstacle::query(const Vec3& p) const {
  ObstacleQuery out;
  switch (kind_) {
    case ObstacleKind::kPlane: {
      const Vec3& n = s_;
      const double dist = n.dot(p - c_);
      out.distance_m = dist;
      out.closest_ned_m = p - dist * n;
      out.normal_ned = n;
      return out;
    }
    case ObstacleKind::kSphere: {
      const Vec3 v = p - c_;
      const double r = v.norm();
      // At the exact centre every direction is nearest: pick Up (-e3), a UAV's natural exit.
      const Vec3 n = r > 1e-12 ? Vec3(v / r) : Vec3(-Vec3::UnitZ());
      out.normal_ned = n;
      out.closest_ned_m = c_ + s_.x() * n;
      out.distance_m = r - s_.x();
      return out;
    }
    case ObstacleKind::kBox: {
      // Local box frame: q = R(yaw)^T (p - c), R = rotation about e3.
      const Vec3 w = p - c_;
      const Vec3 q(cos_yaw_ * w.x() + sin_yaw_ * w.y(), -sin_yaw_ * w.x() + cos_yaw_ * w.y(),
                   w.z());
      const Vec3 qc = q.cwiseMax(-s_).cwiseMin(s_);
      Vec3 cl, nl;
      const Vec3 dq = q - qc;
      const double out_dist = dq.norm();
      // Points within 1e-12 m outside are treated by the face rule below (a normal from a
      // ~zero-length difference vector would be noise or NaN).
      if (out_dist > 1e-12) {
        cl = qc;
        nl = dq / out_dist;
        out.distance_m = out_dist;
      } else {
        // Inside (or on the surface): exit through the face of least depth.
        int best = 0;
        double depth = s_(0) - std::abs(q(0));
        for (int k = 1; k < 3; ++k) {
          const double dk = s_(k) - std::abs(q(k));
          if (dk < depth) { depth = dk; best = k; }
        }
        const double sgn = q(best) >= 0.0 ? 1.0 : -1.0;
        cl = q;
        cl(best) = sgn * s_(best);
        nl = Vec3::Zero();
        nl(best) = sgn;
        out.distance_m = -depth;
      }
      // Back to world: R * v.
      out.closest_ned_m = c_ + Vec3(cos_yaw_ * cl.x() - sin_yaw_ * cl.y(),
                                    sin_yaw_ * cl.x() + cos_yaw_ * cl.y(), cl.z());
      out.normal_ned = Vec3(cos_yaw_ * nl.x() - sin_yaw_ * nl.y(),
                            sin_yaw_ * nl.x() + cos_yaw_ * nl.y(), nl.z());
      return out;
    }
    case ObstacleKind::kCylinder: {
      const double R = s_.x(), hz = s_.z();
      const Vec2 rv(p.x() - c_.x(), p.y() - c_.y());
      const double rho = rv.norm();
      const Vec2 u = rho > 1e-12 ? Vec2(rv / rho) : Vec2(1.0, 0.0);
      const double dz = p.z() - c_.z();
      if (rho > R || std::abs(dz) > hz) {
        // Outside: 2-D closest point in the (rho, z) half-plane, rho clamped to [0, R].
        const double rc = std::min(rho, R);
        const double zc = std::clamp(dz, -hz, hz);
        const Vec3 cl(c_.x() + rc * u.x(), c_.y() + rc * u.y(), c_.z() + zc);
        const Vec3 v = p - cl;
        const double dist = v.norm();
        if (dist > 1e-12) {  // else: on the surface, use the face rule below
          out.closest_ned_m = cl;
          out.distance_m = dist;
          out.normal_ned = v / dist;
          return out;
        }
      }
      const double side = R - rho, cap = hz - std::abs(dz);
      if (side <= cap) {
        out.closest_ned_m = Vec3(c_.x() + R * u.x(), c_.y() + R * u.y(), p.z());
        out.normal_ned = Vec3(u.x(), u.y(), 0.0);
        out.distance_m = -side;
      } else {
        const double sgn = dz > 0.0 ? 1.0 : -1.0;  // tie at mid-height: exit through the top
        out.closest_ned_m = Vec3(p.x(), p.y(), c_.z() + sgn * hz);
        out.normal_ned = Vec3(0.0, 0.0, sgn);
        out.distance_m = -cap;
      }
      return out;
    }
  }
  return out;
}

std::vector<Obstacle> makeWallWithGap(double wall_north_m, double thickness_m,
                                      double center_east_m, double half_length_m,
                                      double height_m, double gap_center_east_m,
                                      double gap_width_m) {
  requireInRange("wall.wall_north_m", wall_north_m, -1e6, 1e6);
  requireAbove("wall.thickness_m", thickness_m, 0.0, 1e4);
  requireInRange("wall.center_east_m", center_east_m, -1e6, 1e6);
  requireAbove("wall.half_length_m", half_length_m, 0.0, 1e4);
  requireAbove("wall.height_m", height_m, 0.0, 1e4);
  const double e_min = center_east_m - half_length_m, e_max = center_east_m + half_length_m;
  requireAbove("wall.gap_width_m", gap_width_m, 0.0, 2.0 * half_length_m);
  const double g_lo = gap_center_east_m - 0.5 * gap_width_m;
  const double g_hi = gap_center_east_m + 0.5 * gap_width_m;
  if (!(g_lo > e_min && g_hi < e_max)) {
    std::ostringstream os;
    os << "wall.gap_center_east_m = " << gap_center_east_m << ": the gap [" << g_lo << ", "
       << g_hi << "] must lie strictly inside the wall [" << e_min << ", " << e_max << "]";
    throw ParamError(os.str());
  }
  std::vector<Obstacle> out;
  const double hzh = 0.5 * height_m;
  out.push_back(Obstacle::box(Vec3(wall_north_m, 0.5 * (e_min + g_lo), -hzh),
                              Vec3(0.5 * thickness_m, 0.5 * (g_lo - e_min), hzh)));
  out.push_back(Obstacle::box(Vec3(wall_north_m, 0.5 * (g_hi + e_max), -hzh),
                              Vec3(0.5 * thickness_m, 0.5 * (e_max - g_hi), hzh)));
  return out;
}

}  // namespace core
}  // namespace swarm_teleop
