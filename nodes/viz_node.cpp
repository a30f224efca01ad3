// viz_node (one, ~rate_hz = 20 Hz, not real-time): the rviz view of the flight. A thin wrapper:
// the geometry (obstacle shapes NED -> ENU, the colour of an edge of G) is the ROS-free,
// tested include/swarm_teleop/adapters/viz_geometry.hpp; this node only gathers the latest
// messages and fills visualization_msgs.
// in:  /uav<i>/odom (nav_msgs/Odometry, ENU world / FLU body, position_node), /uav<i>/vp
//      (VpState, vp_node), /master/state (MasterState, pspm_master_node), i = 1..N, and the
//      scenario (~scenario, as every node: formation G, obstacles, vp.inter_vp's d_col / d_sep,
//      pspm.E_max_J).
// out: /viz/markers (visualization_msgs/MarkerArray, frame "world" ENU, every marker every tick,
//      so a bag replay that starts or seeks anywhere shows the whole scene at once). Namespaces:
//        obstacles   one CUBE / SPHERE / CYLINDER per obstacle (planes: a 30 m slab)
//        uav_body    flat cylinder of the collision radius (0.25 m, the Bullet shape), one colour
//                    per UAV, in the body attitude; faded when its odom is stale (> odom_timeout_s)
//        uav_heading short ARROW along the body's forward axis
//        uav_label   "uavI" above the body
//        vp          translucent SPHERE at each VP (same colour as its UAV)
//        edges       LINE_LIST of the edges of G between the UAV positions, per-vertex colours
//                    green at d_des -> yellow -> red at d_col / d_sep (viz_geometry edgeColour)
//        trails      LINE_STRIP of the last ~trail_length positions of each UAV (one sample
//                    per tick: trail_length / rate_hz seconds of flight)
//        master      ARROW of q (scaled by ~q_scale) from an anchor ~anchor_height_m above the
//                    team's centroid, a SPHERE at its tip (the device tip), and from the tip the
//                    ARROWs of tau (eq. 16, magenta) and f_human (cyan), ~force_scale_m_per_N
//        energy      TEXT_VIEW_FACING "E = ... J" and a bar: a translucent CUBE of the full height
//                    ~energy_bar_height_m and a filled CUBE of height E / E_max times it
// Loop: a ros_util::PeriodicLoop (not a ros::Timer) so that the viz loop reports its achieved
//   rate on /diagnostics like every other loop and is drained on the same single thread (no
//   locking); realtime defaults to false: drawing must never compete with the control loops.
// Private parameters (besides the common ones of node_support.hpp): rate_hz [1, 100] (20),
//   trail_length [2, 100000] (200), q_scale [0.1, 1000] (50), force_scale_m_per_N [0, 100]
//   (0.3), anchor_height_m [-100, 100] (1.5), energy_bar_height_m (0, 100] (1.0),
//   plane_size_m (0, 1e4] (30), odom_timeout_s (0, 60] (0.5).
// Rejected inputs (non-finite fields, a wrong id on a topic) are counted and summarised on exit.
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>
#include <visualization_msgs/MarkerArray.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <deque>
#include <string>
#include <vector>

#include "swarm_teleop/MasterState.h"
#include "swarm_teleop/VpState.h"
#include "swarm_teleop/adapters/frames.hpp"
#include "swarm_teleop/adapters/ros_conversions.hpp"
#include "swarm_teleop/adapters/viz_geometry.hpp"
#include "swarm_teleop/ros/loop_diagnostics.hpp"
#include "swarm_teleop/ros/node_support.hpp"
#include "swarm_teleop/ros/params.hpp"
#include "swarm_teleop/ros/periodic_loop.hpp"

namespace st = swarm_teleop;
using st::core::Rejection;
using st::core::Vec3;
using visualization_msgs::Marker;

namespace {

constexpr double kBodyRadius_m = 0.25;  // sim/bullet_quadrotor.hpp collision_radius_m
constexpr double kBodyHeight_m = 0.06;
constexpr double kVpDiameter_m = 0.3;

struct Rgba {
  float r, g, b, a;
};
// One colour per UAV; green and red are left to the edges.
Rgba uavColour(int i, float a = 1.f) {  // the one palette (adapters/viz_geometry.hpp)
  const st::adapters::VizColour c = st::adapters::uavPaletteColour(i);
  return {static_cast<float>(c.r), static_cast<float>(c.g), static_cast<float>(c.b), a};
}

std_msgs::ColorRGBA colour(const Rgba& c) {
  std_msgs::ColorRGBA m;
  m.r = c.r, m.g = c.g, m.b = c.b, m.a = c.a;
  return m;
}
geometry_msgs::Point point(const Vec3& v) {
  geometry_msgs::Point p;
  p.x = v.x(), p.y = v.y(), p.z = v.z();
  return p;
}
bool finite(const geometry_msgs::Vector3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }
bool finite(const geometry_msgs::Point& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }
Vec3 vec(const geometry_msgs::Vector3& v) { return Vec3(v.x, v.y, v.z); }
Vec3 vec(const geometry_msgs::Point& v) { return Vec3(v.x, v.y, v.z); }

Marker marker(const std::string& ns, int id, int type, const ros::Time& stamp) {
  Marker m;
  m.header.frame_id = st::adapters::kWorldFrame;
  m.header.stamp = stamp;
  m.ns = ns;
  m.id = id;
  m.type = type;
  m.action = Marker::ADD;
  m.pose.orientation.w = 1.0;
  m.scale.x = m.scale.y = m.scale.z = 1.0;
  m.color = colour({1.f, 1.f, 1.f, 1.f});
  return m;
}
Marker deleted(const std::string& ns, int id, const ros::Time& stamp) {
  Marker m = marker(ns, id, Marker::SPHERE, stamp);
  m.action = Marker::DELETE;
  return m;
}
// ARROW from `from` to `to` (points form: scale = shaft diameter, head diameter, head length).
// A (near) zero-length arrow is deleted instead: rviz cannot orient it.
Marker arrow(const std::string& ns, int id, const Vec3& from, const Vec3& to, double shaft_m, const Rgba& c,
             const ros::Time& stamp) {
  if ((to - from).norm() < 1e-3) return deleted(ns, id, stamp);
  Marker m = marker(ns, id, Marker::ARROW, stamp);
  m.points = {point(from), point(to)};
  m.scale.x = shaft_m;
  m.scale.y = 2.0 * shaft_m;
  m.scale.z = std::min(0.3, 0.3 * (to - from).norm());
  m.color = colour(c);
  return m;
}

struct UavView {
  bool has_odom = false;
  double odom_rx_s = -1e9;
  Vec3 pos_enu = Vec3::Zero();
  geometry_msgs::Quaternion q_enu_flu;
  bool has_vp = false;
  Vec3 vp_enu = Vec3::Zero();
  std::deque<Vec3> trail;
};

int vizMain(ros::NodeHandle& nh, ros::NodeHandle& pnh) {
  const st::config::SystemConfig sc = st::ros_util::loadNodeSystem(pnh);
  const int N = sc.formation.num_agents;
  const bool realtime = st::ros_util::optionalBoolParam(pnh, "realtime", false);
  const double rate_hz = st::ros_util::optionalParam(pnh, "rate_hz", 20.0, 1.0, 100.0);
  const int trail_length = st::ros_util::optionalIntParam(pnh, "trail_length", 200, 2, 100000);
  const double q_scale = st::ros_util::optionalParam(pnh, "q_scale", 50.0, 0.1, 1000.0);
  const double force_scale = st::ros_util::optionalParam(pnh, "force_scale_m_per_N", 0.3, 0.0, 100.0);
  const double anchor_height = st::ros_util::optionalParam(pnh, "anchor_height_m", 1.5, -100.0, 100.0);
  const double bar_height = st::ros_util::optionalParam(pnh, "energy_bar_height_m", 1.0, 1e-3, 100.0);
  const double plane_size = st::ros_util::optionalParam(pnh, "plane_size_m", 30.0, 1e-3, 1e4);
  const double odom_timeout = st::ros_util::optionalParam(pnh, "odom_timeout_s", 0.5, 1e-3, 60.0);
  st::ros_util::rejectUnknownParams(
      pnh, st::ros_util::commonParams({"rate_hz", "trail_length", "q_scale", "force_scale_m_per_N",
                                       "anchor_height_m", "energy_bar_height_m", "plane_size_m",
                                       "odom_timeout_s"}));

  // ---- static content: obstacle shapes and the limits of each edge (validated once).
  const st::adapters::VizPlaneParams plane{plane_size, 0.02};
  std::vector<st::adapters::VizShape> obstacle_shapes;
  for (const auto& o : sc.obstacles) obstacle_shapes.push_back(st::adapters::obstacleShapeEnu(o, plane));
  std::vector<st::adapters::EdgeLimits> edge_limits;
  for (const auto& e : sc.formation.edges) {
    const st::adapters::EdgeLimits L{sc.vp.inter_vp.collision_distance_m, e.desired_m,
                                     sc.vp.inter_vp.separation_distance_m};
    L.validate();  // the scenario already guarantees d_col < d_des < d_sep; a bad one refuses to start
    edge_limits.push_back(L);
  }
  const double E_max = sc.pspm.E_max_J;

  double t_loop = 0.0;
  std::vector<UavView> uav(static_cast<std::size_t>(N));
  st::core::InputHealth odom_health, vp_health, master_health;
  std::vector<ros::Subscriber> subs;
  for (int i = 1; i <= N; ++i) {
    UavView& u = uav[static_cast<std::size_t>(i - 1)];
    const std::string ns = "/uav" + std::to_string(i);
    subs.push_back(nh.subscribe<nav_msgs::Odometry>(ns + "/odom", 1, [&u, &odom_health, &t_loop](
                                                                         const nav_msgs::Odometry::ConstPtr& m) {
      const auto& p = m->pose.pose;
      const double qn = std::sqrt(p.orientation.x * p.orientation.x + p.orientation.y * p.orientation.y +
                                  p.orientation.z * p.orientation.z + p.orientation.w * p.orientation.w);
      const bool ok = finite(p.position) && std::isfinite(qn) && qn > 0.5;
      odom_health.count(ok ? Rejection::kNone : Rejection::kNonFinite);
      if (!ok) return;
      u.has_odom = true;
      u.odom_rx_s = t_loop;
      u.pos_enu = vec(p.position);
      u.q_enu_flu = p.orientation;
      u.q_enu_flu.x /= qn, u.q_enu_flu.y /= qn, u.q_enu_flu.z /= qn, u.q_enu_flu.w /= qn;
    }));
    subs.push_back(nh.subscribe<st::VpState>(ns + "/vp", 1, [&u, &vp_health, i](const st::VpState::ConstPtr& m) {
      Rejection r = finite(m->position) ? Rejection::kNone : Rejection::kNonFinite;
      if (r == Rejection::kNone && static_cast<int>(m->id) != i) r = Rejection::kMalformed;
      vp_health.count(r);
      if (r != Rejection::kNone) return;
      u.has_vp = true;
      u.vp_enu = vec(m->position);
    }));
  }
  bool has_master = false;
  st::MasterState master;
  subs.push_back(nh.subscribe<st::MasterState>("/master/state", 1, [&](const st::MasterState::ConstPtr& m) {
    const bool ok = finite(m->q) && finite(m->tau) && finite(m->f_human) && std::isfinite(m->energy_J);
    master_health.count(ok ? Rejection::kNone : Rejection::kNonFinite);
    if (!ok) return;
    master = *m;
    has_master = true;
  }));

  ros::Publisher pub = nh.advertise<visualization_msgs::MarkerArray>("/viz/markers", 2);
  st::ros_util::PeriodicLoop loop({"viz", rate_hz, realtime, 10});
  st::ros_util::LoopDiagnosticsPublisher diag(pnh, "viz");
  diag.add(loop);
  diag.start();

  // The nominal start centroid anchors the master's arrows until the first odometry.
  Vec3 start_centroid = Vec3::Zero();
  for (const auto& p : sc.formation.nominal_positions_ned_m) start_centroid += st::adapters::nedToEnu(p);
  if (!sc.formation.nominal_positions_ned_m.empty())
    start_centroid /= static_cast<double>(sc.formation.nominal_positions_ned_m.size());

  std::uint64_t published = 0;
  ROS_INFO("viz_node: %.0f Hz, %d UAVs, %zu edges, %zu obstacles -> /viz/markers", rate_hz, N,
           sc.formation.edges.size(), sc.obstacles.size());
  const ros::Time t0 = ros::Time::now();
  loop.run([&](const ros::Time&, const ros::Time& now) {
    t_loop = st::ros_util::since(now, t0);
    st::ros_util::drainRos(nh);
    visualization_msgs::MarkerArray out;
    auto& ms = out.markers;

    // ---- obstacles
    for (std::size_t k = 0; k < obstacle_shapes.size(); ++k) {
      const auto& s = obstacle_shapes[k];
      const int type = s.type == st::adapters::VizShape::Type::kSphere     ? Marker::SPHERE
                       : s.type == st::adapters::VizShape::Type::kCylinder ? Marker::CYLINDER
                                                                          : Marker::CUBE;
      Marker m = marker("obstacles", static_cast<int>(k), type, now);
      m.pose.position = point(s.center_enu_m);
      m.pose.orientation.x = s.orientation_enu.x(), m.pose.orientation.y = s.orientation_enu.y();
      m.pose.orientation.z = s.orientation_enu.z(), m.pose.orientation.w = s.orientation_enu.w();
      m.scale.x = s.scale_m.x(), m.scale.y = s.scale_m.y(), m.scale.z = s.scale_m.z();
      const bool is_plane = sc.obstacles[k].kind() == st::core::ObstacleKind::kPlane;
      m.color = colour(is_plane ? Rgba{0.35f, 0.35f, 0.35f, 0.35f} : Rgba{0.62f, 0.58f, 0.52f, 0.85f});
      ms.push_back(m);
    }

    // ---- UAVs, VPs, trails
    Vec3 centroid = Vec3::Zero();
    int n_pos = 0;
    for (int i = 0; i < N; ++i) {
      UavView& u = uav[static_cast<std::size_t>(i)];
      if (u.has_vp) {
        Marker m = marker("vp", i + 1, Marker::SPHERE, now);
        m.pose.position = point(u.vp_enu);
        m.scale.x = m.scale.y = m.scale.z = kVpDiameter_m;
        m.color = colour(uavColour(i, 0.35f));
        ms.push_back(m);
      }
      if (!u.has_odom) continue;
      const bool fresh = t_loop - u.odom_rx_s <= odom_timeout;
      centroid += u.pos_enu;
      ++n_pos;
      if (fresh) {
        u.trail.push_back(u.pos_enu);
        while (static_cast<int>(u.trail.size()) > trail_length) u.trail.pop_front();
      }
      Marker body = marker("uav_body", i + 1, Marker::CYLINDER, now);
      body.pose.position = point(u.pos_enu);
      body.pose.orientation = u.q_enu_flu;
      body.scale.x = body.scale.y = 2.0 * kBodyRadius_m;
      body.scale.z = kBodyHeight_m;
      body.color = colour(uavColour(i, fresh ? 1.f : 0.3f));
      ms.push_back(body);
      Marker head = marker("uav_heading", i + 1, Marker::ARROW, now);
      head.pose = body.pose;  // pose form: the arrow points along the body's forward axis (FLU x)
      head.scale.x = 0.45, head.scale.y = 0.05, head.scale.z = 0.05;
      head.color = colour({0.1f, 0.1f, 0.1f, fresh ? 1.f : 0.3f});
      ms.push_back(head);
      Marker label = marker("uav_label", i + 1, Marker::TEXT_VIEW_FACING, now);
      label.pose.position = point(u.pos_enu + Vec3(0, 0, 0.35));
      label.scale.z = 0.25;
      label.text = "uav" + std::to_string(i + 1) + (fresh ? "" : " (stale)");
      label.color = colour(uavColour(i));
      ms.push_back(label);
      if (u.trail.size() >= 2) {
        Marker tr = marker("trails", i + 1, Marker::LINE_STRIP, now);
        tr.scale.x = 0.03;
        tr.color = colour(uavColour(i, 0.8f));
        tr.points.reserve(u.trail.size());
        for (const Vec3& p : u.trail) tr.points.push_back(point(p));
        ms.push_back(tr);
      }
    }

    // ---- edges of G, coloured by their distance to phi^c's barriers
    Marker edges = marker("edges", 0, Marker::LINE_LIST, now);
    edges.scale.x = 0.04;
    for (std::size_t k = 0; k < sc.formation.edges.size(); ++k) {
      const auto& e = sc.formation.edges[k];
      const UavView &a = uav[static_cast<std::size_t>(e.i)], &b = uav[static_cast<std::size_t>(e.j)];
      if (!a.has_odom || !b.has_odom) continue;
      const auto c = st::adapters::edgeColour((a.pos_enu - b.pos_enu).norm(), edge_limits[k]);
      const std_msgs::ColorRGBA col = colour({static_cast<float>(c.r), static_cast<float>(c.g),
                                              static_cast<float>(c.b), 1.f});
      edges.points.push_back(point(a.pos_enu));
      edges.points.push_back(point(b.pos_enu));
      edges.colors.push_back(col);
      edges.colors.push_back(col);
    }
    ms.push_back(edges.points.empty() ? deleted("edges", 0, now) : edges);

    // ---- the master: q (scaled), tau and f_human at the device tip, the energy reservoir
    const Vec3 anchor = (n_pos > 0 ? Vec3(centroid / n_pos) : start_centroid) + Vec3(0, 0, anchor_height);
    if (has_master) {
      const Vec3 tip = anchor + q_scale * vec(master.q);
      ms.push_back(arrow("master", 0, anchor, tip, 0.04, {1.f, 1.f, 1.f, 0.9f}, now));
      Marker dev = marker("master", 1, Marker::SPHERE, now);
      dev.pose.position = point(tip);
      dev.scale.x = dev.scale.y = dev.scale.z = 0.15;
      dev.color = colour({1.f, 1.f, 1.f, 1.f});
      ms.push_back(dev);
      ms.push_back(arrow("master", 2, tip, tip + force_scale * vec(master.tau), 0.04, {0.9f, 0.1f, 0.9f, 1.f}, now));
      ms.push_back(arrow("master", 3, tip, tip + force_scale * vec(master.f_human), 0.04, {0.1f, 0.9f, 0.9f, 1.f}, now));
      Marker ml = marker("master", 4, Marker::TEXT_VIEW_FACING, now);
      ml.pose.position = point(anchor + Vec3(0, 0, -0.25));
      ml.scale.z = 0.2;
      ml.text = "q x" + std::to_string(static_cast<int>(std::lround(q_scale))) + "  tau (magenta)  f_h (cyan)";
      ms.push_back(ml);

      const double E = master.energy_J, frac = E_max > 0.0 ? std::clamp(E / E_max, 0.0, 1.0) : 0.0;
      const Vec3 base = anchor + Vec3(1.5, 0, 0);  // east of the anchor
      Marker frame = marker("energy", 0, Marker::CUBE, now);
      frame.pose.position = point(base + Vec3(0, 0, 0.5 * bar_height));
      frame.scale.x = frame.scale.y = 0.2, frame.scale.z = bar_height;
      frame.color = colour({0.8f, 0.8f, 0.8f, 0.25f});
      ms.push_back(frame);
      const double h = std::max(frac * bar_height, 1e-3);
      Marker bar = marker("energy", 1, Marker::CUBE, now);
      bar.pose.position = point(base + Vec3(0, 0, 0.5 * h));
      bar.scale.x = bar.scale.y = 0.16, bar.scale.z = h;
      bar.color = colour({static_cast<float>(1.0 - frac), static_cast<float>(frac), 0.2f, 0.9f});
      ms.push_back(bar);
      Marker text = marker("energy", 2, Marker::TEXT_VIEW_FACING, now);
      text.pose.position = point(base + Vec3(0, 0, bar_height + 0.25));
      text.scale.z = 0.25;
      char buf[64];
      std::snprintf(buf, sizeof(buf), "E = %.3f J / %.2f J", E, E_max);
      text.text = buf;
      text.color = colour({1.f, 1.f, 1.f, 1.f});
      ms.push_back(text);
    }
    pub.publish(out);
    ++published;
  });
  auto u = [](std::uint64_t v) { return static_cast<unsigned long long>(v); };
  // stderr directly: after ros::shutdown() rosconsole drops ROS_* output (as the other nodes).
  std::fprintf(stderr, "[ INFO] viz_node: stopped after %llu marker arrays; rejected odom %llu, vp %llu, master state %llu\n",
               u(published), u(odom_health.rejected()), u(vp_health.rejected()), u(master_health.rejected()));
  return 0;
}

}  // namespace

int main(int argc, char** argv) { return st::ros_util::runNode("viz_node", vizMain, argc, argv); }
