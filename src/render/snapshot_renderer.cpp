#include "swarm_teleop/render/snapshot_renderer.hpp"

// Mesa's OSMesa exports the whole GL 1.x API itself (libOSMesa links libglapi, not glvnd's
// libGL): the package links only OSMesa, so every gl* call goes to the OSMesa context. Linking
// glvnd's libGL as well would bind gl* to its GLX dispatch, which has no current context here.
#include <GL/osmesa.h>
#include <GL/gl.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "swarm_teleop/adapters/frames.hpp"
#include "swarm_teleop/adapters/viz_geometry.hpp"
#include "swarm_teleop/core/uav_id.hpp"

namespace swarm_teleop {
namespace render {

using adapters::nedToEnu;

namespace {


const Vec3& lightEnu() {
  static const Vec3 L = Vec3(-0.35, -0.55, 0.76).normalized();  // from the south-west, above
  return L;
}

bool finite(const Vec3& v) { return core::allFinite(v); }

void colour(const Rgb& c, double k = 1.0, double a = 1.0) {
  glColor4d(std::min(1.0, c.r * k), std::min(1.0, c.g * k), std::min(1.0, c.b * k), a);
}
void vertex(const Vec3& p) { glVertex3d(p.x(), p.y(), p.z()); }

void drawBox(const adapters::VizShape& s, const Rgb& c, double alpha) {
  const auto P = adapters::cubeCornersEnu(s);
  const core::Mat3 R = s.orientation_enu.toRotationMatrix();
  glBegin(GL_QUADS);
  for (int a = 0; a < 3; ++a) {
    const int b = (a + 1) % 3, d = (a + 2) % 3;
    for (int sgn = 0; sgn < 2; ++sgn) {
      const Vec3 n = R.col(a) * (sgn ? 1.0 : -1.0);
      colour(c, shadeFactor(n), alpha);
      const int base = sgn << a;
      const int loop[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
      for (const auto& l : loop) vertex(P[static_cast<std::size_t>(base | (l[0] << b) | (l[1] << d))]);
    }
  }
  glEnd();
}

void drawBoxOutline(const adapters::VizShape& s, const Rgb& c) {
  const auto P = adapters::cubeCornersEnu(s);
  glBegin(GL_LINES);
  colour(c);
  for (int k = 0; k < 8; ++k)
    for (int a = 0; a < 3; ++a)
      if (!(k & (1 << a))) {
        vertex(P[static_cast<std::size_t>(k)]);
        vertex(P[static_cast<std::size_t>(k | (1 << a))]);
      }
  glEnd();
}

// Lat-long sphere; shaded = false: one flat colour (a translucent VP over its own UAV then
// blends to exactly the UAV's colour).
void drawSphere(const Vec3& c, double r, const Rgb& col, double alpha, bool shaded) {
  const int kLat = 12, kLon = 24;
  for (int i = 0; i < kLat; ++i) {
    const double t0 = core::kPi * i / kLat - 0.5 * core::kPi, t1 = core::kPi * (i + 1) / kLat - 0.5 * core::kPi;
    glBegin(GL_QUAD_STRIP);
    for (int j = 0; j <= kLon; ++j) {
      const double p = 2.0 * core::kPi * j / kLon;
      for (const double t : {t0, t1}) {
        const Vec3 n(std::cos(t) * std::cos(p), std::cos(t) * std::sin(p), std::sin(t));
        colour(col, shaded ? shadeFactor(n) : 1.0, alpha);
        vertex(c + r * n);
      }
    }
    glEnd();
  }
}

// Vertical cylinder (the VizShape kCylinder: scale = (2R, 2R, height)).
void drawCylinder(const adapters::VizShape& s, const Rgb& col, double alpha) {
  const int kSeg = 32;
  const double r = 0.5 * s.scale_m.x(), h = 0.5 * s.scale_m.z();
  const Vec3& c = s.center_enu_m;
  glBegin(GL_QUADS);
  for (int j = 0; j < kSeg; ++j) {
    const double p0 = 2.0 * core::kPi * j / kSeg, p1 = 2.0 * core::kPi * (j + 1) / kSeg;
    const Vec3 n0(std::cos(p0), std::sin(p0), 0.0), n1(std::cos(p1), std::sin(p1), 0.0);
    colour(col, shadeFactor((n0 + n1).normalized()), alpha);
    vertex(c + r * n0 - h * Vec3::UnitZ());
    vertex(c + r * n1 - h * Vec3::UnitZ());
    vertex(c + r * n1 + h * Vec3::UnitZ());
    vertex(c + r * n0 + h * Vec3::UnitZ());
  }
  glEnd();
  for (const double sz : {-1.0, 1.0}) {
    glBegin(GL_TRIANGLE_FAN);
    colour(col, shadeFactor(sz * Vec3::UnitZ()), alpha);
    vertex(c + sz * h * Vec3::UnitZ());
    for (int j = 0; j <= kSeg; ++j) {
      const double p = 2.0 * core::kPi * j / kSeg;
      vertex(c + Vec3(r * std::cos(p), r * std::sin(p), sz * h));
    }
    glEnd();
  }
}

// An arrow from a to b: a line shaft and a cone head (viz_node's head length min(0.3, 0.3 L)).
void drawArrow(const Vec3& a, const Vec3& b, const Rgb& col, double width_px) {
  const Vec3 d = b - a;
  const double L = d.norm();
  if (!(L > 1e-3)) return;
  const Vec3 u = d / L;
  const double head = std::min(0.3, 0.3 * L), rad = 0.35 * head;
  const Vec3 base = b - head * u;
  glLineWidth(static_cast<float>(width_px));
  glBegin(GL_LINES);
  colour(col);
  vertex(a);
  vertex(base);
  glEnd();
  Vec3 e1 = u.cross(Vec3::UnitZ());
  if (e1.norm() < 1e-6) e1 = u.cross(Vec3::UnitX());
  e1.normalize();
  const Vec3 e2 = u.cross(e1);
  glBegin(GL_TRIANGLE_FAN);
  colour(col);
  vertex(b);
  for (int j = 0; j <= 16; ++j) {
    const double p = 2.0 * core::kPi * j / 16;
    const Vec3 n = std::cos(p) * e1 + std::sin(p) * e2;
    colour(col, shadeFactor((n + u).normalized()));
    vertex(base + rad * n);
  }
  glEnd();
}

// ---- the 5x7 font: 7 rows of 5 bits (bit 4 = left column)
struct Glyph {
  char c;
  std::uint8_t rows[7];
};
constexpr Glyph kFont[] = {
    {'0', {0x0E, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0E}}, {'1', {0x04, 0x0C, 0x04, 0x04, 0x04, 0x04, 0x0E}},
    {'2', {0x0E, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1F}}, {'3', {0x1F, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0E}},
    {'4', {0x02, 0x06, 0x0A, 0x12, 0x1F, 0x02, 0x02}}, {'5', {0x1F, 0x10, 0x1E, 0x01, 0x01, 0x11, 0x0E}},
    {'6', {0x06, 0x08, 0x10, 0x1E, 0x11, 0x11, 0x0E}}, {'7', {0x1F, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08}},
    {'8', {0x0E, 0x11, 0x11, 0x0E, 0x11, 0x11, 0x0E}}, {'9', {0x0E, 0x11, 0x11, 0x0F, 0x01, 0x02, 0x0C}},
    {'.', {0x00, 0x00, 0x00, 0x00, 0x00, 0x0C, 0x0C}}, {'s', {0x00, 0x00, 0x0E, 0x10, 0x0E, 0x01, 0x1E}},
    {'t', {0x08, 0x08, 0x1C, 0x08, 0x08, 0x09, 0x06}}, {'=', {0x00, 0x00, 0x1F, 0x00, 0x1F, 0x00, 0x00}},
    {'E', {0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x1F}}, {'J', {0x07, 0x02, 0x02, 0x02, 0x02, 0x12, 0x0C}},
    {'-', {0x00, 0x00, 0x00, 0x1F, 0x00, 0x00, 0x00}},
};

const Glyph* glyph(char c) {
  for (const auto& g : kFont)
    if (g.c == c) return &g;
  return nullptr;
}

std::uint8_t toByte(double v) { return static_cast<std::uint8_t>(std::lround(std::clamp(v, 0.0, 1.0) * 255.0)); }

void fillRect(Image& img, int x0, int y0, int w, int h, Rgb c, double alpha) {
  for (int y = std::max(0, y0); y < std::min(img.height, y0 + h); ++y)
    for (int x = std::max(0, x0); x < std::min(img.width, x0 + w); ++x) {
      std::uint8_t* p = img.at(x, y);
      const float cc[3] = {c.r, c.g, c.b};
      for (int k = 0; k < 3; ++k) p[k] = toByte(alpha * cc[k] + (1.0 - alpha) * p[k] / 255.0);
    }
}

}  // namespace

Rgb uavColour(int i) {  // the one palette of rviz and the snapshots (adapters/viz_geometry.hpp)
  const adapters::VizColour c = adapters::uavPaletteColour(i);
  return {static_cast<float>(c.r), static_cast<float>(c.g), static_cast<float>(c.b)};
}

double shadeFactor(const Vec3& normal_enu) { return 0.62 + 0.38 * std::max(0.0, normal_enu.dot(lightEnu())); }

void RenderStyle::validate() const {
  core::requireInRange("render.obstacle_alpha", obstacle_alpha, 0.0, 1.0);
  core::requireInRange("render.vp_alpha", vp_alpha, 0.0, 1.0);
  core::requireAbove("render.body_radius_m", body_radius_m, 0.0, 5.0);
  core::requireAbove("render.body_height_m", body_height_m, 0.0, 1.0);
  core::requireAbove("render.vp_diameter_m", vp_diameter_m, 0.0, 5.0);
  core::requireInRange("render.q_scale", q_scale, 0.1, 1000.0);
  core::requireInRange("render.force_scale_m_per_N", force_scale_m_per_N, 0.0, 100.0);
  core::requireInRange("render.anchor_height_m", anchor_height_m, -100.0, 100.0);
  core::requireAbove("render.plane_size_m", plane_size_m, 0.0, 1e4);
  core::requireAbove("render.grid_spacing_m", grid_spacing_m, 0.0, 100.0);
  core::requireAbove("render.grid_half_size_m", grid_half_size_m, 0.0, 1e4);
  core::requireInRange("render.text_scale", text_scale, 0, 16);
  core::requireInRange("render.supersample", supersample, 1, 4);
  core::requireAbove("render.line_width_px", line_width_px, 0.0, 20.0);
  for (const Rgb* c : {&background, &floor, &grid, &obstacle})
    core::requireAllInRange("render.colour", Vec3(c->r, c->g, c->b), 0.0, 1.0);
}

struct SnapshotRenderer::Impl {
  OSMesaContext ctx = nullptr;
  int w = 0, h = 0;
  std::vector<std::uint8_t> buffer;  // OSMesa's colour buffer (bottom row first)
  std::vector<std::uint8_t> pixels;  // glReadPixels copy
  ~Impl() {
    if (ctx) OSMesaDestroyContext(ctx);
  }
};

SnapshotRenderer::SnapshotRenderer(const RenderStyle& style) : style_(style), impl_(std::make_unique<Impl>()) {
  style_.validate();
}
SnapshotRenderer::~SnapshotRenderer() = default;

namespace {

/// Where the opaque pass drew each UAV (ENU), for the edges and the device's anchor.
struct TeamLayout {
  std::vector<Vec3> pos_enu;
  std::vector<bool> drawn;
  Vec3 centroid = Vec3::Zero();
  int n_pos = 0;
};

/// The floor (planes as opaque slabs, pushed back in depth so the grid and trails win) and the grid.
void drawFloor(const FlightFrame& frame, const Camera& cam, const RenderStyle& st,
               const adapters::VizPlaneParams& plane, double lw) {
  glEnable(GL_POLYGON_OFFSET_FILL);
  glPolygonOffset(1.f, 1.f);
  for (const auto& o : frame.obstacles)
    if (o.kind() == core::ObstacleKind::kPlane) drawBox(adapters::obstacleShapeEnu(o, plane), st.floor, 1.0);
  glDisable(GL_POLYGON_OFFSET_FILL);
  if (st.draw_grid) {
    // Centred on the floor (a horizontal plane) when there is one, so it stays on the slab;
    // else under the camera's target.
    Vec3 c = nedToEnu(cam.target_ned_m);
    for (const auto& o : frame.obstacles)
      if (o.kind() == core::ObstacleKind::kPlane && std::abs(o.size_m().z()) > 0.999) c = nedToEnu(o.center_ned_m());
    const double g = st.grid_spacing_m, half = st.grid_half_size_m;
    const double cx = std::round(c.x() / g) * g, cy = std::round(c.y() / g) * g;
    glLineWidth(static_cast<float>(std::max(1.0, 0.5 * lw)));
    glBegin(GL_LINES);
    colour(st.grid);
    for (double k = -half; k <= half + 1e-9; k += g) {
      vertex(Vec3(cx + k, cy - half, 0.002));
      vertex(Vec3(cx + k, cy + half, 0.002));
      vertex(Vec3(cx - half, cy + k, 0.002));
      vertex(Vec3(cx + half, cy + k, 0.002));
    }
    glEnd();
  }

}

/// The UAVs (opaque): bodies, arms, heading ticks and trails.
TeamLayout drawUavs(const FlightFrame& frame, const RenderStyle& st, const Vec3& eye, double lw) {
  const double r = st.body_radius_m, hh = 0.5 * st.body_height_m;
  const Rgb dark{0.12f, 0.12f, 0.12f};
  TeamLayout L;
  L.pos_enu.resize(frame.uavs.size());
  L.drawn.assign(frame.uavs.size(), false);
  for (std::size_t i = 0; i < frame.uavs.size(); ++i) {
    const UavFrame& u = frame.uavs[i];
    if (!u.valid || !finite(u.pos_ned_m) || !core::allFinite(u.R_ned_frd)) continue;
    L.drawn[i] = true;
    const Vec3 p = nedToEnu(u.pos_ned_m);
    L.pos_enu[i] = p;
    L.centroid += p;
    ++L.n_pos;
    const core::Mat3 R = adapters::rotationNedFrdToEnuFlu(u.R_ned_frd);
    const Rgb c = uavColour(static_cast<int>(i));
    const int kSeg = 32;
    auto rim = [&](int j, double z) {
      const double a = 2.0 * core::kPi * j / kSeg;
      return Vec3(p + R * Vec3(r * std::cos(a), r * std::sin(a), z));
    };
    glBegin(GL_QUADS);  // side
    colour(c, 0.75);
    for (int j = 0; j < kSeg; ++j) {
      vertex(rim(j, -hh));
      vertex(rim(j + 1, -hh));
      vertex(rim(j + 1, hh));
      vertex(rim(j, hh));
    }
    glEnd();
    for (const double z : {-hh, hh}) {  // bottom (darker), top (exactly the palette colour)
      glBegin(GL_TRIANGLE_FAN);
      colour(c, z > 0 ? 1.0 : 0.55);
      vertex(p + R * Vec3(0, 0, z));
      for (int j = 0; j <= kSeg; ++j) vertex(rim(j, z));
      glEnd();
    }
    // Arms (an X) and the heading tick on the top face, clear of the centre.
    const double zt = hh + 0.004;
    glLineWidth(static_cast<float>(lw));
    glBegin(GL_LINES);
    colour(dark);
    for (int k = 0; k < 4; ++k) {
      const double a = core::kPi * (0.25 + 0.5 * k);
      vertex(p + R * Vec3(0.45 * r * std::cos(a), 0.45 * r * std::sin(a), zt));
      vertex(p + R * Vec3(r * std::cos(a), r * std::sin(a), zt));
    }
    glEnd();
    glLineWidth(static_cast<float>(1.5 * lw));
    glBegin(GL_LINES);
    colour(dark);
    vertex(p + R * Vec3(0.55 * r, 0, zt));
    vertex(p + R * Vec3(1.5 * r, 0, zt));
    glEnd();
    // Trail, drawn 5 cm farther from the eye than it is: a trail often lies (within a few cm)
    // under an edge of G, as a UAV follows the one ahead of it, and the edge must win there.
    if (u.trail_ned_m.size() >= 2) {
      glLineWidth(static_cast<float>(lw));
      glBegin(GL_LINE_STRIP);
      colour(c);
      for (const Vec3& q : u.trail_ned_m)
        if (finite(q)) {
          const Vec3 qe = nedToEnu(q);
          vertex(qe + 0.05 * (qe - eye).normalized());
        }
      glEnd();
    }
  }

  return L;
}

/// The edges of G between the rims, coloured by the strain of phi^c (eq. (11)).
void drawEdges(const FlightFrame& frame, const RenderStyle& st, const TeamLayout& L, double lw) {
  const double r = st.body_radius_m;
  const std::vector<Vec3>& pos_enu = L.pos_enu;
  const std::vector<bool>& drawn = L.drawn;
  glLineWidth(static_cast<float>(1.5 * lw));
  glBegin(GL_LINES);
  for (const auto& e : frame.edges) {
    if (e.i < 0 || e.j < 0 || static_cast<std::size_t>(e.i) >= drawn.size() ||
        static_cast<std::size_t>(e.j) >= drawn.size() || !drawn[static_cast<std::size_t>(e.i)] ||
        !drawn[static_cast<std::size_t>(e.j)])
      continue;
    const Vec3 a = pos_enu[static_cast<std::size_t>(e.i)], b = pos_enu[static_cast<std::size_t>(e.j)];
    const double d = (b - a).norm();
    if (d <= 2.0 * r) continue;
    const auto ec = adapters::edgeColour(d, e.limits);
    const Vec3 u = (b - a) / d;
    glColor4d(ec.r, ec.g, ec.b, 1.0);
    vertex(a + r * u);
    vertex(b - r * u);
  }
  glEnd();

}

/// The master: q (scaled) from above the team, tau and f_human at the tip.
void drawDevice(const FlightFrame& frame, const RenderStyle& st, const TeamLayout& L, double lw) {
  const Vec3& centroid = L.centroid;
  const int n_pos = L.n_pos;
  if (st.draw_device && frame.device.valid && finite(frame.device.q_m) && n_pos > 0) {
    const Vec3 anchor = centroid / n_pos + Vec3(0, 0, st.anchor_height_m);
    const Vec3 tip = anchor + st.q_scale * nedToEnu(frame.device.q_m);
    // Dark, not viz_node's white: the snapshot's background is light.
    drawArrow(anchor, tip, {0.2f, 0.2f, 0.2f}, 1.5 * lw);
    drawSphere(tip, 0.075, {0.2f, 0.2f, 0.2f}, 1.0, true);
    if (finite(frame.device.tau_N))
      drawArrow(tip, tip + st.force_scale_m_per_N * nedToEnu(frame.device.tau_N), {0.9f, 0.1f, 0.9f}, 1.5 * lw);
    if (finite(frame.device.f_human_N))
      drawArrow(tip, tip + st.force_scale_m_per_N * nedToEnu(frame.device.f_human_N), {0.1f, 0.9f, 0.9f}, 1.5 * lw);
  }

}

/// The translucent pass: obstacles and VPs, far to near, without depth writes.
void drawTranslucent(const FlightFrame& frame, const RenderStyle& st, const adapters::VizPlaneParams& plane,
                     const Vec3& eye, double lw) {
  struct Item {
    double dist;
    int obstacle;  // index, or -1 - uav index for a VP
  };
  std::vector<Item> items;
  std::vector<adapters::VizShape> shapes(frame.obstacles.size());
  for (std::size_t k = 0; k < frame.obstacles.size(); ++k) {
    if (frame.obstacles[k].kind() == core::ObstacleKind::kPlane) continue;
    shapes[k] = adapters::obstacleShapeEnu(frame.obstacles[k], plane);
    items.push_back({(shapes[k].center_enu_m - eye).norm(), static_cast<int>(k)});
  }
  for (std::size_t i = 0; i < frame.uavs.size(); ++i)
    if (frame.uavs[i].has_vp && finite(frame.uavs[i].vp_ned_m))
      items.push_back({(nedToEnu(frame.uavs[i].vp_ned_m) - eye).norm(), -1 - static_cast<int>(i)});
  std::sort(items.begin(), items.end(), [](const Item& a, const Item& b) { return a.dist > b.dist; });
  const bool opaque_obstacles = st.obstacle_alpha >= 1.0;
  glEnable(GL_BLEND);
  glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
  for (const Item& it : items) {
    if (it.obstacle >= 0) {
      const auto& s = shapes[static_cast<std::size_t>(it.obstacle)];
      glDepthMask(opaque_obstacles ? GL_TRUE : GL_FALSE);
      if (s.type == adapters::VizShape::Type::kCube) {
        drawBox(s, st.obstacle, st.obstacle_alpha);
        glLineWidth(static_cast<float>(0.75 * lw));
        drawBoxOutline(s, {0.3f, 0.28f, 0.25f});
      } else if (s.type == adapters::VizShape::Type::kSphere) {
        drawSphere(s.center_enu_m, 0.5 * s.scale_m.x(), st.obstacle, st.obstacle_alpha, true);
      } else {
        drawCylinder(s, st.obstacle, st.obstacle_alpha);
      }
    } else {
      const int i = -1 - it.obstacle;
      glDepthMask(GL_FALSE);
      drawSphere(nedToEnu(frame.uavs[static_cast<std::size_t>(i)].vp_ned_m), 0.5 * st.vp_diameter_m, uavColour(i),
                 st.vp_alpha, false);
    }
  }
  glDepthMask(GL_TRUE);
  glDisable(GL_BLEND);
  glFinish();

}

/// The time, the energy reservoir and the UAVs' colours over the image.
void drawOverlay(Image& img, const FlightFrame& frame, const RenderStyle& st) {
  if (st.draw_text) {
    const int s = st.text_scale > 0 ? st.text_scale : std::max(1, img.height / 240);
    char buf[64];
    std::snprintf(buf, sizeof(buf), "t=%.2fs", frame.t_s);
    std::string l1 = buf, l2;
    if (frame.device.valid && std::isfinite(frame.device.energy_J)) {
      std::snprintf(buf, sizeof(buf), "E=%.2fJ", frame.device.energy_J);
      l2 = buf;
    }
    const int pad = 2 * s, lh = 9 * s;
    const int w = 6 * s * static_cast<int>(std::max(l1.size(), l2.size())) + 2 * pad;
    fillRect(img, pad, pad, w, (l2.empty() ? lh : 2 * lh) + pad, {1.f, 1.f, 1.f}, 0.75);
    drawText(img, 2 * pad, 2 * pad, l1, s, {0.08f, 0.08f, 0.08f});
    if (!l2.empty()) drawText(img, 2 * pad, 2 * pad + lh, l2, s, {0.08f, 0.08f, 0.08f});
    // Legend: each UAV's number in its colour, top right (up to 16).
    const int nl = std::min<int>(16, static_cast<int>(frame.uavs.size()));
    int lx = img.width - pad;
    for (int i = nl - 1; i >= 0; --i) {
      const std::string id = core::to_string(core::UavId::ofIndex(i));
      const int cw = 6 * s * static_cast<int>(id.size()) + 2 * s;
      lx -= cw;
      fillRect(img, lx - s, pad, cw, lh + pad, {1.f, 1.f, 1.f}, 0.75);
      drawText(img, lx, 2 * pad, id, s, uavColour(i));
    }
  }
}

}  // namespace

Image SnapshotRenderer::render(const FlightFrame& frame, const Camera& cam) {
  cam.validate();
  const int ss = style_.supersample;
  const int W = cam.width * ss, H = cam.height * ss;
  beginFrame(W, H, cam);
  const RenderStyle& st = style_;
  const double lw = st.line_width_px * ss;
  const adapters::VizPlaneParams plane{st.plane_size_m, 0.02};
  const Vec3 eye = nedToEnu(cam.eye_ned_m);
  drawFloor(frame, cam, st, plane, lw);
  const TeamLayout team = drawUavs(frame, st, eye, lw);
  drawEdges(frame, st, team, lw);
  drawDevice(frame, st, team, lw);
  drawTranslucent(frame, st, plane, eye, lw);
  glFinish();
  Image img = readBack(W, H, ss, cam);
  if (st.draw_text) drawOverlay(img, frame, st);
  return img;
}

// The OSMesa context on a W x H buffer, cleared, with the camera's matrices.
void SnapshotRenderer::beginFrame(int W, int H, const Camera& cam) {
  Impl& im = *impl_;
  if (!im.ctx) {
    im.ctx = OSMesaCreateContextExt(OSMESA_RGBA, 24, 0, 0, nullptr);
    if (!im.ctx) throw RenderError("OSMesaCreateContextExt(OSMESA_RGBA, depth 24) failed");
  }
  if (W != im.w || H != im.h) {
    im.buffer.assign(static_cast<std::size_t>(W) * H * 4, 0);
    im.w = W, im.h = H;
  }
  if (!OSMesaMakeCurrent(im.ctx, im.buffer.data(), GL_UNSIGNED_BYTE, W, H))
    throw RenderError("OSMesaMakeCurrent failed for " + std::to_string(W) + "x" + std::to_string(H));

  const RenderStyle& st = style_;
  glViewport(0, 0, W, H);
  glClearColor(st.background.r, st.background.g, st.background.b, 1.f);
  glClearDepth(1.0);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  glDisable(GL_LIGHTING);
  glDisable(GL_CULL_FACE);
  glShadeModel(GL_SMOOTH);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LEQUAL);
  glDepthMask(GL_TRUE);
  glDisable(GL_BLEND);
  glMatrixMode(GL_PROJECTION);
  const core::Mat4 P = cam.projection(), V = cam.view();  // column-major, as glLoadMatrixd wants
  glLoadMatrixd(P.data());
  glMatrixMode(GL_MODELVIEW);
  glLoadMatrixd(V.data());

}

// Read back (bottom row first), flip, box-filter ss x ss down.
Image SnapshotRenderer::readBack(int W, int H, int ss, const Camera& cam) {
  Impl& im = *impl_;
  im.pixels.resize(static_cast<std::size_t>(W) * H * 4);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(0, 0, W, H, GL_RGBA, GL_UNSIGNED_BYTE, im.pixels.data());
  if (glGetError() != GL_NO_ERROR) throw RenderError("OpenGL reported an error while rendering the snapshot");
  Image img;
  img.width = cam.width;
  img.height = cam.height;
  img.rgba.assign(static_cast<std::size_t>(img.width) * img.height * 4, 255);
  const int n = ss * ss;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      int sum[3] = {0, 0, 0};
      for (int dy = 0; dy < ss; ++dy) {
        const int row = H - 1 - (y * ss + dy);  // GL row 0 is the bottom
        const std::uint8_t* p = &im.pixels[(static_cast<std::size_t>(row) * W + x * ss) * 4];
        for (int dx = 0; dx < ss; ++dx)
          for (int k = 0; k < 3; ++k) sum[k] += p[dx * 4 + k];
      }
      std::uint8_t* o = img.at(x, y);
      for (int k = 0; k < 3; ++k) o[k] = static_cast<std::uint8_t>((sum[k] + n / 2) / n);
    }

  return img;
}

int drawText(Image& img, int x, int y, const std::string& text, int scale, Rgb c) {
  const std::uint8_t col[3] = {toByte(c.r), toByte(c.g), toByte(c.b)};
  int cx = x;
  for (const char ch : text) {
    if (const Glyph* g = glyph(ch)) {
      for (int row = 0; row < 7; ++row)
        for (int bit = 0; bit < 5; ++bit)
          if (g->rows[row] & (0x10 >> bit))
            for (int dy = 0; dy < scale; ++dy)
              for (int dx = 0; dx < scale; ++dx) {
                const int px = cx + bit * scale + dx, py = y + row * scale + dy;
                if (px < 0 || py < 0 || px >= img.width || py >= img.height) continue;
                std::uint8_t* p = img.at(px, py);
                p[0] = col[0], p[1] = col[1], p[2] = col[2];
              }
    }
    cx += 6 * scale;
  }
  return cx - x;
}

}  // namespace render
}  // namespace swarm_teleop
