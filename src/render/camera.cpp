#include "swarm_teleop/render/camera.hpp"

#include <algorithm>
#include <cmath>

#include "swarm_teleop/adapters/frames.hpp"

namespace swarm_teleop {
namespace render {

using adapters::nedToEnu;
using core::Mat4;

void Camera::validate() const {
  core::requireInRange("camera.width", width, 1, 8192);
  core::requireInRange("camera.height", height, 1, 8192);
  core::requireInRange("camera.fov_y_deg", fov_y_deg, 1.0, 170.0);
  core::requireAbove("camera.near_m", near_m, 0.0, 1e6);
  core::requireAbove("camera.far_m", far_m, near_m, 1e6);
  core::requireAllInRange("camera.eye_ned_m", eye_ned_m, -1e6, 1e6);
  core::requireAllInRange("camera.target_ned_m", target_ned_m, -1e6, 1e6);
  if ((eye_ned_m - target_ned_m).norm() < 1e-6)
    throw core::ParamError("camera.target_ned_m: equal to camera.eye_ned_m (no viewing direction)");
}

Mat4 Camera::view() const {
  const Vec3 e = nedToEnu(eye_ned_m), c = nedToEnu(target_ned_m);
  const Vec3 f = (c - e).normalized();
  // Altitude up on the image; straight down (a map view) has no such up: North is up then.
  Vec3 up = Vec3::UnitZ();
  if (std::abs(f.dot(up)) > 0.999) up = Vec3::UnitY();
  const Vec3 s = f.cross(up).normalized();
  const Vec3 u = s.cross(f);
  Mat4 V = Mat4::Identity();
  V.block<1, 3>(0, 0) = s.transpose();
  V.block<1, 3>(1, 0) = u.transpose();
  V.block<1, 3>(2, 0) = -f.transpose();
  V.block<3, 1>(0, 3) = -V.block<3, 3>(0, 0) * e;
  return V;
}

Mat4 Camera::projection() const {
  const double f = 1.0 / std::tan(0.5 * fov_y_deg * core::kPi / 180.0);
  const double aspect = static_cast<double>(width) / static_cast<double>(height);
  Mat4 P = Mat4::Zero();
  P(0, 0) = f / aspect;
  P(1, 1) = f;
  P(2, 2) = (far_m + near_m) / (near_m - far_m);
  P(2, 3) = 2.0 * far_m * near_m / (near_m - far_m);
  P(3, 2) = -1.0;
  return P;
}

Camera::Projected Camera::project(const Vec3& p_ned_m) const {
  const core::Vec4 clip = projection() * view() * nedToEnu(p_ned_m).homogeneous();
  Projected out;
  out.in_front = clip.w() > near_m * 0.999;  // clip.w = distance in front of the eye
  if (clip.w() <= 1e-12) return out;
  const Vec3 ndc = clip.head<3>() / clip.w();
  out.x_px = 0.5 * (ndc.x() + 1.0) * width;
  out.y_px = 0.5 * (1.0 - ndc.y()) * height;  // OpenGL's window y is up; images count rows down
  out.depth = 0.5 * (ndc.z() + 1.0);
  out.on_image = out.in_front && out.x_px >= 0.0 && out.y_px >= 0.0 && out.x_px < width && out.y_px < height;
  return out;
}

namespace {

std::array<Vec3, 8> boxCorners(const Vec3& lo, const Vec3& hi) {
  std::array<Vec3, 8> c;
  for (int k = 0; k < 8; ++k) c[k] = Vec3(k & 1 ? hi.x() : lo.x(), k & 2 ? hi.y() : lo.y(), k & 4 ? hi.z() : lo.z());
  return c;
}

}  // namespace

Camera frameBox(const Vec3& lo_ned_m, const Vec3& hi_ned_m, int width, int height, double fov_y_deg,
                double azimuth_deg, double elevation_deg) {
  Camera cam;
  cam.width = width;
  cam.height = height;
  cam.fov_y_deg = fov_y_deg;
  const Vec3 lo = lo_ned_m.cwiseMin(hi_ned_m), hi = lo_ned_m.cwiseMax(hi_ned_m);
  const Vec3 c = 0.5 * (lo + hi);
  const double r = std::max(0.5 * (hi - lo).norm(), 0.5);
  const double az = azimuth_deg * core::kPi / 180.0, el = elevation_deg * core::kPi / 180.0;
  const Vec3 dir(-std::cos(el) * std::cos(az), -std::cos(el) * std::sin(az), -std::sin(el));  // from target to eye
  const double aspect = static_cast<double>(width) / height;
  const double half_fov = 0.5 * fov_y_deg * core::kPi / 180.0;
  const double half_narrow = std::min(half_fov, std::atan(std::tan(half_fov) * aspect));
  double dist = r / std::sin(half_narrow);  // the bounding sphere fits: a sane start
  cam.target_ned_m = c;
  // Tighten: a box is smaller than its sphere. Scale the distance until the farthest corner
  // lands at 90 % of the half image (ndc ~ 1/distance, so a few fixed-point steps converge).
  const auto corners = boxCorners(lo, hi);
  for (int it = 0; it < 12; ++it) {
    cam.eye_ned_m = c + dist * dir;
    cam.near_m = 0.05;
    cam.far_m = dist + r + 200.0;
    double m = 0.0;
    bool all_front = true;
    for (const Vec3& p : corners) {
      const core::Vec4 clip = cam.projection() * cam.view() * adapters::nedToEnu(p).homogeneous();
      if (clip.w() <= 0.1) {
        all_front = false;
        break;
      }
      m = std::max({m, std::abs(clip.x() / clip.w()), std::abs(clip.y() / clip.w())});
    }
    if (!all_front) {
      dist *= 1.5;
      continue;
    }
    const double next = std::max(dist * m / 0.9, r * 1.05);
    if (std::abs(next - dist) < 1e-3 * dist) break;
    dist = next;
  }
  cam.eye_ned_m = c + dist * dir;
  // near: half the distance to the closest thing in front (the box or the ground below the eye).
  const double eye_alt = -cam.eye_ned_m.z();
  cam.near_m = std::clamp(0.5 * std::min(dist - r, eye_alt > 0.0 ? eye_alt : dist - r), 0.05, 10.0);
  cam.far_m = dist + r + 200.0;
  return cam;
}

Camera defaultCamera(const FlightTrack& track, const SceneSpec& scene, int width, int height, double fov_y_deg) {
  constexpr double kObstacleClip_m = 1.5, kMargin_m = 0.5;
  Vec3 lo = Vec3::Constant(1e18), hi = Vec3::Constant(-1e18);
  bool any = false;
  auto add = [&](const Vec3& p) {
    lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
    any = true;
  };
  for (const auto& s : track.samples)
    for (const auto& u : s.uavs) {
      if (u.has_pos) add(u.pos_ned_m);
      if (u.has_vp) add(u.vp_ned_m);
    }
  if (!any) add(Vec3::Zero());
  // The ground under the flight, so that the altitude reads, and a margin of two body radii.
  add(Vec3(lo.x(), lo.y(), 0.0));
  lo -= Vec3::Constant(kMargin_m), hi += Vec3(kMargin_m, kMargin_m, 0.0);  // not below the ground
  const Vec3 clip_lo = lo - Vec3::Constant(kObstacleClip_m), clip_hi = hi + Vec3::Constant(kObstacleClip_m);
  Vec3 olo = lo, ohi = hi;
  for (const auto& o : scene.obstacles) {
    Vec3 a, b;
    const Vec3& c = o.center_ned_m();
    const Vec3& z = o.size_m();
    switch (o.kind()) {
      case core::ObstacleKind::kPlane:
        continue;
      case core::ObstacleKind::kBox: {
        const double cy = std::abs(std::cos(o.yaw_rad())), sy = std::abs(std::sin(o.yaw_rad()));
        const Vec3 h(cy * z.x() + sy * z.y(), sy * z.x() + cy * z.y(), z.z());
        a = c - h, b = c + h;
        break;
      }
      default:  // sphere (R, R, R), cylinder (R, R, half height): centred boxes
        a = c - z, b = c + z;
    }
    a = a.cwiseMax(clip_lo), b = b.cwiseMin(clip_hi);
    if ((a.array() > b.array()).any()) continue;
    olo = olo.cwiseMin(a), ohi = ohi.cwiseMax(b);
  }
  return frameBox(olo, ohi, width, height, fov_y_deg);
}

}  // namespace render
}  // namespace swarm_teleop
