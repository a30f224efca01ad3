// Headless snapshots of a flight: OSMesa (Mesa's off-screen OpenGL, no X server, no GPU)
// renders a FlightFrame with legacy fixed-function OpenGL into an RGBA buffer, written as PNG
// with libpng. The same view as rviz's (nodes/viz_node.cpp, docs/ros.md), same geometry and
// colours (adapters/viz_geometry.hpp: obstacle shapes NED -> ENU, edge colour by the strain of
// phi^c, eq. (11); the UAV palette of viz_node):
//   floor      each plane obstacle as viz_node's slab (plane_size_m), and a ground grid at
//              altitude 0 (grid_spacing_m) over it;
//   obstacles  boxes / spheres / cylinders, flat-shaded per face (shadeFactor), translucent
//              (obstacle_alpha), with dark outlines on boxes;
//   UAVs       a flat disc of the collision radius in the body attitude, one palette colour per
//              UAV (top face exactly uavColour(i)), a dark X of the arms and a dark heading tick
//              (both off the disc's centre, so the centre pixels are the UAV's colour);
//   VPs        translucent spheres in the UAV's colour;
//   edges      lines of G between the UAVs' rims, green at d_des -> yellow -> red at d_col/d_sep;
//   trails     lines of the last TrailParams::length_s seconds in the UAV's colour;
//   master     the arrow of q (x q_scale) from anchor_height_m above the team's centroid, a dark
//              ball at the tip (dark: the background is light), tau (magenta) and f_human (cyan) from the tip (x force_scale);
//   overlay    "t=12.34s" and "E=0.50J" top left, the UAV numbers in their colours top right
//              (a built-in 5x7 bitmap font; digits, ". s t = E J -" and space).
// Rendering is at supersample x the size and box-filtered down (antialiasing without
// multisample visuals, which OSMesa does not offer).
//
// The renderer draws in world ENU (z up); the camera (render/camera.hpp) is given in NED and
// its project() is the exact mapping the tests check pixels against.
// Images: row 0 = top, RGBA 8 bit, alpha 255 (opaque). Units: metres, colours in [0, 1].
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "swarm_teleop/render/camera.hpp"
#include "swarm_teleop/render/flight_frame.hpp"

namespace swarm_teleop {
namespace render {

struct Rgb {
  float r = 0.f, g = 0.f, b = 0.f;
};

/// UAV i's colour (0-based): viz_node's palette (kPalette in nodes/viz_node.cpp), cyclic.
Rgb uavColour(int i);
/// Face brightness under the renderer's fixed light: 0.62 + 0.38 max(0, n . L), L a unit ENU
/// direction from the south-west and above. n: unit outward face normal, ENU.
double shadeFactor(const Vec3& normal_enu);

struct RenderStyle {
  Rgb background{0.86f, 0.89f, 0.93f};
  Rgb floor{0.70f, 0.70f, 0.68f};
  Rgb grid{0.55f, 0.55f, 0.53f};
  Rgb obstacle{0.62f, 0.58f, 0.52f};   ///< viz_node's obstacle colour
  double obstacle_alpha = 0.5;         ///< [0, 1]; 1 = opaque (UAVs behind a wall stay visible)
  double vp_alpha = 0.35;              ///< [0, 1], viz_node's
  double body_radius_m = 0.25;         ///< (0, 5], the Bullet collision radius
  double body_height_m = 0.06;         ///< (0, 1]
  double vp_diameter_m = 0.3;          ///< (0, 5]
  double q_scale = 50.0;               ///< [0.1, 1000], viz_node's ~q_scale
  double force_scale_m_per_N = 0.3;    ///< [0, 100]
  double anchor_height_m = 1.5;        ///< [-100, 100]
  double plane_size_m = 30.0;          ///< (0, 1e4], viz_node's slab of a plane
  bool draw_grid = true;
  double grid_spacing_m = 1.0;         ///< (0, 100]
  double grid_half_size_m = 15.0;      ///< (0, 1e4]; centred on the floor plane's point (else the target)
  bool draw_device = true;
  bool draw_text = true;
  int text_scale = 0;                  ///< [0, 16] pixels per font dot; 0 = from the image height
  int supersample = 2;                 ///< [1, 4]
  double line_width_px = 2.0;          ///< (0, 20], edges get 1.5x, the grid 0.5x
  /// Throws core::ParamError naming "render.<field>".
  void validate() const;
};

/// An 8-bit RGBA image, row 0 at the top.
struct Image {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgba;  ///< width * height * 4
  const std::uint8_t* at(int x, int y) const { return &rgba[(static_cast<std::size_t>(y) * width + x) * 4]; }
  std::uint8_t* at(int x, int y) { return &rgba[(static_cast<std::size_t>(y) * width + x) * 4]; }
};

class RenderError : public std::runtime_error {
 public:
  explicit RenderError(const std::string& what) : std::runtime_error(what) {}
};

/// Owns one OSMesa context (created on the first render, resized when the camera's image size
/// changes). Not thread-safe; one instance per thread.
class SnapshotRenderer {
 public:
  explicit SnapshotRenderer(const RenderStyle& style = {});  ///< validates the style
  ~SnapshotRenderer();
  SnapshotRenderer(const SnapshotRenderer&) = delete;
  SnapshotRenderer& operator=(const SnapshotRenderer&) = delete;

  /// Renders `frame` seen by `cam` (validated) into a cam.width x cam.height image. Non-finite
  /// positions in the frame are skipped (not drawn). Throws RenderError when OSMesa fails.
  Image render(const FlightFrame& frame, const Camera& cam);
  const RenderStyle& style() const { return style_; }

 private:
  void beginFrame(int width_px, int height_px, const Camera& cam);
  Image readBack(int width_px, int height_px, int supersample, const Camera& cam);

  struct Impl;
  RenderStyle style_;
  std::unique_ptr<Impl> impl_;
};

/// Draws `text` with the built-in 5x7 font, top-left corner at (x, y), `scale` px per dot.
/// Characters outside the font are blank. Returns the width drawn [px].
int drawText(Image& img, int x, int y, const std::string& text, int scale, Rgb colour);

/// PNG, 8-bit RGB (the image is opaque; alpha is dropped), libpng default compression. Throws
/// std::runtime_error naming the file on an I/O or libpng failure.
void writePng(const std::string& path, const Image& img);
/// Reads an 8-bit RGB or RGBA PNG (alpha 255 when absent). Throws std::runtime_error.
Image readPng(const std::string& path);

}  // namespace render
}  // namespace swarm_teleop
