// The snapshot camera: a pinhole looking from an eye point at a target point, with the
// world's up (altitude) up on the image, and the one projection the renderer and its tests
// share (project() uses the very matrices handed to OpenGL).
//
// The camera is given in world NED (as the flight data and the CLI's --camera); the renderer
// draws in ENU (z up, adapters/frames.hpp nedToEnu), so view() maps ENU world points to the
// OpenGL eye frame. projection() is gluPerspective's matrix. Image coordinates: x_px to the
// right, y_px DOWN from the top row, pixel (i, j) covers [i, i+1) x [j, j+1).
//
// Ranges: width, height in [1, 8192] px; fov_y_deg in [1, 170]; 0 < near_m < far_m <= 1e6;
// eye, target finite with |eye - target| >= 1e-6 m.
#pragma once

#include <Eigen/Dense>

#include <vector>

#include "swarm_teleop/core/common.hpp"
#include "swarm_teleop/render/flight_frame.hpp"

namespace swarm_teleop {
namespace render {

struct Camera {
  Vec3 eye_ned_m = Vec3(-16.0, -10.0, -12.0);
  Vec3 target_ned_m = Vec3(0.0, 0.0, -1.0);
  double fov_y_deg = 45.0;
  int width = 1280;
  int height = 720;
  double near_m = 0.5;
  double far_m = 500.0;

  /// Throws core::ParamError naming "camera.<field>".
  void validate() const;
  /// World ENU -> OpenGL eye (x right, y up, looking along -z). Up = ENU +z, or ENU +y (North)
  /// when looking (nearly) straight down or up.
  core::Mat4 view() const;
  /// Eye -> clip (gluPerspective(fov_y, width/height, near, far)).
  core::Mat4 projection() const;

  struct Projected {
    double x_px = 0.0, y_px = 0.0;  ///< image coordinates (see the header comment)
    double depth = 0.0;             ///< window depth in [0, 1] when inside the frustum
    bool in_front = false;          ///< in front of the near plane
    bool on_image = false;          ///< in_front and inside the image
  };
  /// Where the world NED point p lands on the image.
  Projected project(const Vec3& p_ned_m) const;
};

/// A camera framing the axis-aligned NED box [lo, hi]: target at its centre, eye from the
/// south-west and above (azimuth_deg from -North toward -East, elevation_deg above the
/// horizontal), far enough that the box's bounding sphere fits the narrower field of view.
Camera frameBox(const Vec3& lo_ned_m, const Vec3& hi_ned_m, int width, int height, double fov_y_deg = 45.0,
                double azimuth_deg = 35.0, double elevation_deg = 50.0);

/// The default camera of a flight: frameBox of every UAV and VP position of the track (0.5 m
/// margin, down to the ground at altitude 0) and the
/// finite obstacles (boxes, spheres, cylinders; planes are infinite and left out), each obstacle
/// clipped to 1.5 m around the trajectories (a 16 m wall does not shrink the UAVs to dots).
Camera defaultCamera(const FlightTrack& track, const SceneSpec& scene, int width, int height,
                     double fov_y_deg = 45.0);

}  // namespace render
}  // namespace swarm_teleop
