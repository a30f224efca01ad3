// The OSMesa snapshot renderer (docs/pictures.md): real OSMesa, no X server. Every test checks
// the CONTENT of the pixels against the camera's own projection (render::Camera::project, the
// matrices handed to OpenGL), so an empty or misplaced drawing fails.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>

#include "swarm_teleop/render/camera.hpp"
#include "swarm_teleop/render/flight_frame.hpp"
#include "swarm_teleop/render/snapshot_renderer.hpp"
#include "swarm_teleop/sim/scenario.hpp"

namespace fs = std::filesystem;
namespace st = swarm_teleop;
using st::core::Vec3;
using namespace st::render;

namespace {

fs::path tmpDir(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("test_snapshot_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

struct Px {
  int r, g, b;
};
Px pixel(const Image& img, int x, int y) {
  const std::uint8_t* p = img.at(x, y);
  return {p[0], p[1], p[2]};
}
Px toPx(const Rgb& c, double k = 1.0) {
  auto b = [k](float v) { return static_cast<int>(std::lround(std::min(1.0, v * k) * 255.0)); };
  return {b(c.r), b(c.g), b(c.b)};
}
int diff(const Px& a, const Px& b) { return std::max({std::abs(a.r - b.r), std::abs(a.g - b.g), std::abs(a.b - b.b)}); }

// Pixels of the whole image within `tol` of colour c.
int countColour(const Image& img, const Px& c, int tol) {
  int n = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) n += diff(pixel(img, x, y), c) <= tol;
  return n;
}

// Smallest colour distance to c within a (2 rad + 1)^2 window around (x, y).
int nearestColour(const Image& img, double xf, double yf, const Px& c, int rad) {
  int best = 1000;
  const int x0 = static_cast<int>(std::floor(xf)), y0 = static_cast<int>(std::floor(yf));
  for (int y = y0 - rad; y <= y0 + rad; ++y)
    for (int x = x0 - rad; x <= x0 + rad; ++x)
      if (x >= 0 && y >= 0 && x < img.width && y < img.height) best = std::min(best, diff(pixel(img, x, y), c));
  return best;
}

RenderStyle plainStyle() {
  RenderStyle s;
  s.draw_grid = false;
  s.draw_text = false;
  s.draw_device = false;
  return s;
}

// Four UAVs on a 2 m square at 1.5 m altitude around (N, E) = (0, 0), level, VPs on them, K4.
FlightFrame squareFrame() {
  FlightFrame f;
  f.t_s = 1.25;
  const Vec3 pos[4] = {{-1, -1, -1.5}, {-1, 1, -1.5}, {1, 1, -1.5}, {1, -1, -1.5}};
  for (const Vec3& p : pos) {
    UavFrame u;
    u.valid = true;
    u.pos_ned_m = p;
    u.has_vp = true;
    u.vp_ned_m = p;
    f.uavs.push_back(u);
  }
  return f;
}

Camera obliqueCamera(int w = 320, int h = 240) {
  Camera c;
  c.eye_ned_m = Vec3(-7.0, -3.0, -8.0);
  c.target_ned_m = Vec3(0.0, 0.0, -1.5);
  c.width = w;
  c.height = h;
  c.fov_y_deg = 45.0;
  c.near_m = 0.5;
  c.far_m = 100.0;
  return c;
}

// The centre of a UAV's top face (the disc is body_height_m thick, level: top = up by h/2).
Vec3 topCentre(const UavFrame& u, const RenderStyle& s) { return u.pos_ned_m - Vec3(0, 0, 0.5 * s.body_height_m); }

}  // namespace

TEST(SnapshotCamera, TargetProjectsToTheImageCentreAndUpIsUp) {
  const Camera c = obliqueCamera();
  const auto p = c.project(c.target_ned_m);
  std::printf("target -> (%.3f, %.3f) px, depth %.4f\n", p.x_px, p.y_px, p.depth);
  EXPECT_NEAR(p.x_px, 160.0, 1e-9);
  EXPECT_NEAR(p.y_px, 120.0, 1e-9);
  EXPECT_TRUE(p.on_image);
  // 1 m higher (NED z more negative) is higher on the image (smaller row).
  EXPECT_LT(c.project(c.target_ned_m - Vec3(0, 0, 1)).y_px, p.y_px - 5.0);
  // Behind the eye is not in front.
  EXPECT_FALSE(c.project(c.eye_ned_m + (c.eye_ned_m - c.target_ned_m)).in_front);
}

TEST(SnapshotRenderer, EmptyFrameIsBackgroundOnly) {
  SnapshotRenderer r(plainStyle());
  const Image img = r.render(FlightFrame{}, obliqueCamera());
  const Px bg = toPx(r.style().background);
  const int n = countColour(img, bg, 0);
  std::printf("background pixels %d of %d\n", n, img.width * img.height);
  EXPECT_EQ(n, img.width * img.height);
}

TEST(SnapshotRenderer, EachUavIsDrawnInItsColourAtItsProjectedPosition) {
  for (int ss : {1, 2}) {
    RenderStyle style = plainStyle();
    style.supersample = ss;
    SnapshotRenderer r(style);
    const FlightFrame f = squareFrame();
    const Camera cam = obliqueCamera();
    const Image img = r.render(f, cam);
    const Px bg = toPx(style.background);
    for (std::size_t i = 0; i < f.uavs.size(); ++i) {
      const Px c = toPx(uavColour(static_cast<int>(i)));
      const auto p = cam.project(topCentre(f.uavs[i], style));
      ASSERT_TRUE(p.on_image);
      const Px got = pixel(img, static_cast<int>(p.x_px), static_cast<int>(p.y_px));
      const int n = countColour(img, c, 6);
      // Disc radius on the image: project a rim point.
      const double r_px = (Vec3(cam.project(topCentre(f.uavs[i], style) + Vec3(0, style.body_radius_m, 0)).x_px,
                                0, 0) - Vec3(p.x_px, 0, 0)).norm();
      std::printf("ss %d uav%zu at (%.1f, %.1f) px: (%d,%d,%d), expected (%d,%d,%d); %d pixels of its colour, "
                  "disc radius ~%.1f px\n", ss, i + 1, p.x_px, p.y_px, got.r, got.g, got.b, c.r, c.g, c.b, n, r_px);
      EXPECT_LE(diff(got, c), 6) << "uav" << i + 1;
      EXPECT_GT(diff(got, bg), 40);
      // The whole centre of the disc (well inside the arms' X) is the UAV's colour.
      EXPECT_LE(nearestColour(img, p.x_px, p.y_px, c, 0), 6);
      EXPECT_GT(n, 20) << "too few pixels of uav" << i + 1 << "'s colour";
    }
  }
}

TEST(SnapshotRenderer, BackgroundAwayFromTheScene) {
  SnapshotRenderer r(plainStyle());
  const FlightFrame f = squareFrame();
  const Camera cam = obliqueCamera();
  const Image img = r.render(f, cam);
  const Px bg = toPx(r.style().background);
  // Points in the air 2.5 m beside the team (all on the image) and the image corners.
  int checked = 0;
  for (const Vec3& q : {Vec3(0, 3.5, -1.5), Vec3(0, -3.5, -1.5), Vec3(3.5, 0, -1.5), Vec3(-3.5, 0, -1.5), Vec3(0, 0, -4)}) {
    const auto p = cam.project(q);
    ASSERT_TRUE(p.on_image) << q.transpose();
    ++checked;
    EXPECT_EQ(diff(pixel(img, static_cast<int>(p.x_px), static_cast<int>(p.y_px)), bg), 0);
  }
  for (const auto& xy : {std::array<int, 2>{0, 0}, {img.width - 1, 0}, {0, img.height - 1}, {img.width - 1, img.height - 1}})
    EXPECT_EQ(diff(pixel(img, xy[0], xy[1]), bg), 0);
  const int nbg = countColour(img, bg, 0);
  std::printf("%d projected free-space points checked; background %d of %d pixels\n", checked, nbg, img.width * img.height);
  EXPECT_EQ(checked, 5);
  EXPECT_GT(nbg, img.width * img.height / 2);
  EXPECT_LT(nbg, img.width * img.height);  // something was drawn
}

TEST(SnapshotRenderer, MovingAUavMovesItsPixels) {
  SnapshotRenderer r(plainStyle());
  FlightFrame f = squareFrame();
  f.uavs[1].has_vp = false;
  const Camera cam = obliqueCamera();
  const Px bg = toPx(r.style().background), c = toPx(uavColour(1));
  const Image a = r.render(f, cam);
  const Vec3 old_top = topCentre(f.uavs[1], r.style());
  f.uavs[1].pos_ned_m += Vec3(0.0, 2.5, -1.0);  // 2.5 m East, 1 m up
  const Image b = r.render(f, cam);
  const auto po = cam.project(old_top), pn = cam.project(topCentre(f.uavs[1], r.style()));
  const Px before_old = pixel(a, int(po.x_px), int(po.y_px)), after_old = pixel(b, int(po.x_px), int(po.y_px));
  const Px before_new = pixel(a, int(pn.x_px), int(pn.y_px)), after_new = pixel(b, int(pn.x_px), int(pn.y_px));
  std::printf("old (%.1f, %.1f): (%d,%d,%d) -> (%d,%d,%d); new (%.1f, %.1f): (%d,%d,%d) -> (%d,%d,%d)\n", po.x_px,
              po.y_px, before_old.r, before_old.g, before_old.b, after_old.r, after_old.g, after_old.b, pn.x_px, pn.y_px,
              before_new.r, before_new.g, before_new.b, after_new.r, after_new.g, after_new.b);
  EXPECT_LE(diff(before_old, c), 6);
  EXPECT_EQ(diff(after_old, bg), 0);
  EXPECT_EQ(diff(before_new, bg), 0);
  EXPECT_LE(diff(after_new, c), 6);
  // The other UAVs did not move.
  for (int i : {0, 2, 3}) {
    const auto p = cam.project(topCentre(f.uavs[static_cast<std::size_t>(i)], r.style()));
    EXPECT_EQ(diff(pixel(a, int(p.x_px), int(p.y_px)), pixel(b, int(p.x_px), int(p.y_px))), 0);
  }
}

TEST(SnapshotRenderer, ObstacleCentreHasTheObstacleColour) {
  RenderStyle style = plainStyle();
  style.obstacle_alpha = 1.0;
  SnapshotRenderer r(style);
  FlightFrame f;
  f.obstacles.push_back(st::core::Obstacle::box(Vec3(2.0, 1.0, -1.0), Vec3(0.5, 1.0, 1.0), 0.3));
  f.obstacles.push_back(st::core::Obstacle::sphere(Vec3(-1.0, -2.0, -1.5), 0.8));
  f.obstacles.push_back(st::core::Obstacle::cylinder(st::core::Vec2(-2.0, 2.5), 0.4, -3.0, 0.0));
  const Camera cam = obliqueCamera();
  const Image img = r.render(f, cam);
  const Px bg = toPx(style.background);
  // The pixel at each obstacle's projected centre is the obstacle colour times the shade
  // factor of one of the faces the renderer can show there (for the box: its 6 face normals;
  // sphere and cylinder: any normal, i.e. a factor in [0.62, 1]).
  const st::core::Mat3 R = st::core::Mat3(Eigen::AngleAxisd(-0.3, Vec3::UnitZ()));  // ENU yaw = -NED yaw
  for (std::size_t k = 0; k < f.obstacles.size(); ++k) {
    const auto p = cam.project(f.obstacles[k].center_ned_m());
    ASSERT_TRUE(p.on_image);
    const Px got = pixel(img, int(p.x_px), int(p.y_px));
    int best = 1000;
    double best_k = 0.0;
    if (k == 0) {
      for (int a = 0; a < 3; ++a)
        for (double sgn : {-1.0, 1.0}) {
          const double s = shadeFactor(sgn * R.col(a));
          const int d = diff(got, toPx(style.obstacle, s));
          if (d < best) best = d, best_k = s;
        }
    } else {
      for (double s = 0.62; s <= 1.0001; s += 0.002) {
        const int d = diff(got, toPx(style.obstacle, s));
        if (d < best) best = d, best_k = s;
      }
    }
    std::printf("obstacle %zu (%s) centre (%.1f, %.1f) px: (%d,%d,%d); closest shade %.3f, off by %d\n", k,
                st::core::toString(f.obstacles[k].kind()), p.x_px, p.y_px, got.r, got.g, got.b, best_k, best);
    EXPECT_LE(best, 4);
    EXPECT_GT(diff(got, bg), 40);
  }
}

TEST(SnapshotRenderer, EdgesAreColouredByTheirStrain) {
  RenderStyle style = plainStyle();
  style.line_width_px = 3.0;
  style.supersample = 1;
  SnapshotRenderer r(style);
  FlightFrame f = squareFrame();
  for (auto& u : f.uavs) u.has_vp = false;
  // Edge 0-1 at its desired 2 m (green); edge 2-3 at 2 m but desired 3.3 m (strain 0.5: yellow).
  f.edges.push_back({0, 1, {0.7, 2.0, 4.0}});
  f.edges.push_back({2, 3, {0.7, 3.3, 4.0}});
  const Camera cam = obliqueCamera();
  const Image img = r.render(f, cam);
  for (const auto& e : f.edges) {
    const Vec3 mid = 0.5 * (f.uavs[static_cast<std::size_t>(e.i)].pos_ned_m + f.uavs[static_cast<std::size_t>(e.j)].pos_ned_m);
    const auto p = cam.project(mid);
    const auto ec = st::adapters::edgeColour(2.0, e.limits);
    const Px want = toPx(Rgb{float(ec.r), float(ec.g), float(ec.b)});
    const int d = nearestColour(img, p.x_px, p.y_px, want, 1);
    std::printf("edge %d-%d (d_des %.1f): want (%d,%d,%d) at (%.1f, %.1f), nearest off by %d\n", e.i + 1, e.j + 1,
                e.limits.desired_m, want.r, want.g, want.b, p.x_px, p.y_px, d);
    EXPECT_LE(d, 3);
  }
}

TEST(SnapshotRenderer, TimeStampIsDrawn) {
  RenderStyle on = plainStyle(), off = plainStyle();
  on.draw_text = true;
  on.text_scale = 2;
  SnapshotRenderer ron(on), roff(off);
  FlightFrame f;
  f.t_s = 12.34;
  const Camera cam = obliqueCamera();
  const Image a = ron.render(f, cam), b = roff.render(f, cam);
  // Dark font pixels in the top-left overlay box (text at 4*2 px, 8 chars of 12 px, 14 px high).
  int dark_a = 0, dark_b = 0;
  for (int y = 0; y < 30; ++y)
    for (int x = 0; x < 110; ++x) {
      dark_a += pixel(a, x, y).r < 60;
      dark_b += pixel(b, x, y).r < 60;
    }
  // "t=12.34s" has 5x7 glyph dots: count them in font units (scale 2 -> 4 px per dot).
  std::printf("dark overlay pixels: %d with text, %d without\n", dark_a, dark_b);
  EXPECT_GT(dark_a, 4 * 60);
  EXPECT_EQ(dark_b, 0);
  // Distinct times give distinct stamps.
  f.t_s = 7.5;
  const Image c = ron.render(f, cam);
  int changed = 0;
  for (int y = 0; y < 30; ++y)
    for (int x = 0; x < 110; ++x) changed += diff(pixel(a, x, y), pixel(c, x, y)) > 0;
  EXPECT_GT(changed, 20);
}

TEST(SnapshotPng, RoundTripsTheBuffer) {
  RenderStyle style;  // everything on: grid, text, device
  SnapshotRenderer r(style);
  FlightFrame f = squareFrame();
  f.device.valid = true;
  f.device.q_m = Vec3(0.03, 0.0, 0.0);
  f.device.tau_N = Vec3(-2.0, 0.0, 0.0);
  f.device.energy_J = 0.5;
  f.obstacles.push_back(st::core::Obstacle::plane(Vec3::Zero(), Vec3(0, 0, -1)));
  const Image img = r.render(f, obliqueCamera(400, 300));
  const fs::path dir = tmpDir("png");
  const std::string path = (dir / "frame.png").string();
  writePng(path, img);
  const Image back = readPng(path);
  ASSERT_EQ(back.width, img.width);
  ASSERT_EQ(back.height, img.height);
  std::size_t mismatches = 0, non_opaque = 0;
  for (std::size_t k = 0; k < img.rgba.size(); k += 4) {
    for (int c = 0; c < 3; ++c) mismatches += img.rgba[k + c] != back.rgba[k + c];
    non_opaque += back.rgba[k + 3] != 255 || img.rgba[k + 3] != 255;
  }
  std::printf("%dx%d PNG of %ju bytes: %zu channel mismatches, %zu non-opaque pixels\n", back.width, back.height,
              static_cast<std::uintmax_t>(fs::file_size(path)), mismatches, non_opaque);
  EXPECT_EQ(mismatches, 0u);
  EXPECT_EQ(non_opaque, 0u);
  EXPECT_THROW(readPng((dir / "missing.png").string()), std::runtime_error);
  fs::remove_all(dir);
}

TEST(SnapshotFlightFrame, TrailsAndTheLatestSample) {
  FlightTrack tr;
  tr.num_uavs = 1;
  for (int k = 0; k <= 100; ++k) {
    TrackSample s;
    s.t_s = 0.01 * k;
    UavSample u;
    u.has_pos = true;
    u.pos_ned_m = Vec3(0.01 * k, 0, -1);
    s.uavs.push_back(u);
    tr.samples.push_back(s);
  }
  SceneSpec sc;
  TrailParams tp;
  tp.length_s = 0.5;
  tp.spacing_s = 0.1;
  const FlightFrame f = frameAt(tr, sc, 0.805, tp);
  ASSERT_EQ(f.uavs.size(), 1u);
  std::printf("t 0.805 -> pos N %.3f, %zu trail points from N %.3f\n", f.uavs[0].pos_ned_m.x(),
              f.uavs[0].trail_ned_m.size(), f.uavs[0].trail_ned_m.empty() ? 0.0 : f.uavs[0].trail_ned_m.front().x());
  EXPECT_NEAR(f.uavs[0].pos_ned_m.x(), 0.80, 1e-12);  // the last sample at or before t
  ASSERT_EQ(f.uavs[0].trail_ned_m.size(), 6u);         // 0.30 .. 0.80 every 0.1
  EXPECT_NEAR(f.uavs[0].trail_ned_m.front().x(), 0.30, 1e-9);
  EXPECT_NEAR(f.uavs[0].trail_ned_m.back().x(), 0.80, 1e-12);
}

// ---- a real scenario_runner log: every UAV's colour near its logged projected position

namespace {

int runCommand(const std::string& cmd, std::string* out = nullptr) {
  FILE* p = ::popen((cmd + " 2>&1").c_str(), "r");
  if (!p) return -1;
  std::string s;
  char buf[512];
  while (std::fgets(buf, sizeof(buf), p)) s += buf;
  const int status = ::pclose(p);
  if (out) *out = s;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

const fs::path& runnerDir() {
  static const fs::path dir = [] {
    const fs::path d = tmpDir("runner");
    const std::string cmd = std::string(SWARM_TELEOP_SCENARIO_RUNNER) + " --scenario " + SWARM_TELEOP_SOURCE_DIR +
                            "/config/scenarios/square_passage.yaml --out " + d.string() + " --duration 3 --quiet";
    std::string out;
    const int rc = runCommand(cmd, &out);
    if (rc != 0) std::printf("scenario_runner failed (%d): %s\n", rc, out.c_str());
    return d;
  }();
  return dir;
}

}  // namespace

TEST(SnapshotRunnerLog, EachUavColourAppearsAtItsLoggedPosition) {
  const fs::path dir = runnerDir();
  ASSERT_TRUE(fs::exists(dir / "log.csv"));
  const FlightTrack track = loadRunnerLog((dir / "log.csv").string());
  const st::sim::Scenario sc = st::sim::loadScenario(std::string(SWARM_TELEOP_SOURCE_DIR) + "/config/scenarios/square_passage.yaml");
  ASSERT_EQ(track.num_uavs, sc.formation.num_agents);
  const SceneSpec scene = makeScene(sc.formation, sc.obstacles, sc.vp.inter_vp.collision_distance_m,
                                    sc.vp.inter_vp.separation_distance_m, sc.pspm.E_max_J);
  std::printf("log: %zu rows, %.2f .. %.2f s, %d UAVs, %zu obstacles, %zu edges\n", track.samples.size(),
              track.startTime(), track.endTime(), track.num_uavs, scene.obstacles.size(), scene.edges.size());
  const Camera cam = defaultCamera(track, scene, 640, 360);
  RenderStyle style;
  SnapshotRenderer r(style);
  for (double t : {0.5, 2.9}) {
    const FlightFrame f = frameAt(track, scene, t);
    const Image img = r.render(f, cam);
    for (int i = 0; i < track.num_uavs; ++i) {
      const UavFrame& u = f.uavs[static_cast<std::size_t>(i)];
      const Vec3 top = u.pos_ned_m + u.R_ned_frd * Vec3(0, 0, -0.5 * style.body_height_m);
      const auto p = cam.project(top);
      ASSERT_TRUE(p.on_image);
      const int d = nearestColour(img, p.x_px, p.y_px, toPx(uavColour(i)), 1);
      std::printf("t %.1f uav%d NED (%.2f, %.2f, %.2f) -> (%.1f, %.1f) px: colour off by %d\n", t, i + 1,
                  u.pos_ned_m.x(), u.pos_ned_m.y(), u.pos_ned_m.z(), p.x_px, p.y_px, d);
      EXPECT_LE(d, 8) << "uav" << i + 1 << " at t " << t;
      // And not at another UAV's logged position (the colours are told apart).
      for (int j = 0; j < track.num_uavs; ++j) {
        if (j != i) {
          EXPECT_GT(diff(toPx(uavColour(i)), toPx(uavColour(j))), 40);
        }
      }
    }
  }
}

// Every scenario of config/scenarios (the CI snapshots, docs/pictures.md): a 2 s runner flight, one
// snapshot at its end with the default camera, and for each UAV the proof that it is drawn where
// its logged position projects: the pixel there changes when that UAV alone is not drawn (robust
// to translucent walls in front and to UAVs behind). The snapshots are kept in
// $TMPDIR/swarm_teleop_snapshots/<scenario>.png for whoever wants to look.
TEST(SnapshotScenarios, EveryScenarioDrawsEachUavAtItsLoggedPosition) {
  const fs::path keep = fs::temp_directory_path() / "swarm_teleop_snapshots";
  fs::create_directories(keep);
  int scenarios = 0;
  for (const auto& entry : fs::directory_iterator(fs::path(SWARM_TELEOP_SOURCE_DIR) / "config/scenarios")) {
    if (entry.path().extension() != ".yaml") continue;
    const std::string name = entry.path().stem().string();
    const fs::path dir = tmpDir("scenario_" + name);
    std::string out;
    const int rc = runCommand(std::string(SWARM_TELEOP_SCENARIO_RUNNER) + " --scenario " + entry.path().string() +
                                  " --out " + dir.string() + " --duration 2 --quiet", &out);
    ASSERT_EQ(rc, 0) << name << ": " << out;
    const FlightTrack track = loadRunnerLog((dir / "log.csv").string());
    const st::sim::Scenario sc = st::sim::loadScenario(entry.path().string());
    ASSERT_EQ(track.num_uavs, sc.formation.num_agents) << name;
    const SceneSpec scene = makeScene(sc.formation, sc.obstacles, sc.vp.inter_vp.collision_distance_m,
                                      sc.vp.inter_vp.separation_distance_m, sc.pspm.E_max_J);
    const Camera cam = defaultCamera(track, scene, 640, 360);
    RenderStyle style;
    SnapshotRenderer r(style);
    TrailParams no_trail;
    no_trail.length_s = 0.0;  // a trail ends at the UAV in the UAV's colour: keep it out of the test
    const FlightFrame f = frameAt(track, scene, track.endTime(), no_trail);
    const Image full = r.render(f, cam);
    writePng((keep / (name + ".png")).string(), full);
    int drawn = 0, on_image = 0;
    for (int i = 0; i < track.num_uavs; ++i) {
      const UavFrame& u = f.uavs[static_cast<std::size_t>(i)];
      ASSERT_TRUE(u.valid) << name << " uav" << i + 1;
      const auto p = cam.project(u.pos_ned_m + u.R_ned_frd * Vec3(0, 0, -0.5 * style.body_height_m));
      if (!p.on_image) continue;
      ++on_image;
      FlightFrame without = f;
      without.uavs[static_cast<std::size_t>(i)].valid = false;
      const Image img = r.render(without, cam);
      int change = 0;  // largest change in a 3x3 window around the projection
      const int x0 = static_cast<int>(p.x_px), y0 = static_cast<int>(p.y_px);
      for (int y = y0 - 1; y <= y0 + 1; ++y)
        for (int x = x0 - 1; x <= x0 + 1; ++x)
          if (x >= 0 && y >= 0 && x < img.width && y < img.height)
            change = std::max(change, diff(pixel(full, x, y), pixel(img, x, y)));
      EXPECT_GT(change, 20) << name << " uav" << i + 1 << " not drawn at (" << p.x_px << ", " << p.y_px << ")";
      drawn += change > 20;
    }
    std::printf("%-28s %2d UAVs, %d on the image, %d drawn where they project; snapshot %s\n", name.c_str(),
                track.num_uavs, on_image, drawn, (keep / (name + ".png")).c_str());
    EXPECT_EQ(on_image, track.num_uavs) << name << ": the default camera must frame every UAV";
    ++scenarios;
  }
  EXPECT_GE(scenarios, 5);
}

// ---- the command line

TEST(SnapshotCli, RendersFramesAndRejectsBadArguments) {
  const std::string tool = SWARM_TELEOP_SNAPSHOT_RENDERER;
  const fs::path dir = runnerDir(), out = tmpDir("cli");
  ASSERT_TRUE(fs::exists(dir / "summary.json"));
  std::string text;
  struct Bad {
    std::string args, needle;
  };
  const Bad bad[] = {{"", "exactly one of"},
                     {"--runner " + dir.string() + " --out " + out.string() + " --bogus", "unknown option '--bogus'"},
                     {"--runner /nonexistent/run --out " + out.string(), "no such directory"},
                     {"--bag /nonexistent.bag --scenario x --out " + out.string(), "no such file"},
                     {"--bag /nonexistent.bag --out " + out.string(), "needs --scenario"},
                     {"--runner " + dir.string() + " --out " + out.string() + " --times 1,abc", "not a finite number"},
                     {"--runner " + dir.string() + " --out " + out.string() + " --times 99", "outside the flight"},
                     {"--runner " + dir.string() + " --out " + out.string() + " --camera 1,2,3", "6 numbers"},
                     {"--runner " + dir.string(), "--out DIR is required"}};
  for (const Bad& b : bad) {
    const int rc = runCommand(tool + " " + b.args, &text);
    std::printf("[%s] -> exit %d: %s", b.args.c_str(), rc, text.substr(0, text.find('\n') + 1).c_str());
    EXPECT_EQ(rc, 2) << b.args;
    EXPECT_NE(text.find(b.needle), std::string::npos) << text;
  }
  // A good run: scenario from summary.json's params, two times + every 1 s, a custom camera.
  const int rc = runCommand(tool + " --runner " + dir.string() + " --out " + out.string() +
                                " --times 0.5,2.25 --every 1 --width 320 --height 180 --camera -12,-6,-8,-5,0,-1.5",
                            &text);
  std::printf("good run -> exit %d:\n%s", rc, text.c_str());
  ASSERT_EQ(rc, 0);
  for (const char* name : {"frame_0000.00.png", "frame_0000.50.png", "frame_0001.00.png", "frame_0002.00.png",
                           "frame_0002.25.png"}) {
    const fs::path p = out / name;
    ASSERT_TRUE(fs::exists(p)) << p;
    EXPECT_NE(text.find(p.string()), std::string::npos) << "path not printed: " << p;
    const Image img = readPng(p.string());
    EXPECT_EQ(img.width, 320);
    EXPECT_EQ(img.height, 180);
  }
  fs::remove_all(out);
}

// The renderer library stays ROS-free: only the bag reader (src/render/ros/) includes ROS.
TEST(SnapshotLibrary, IsRosFree) {
  const std::regex ros_include(R"(#\s*include\s*[<"](ros|rosbag|nav_msgs|geometry_msgs|std_msgs|swarm_teleop/[A-Z]|swarm_teleop/adapters/ros_conversions))");
  int files = 0;
  for (const char* d : {"include/swarm_teleop/render", "src/render"})
    for (const auto& e : fs::directory_iterator(fs::path(SWARM_TELEOP_SOURCE_DIR) / d)) {
      if (!e.is_regular_file()) continue;
      if (e.path().filename() == "bag_track.hpp") continue;  // declaration only (checked below)
      ++files;
      std::ifstream in(e.path());
      std::stringstream ss;
      ss << in.rdbuf();
      EXPECT_FALSE(std::regex_search(ss.str(), ros_include)) << e.path();
    }
  std::ifstream in(fs::path(SWARM_TELEOP_SOURCE_DIR) / "include/swarm_teleop/render/bag_track.hpp");
  std::stringstream ss;
  ss << in.rdbuf();
  EXPECT_FALSE(std::regex_search(ss.str(), ros_include));
  std::printf("%d renderer files checked\n", files + 1);
  EXPECT_GE(files, 6);
}
