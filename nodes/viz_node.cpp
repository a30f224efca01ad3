// viz_node (one, ~rate_hz = 20 Hz, not real-time): the rviz view of the flight. A thin wrapper:
// the geometry (obstacle shapes NED -> ENU, the colour of an edge of G) is the ROS-free,
// tested include/swarm_teleop/adapters/viz_geometry.hpp; this node only gathers the latest
// messages and fills visualization_msgs.
// in:  /uav<i>/odom (nav_msgs/Odometry, ENU world / FLU body, position_node), /uav<i>/vp
//      (VpState, vp_node), /master/state (MasterState, pspm_master_node), i = 1..N, and the
//      scenario (~scenario, as every node: formation G, obstacles, vp.inter_vp's d_col / d_sep,
//      pspm.E_max_J).
// out: /viz/tracking (TrackingWindow, every tick): the VP-UAV tracking error of the window, every
//      odometry paired with the VP of the nearest header stamp (the tracking probe,
//      include/swarm_teleop/adapters/tracking_probe.hpp): flight_monitor.py reads this instead
//      of both 120-150 Hz streams of every UAV (a C++ reader here costs a fraction of a Python one,
//      and this node takes those streams anyway). Every odometry and VP is taken (queues of
//      kStreamQueue, 1.7 s at 150 Hz and 10 Hz), the markers draw the newest.
//      /viz/markers (visualization_msgs/MarkerArray, frame "world" ENU, every marker every tick,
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
#include "swarm_teleop/TrackingWindow.h"
#include "swarm_teleop/VpState.h"
#include "swarm_teleop/adapters/frames.hpp"
#include "swarm_teleop/adapters/ros_conversions.hpp"
#include "swarm_teleop/adapters/tracking_probe.hpp"
#include "swarm_teleop/adapters/viz_geometry.hpp"
#include "swarm_teleop/core/uav_id.hpp"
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
constexpr std::uint32_t kStreamQueue = 256;  // per /uav<i>/odom and /uav<i>/vp: every message reaches the probe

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

/// viz_node's private parameters (defaults and ranges here, once).
struct VizParams {
  bool realtime = false;
  double rate_hz = 20.0;
  int trail_length = 200;
  double q_scale = 50.0, force_scale_m_per_N = 0.3, anchor_height_m = 1.5, energy_bar_height_m = 1.0;
  double plane_size_m = 30.0, odom_timeout_s = 0.5;

  static VizParams load(const ros::NodeHandle& pnh) {
    VizParams p;
    p.realtime = st::ros_util::optionalBoolParam(pnh, "realtime", p.realtime);
    p.rate_hz = st::ros_util::optionalParam(pnh, "rate_hz", p.rate_hz, 1.0, 100.0);
    p.trail_length = st::ros_util::optionalIntParam(pnh, "trail_length", p.trail_length, 2, 100000);
    p.q_scale = st::ros_util::optionalParam(pnh, "q_scale", p.q_scale, 0.1, 1000.0);
    p.force_scale_m_per_N = st::ros_util::optionalParam(pnh, "force_scale_m_per_N", p.force_scale_m_per_N, 0.0, 100.0);
    p.anchor_height_m = st::ros_util::optionalParam(pnh, "anchor_height_m", p.anchor_height_m, -100.0, 100.0);
    p.energy_bar_height_m = st::ros_util::optionalParam(pnh, "energy_bar_height_m", p.energy_bar_height_m, 1e-3, 100.0);
    p.plane_size_m = st::ros_util::optionalParam(pnh, "plane_size_m", p.plane_size_m, 1e-3, 1e4);
    p.odom_timeout_s = st::ros_util::optionalParam(pnh, "odom_timeout_s", p.odom_timeout_s, 1e-3, 60.0);
    st::ros_util::rejectUnknownParams(
        pnh, st::ros_util::commonParams({"rate_hz", "trail_length", "q_scale", "force_scale_m_per_N", "anchor_height_m",
                                         "energy_bar_height_m", "plane_size_m", "odom_timeout_s"}));
    return p;
  }
};

/// The rviz markers of the flight: its parameters, its inputs (odometry, VPs, the master's
/// state) and one MarkerArray per step.
class VizNode {
 public:
  VizNode(ros::NodeHandle& nh, ros::NodeHandle& pnh)
      : nh_(nh), pnh_(pnh), sc_(st::ros_util::loadNodeSystem(pnh)), p_(VizParams::load(pnh)),
        N_(sc_.formation.num_agents), uav_(static_cast<std::size_t>(N_)), probe_(N_) {
    // Static content: obstacle shapes and the limits of each edge (validated once).
    const st::adapters::VizPlaneParams plane{p_.plane_size_m, 0.02};
    for (const auto& o : sc_.obstacles) obstacle_shapes_.push_back(st::adapters::obstacleShapeEnu(o, plane));
    for (const auto& e : sc_.formation.edges) {
      const st::adapters::EdgeLimits L{sc_.vp.inter_vp.collision_distance_m, e.desired_m,
                                       sc_.vp.inter_vp.separation_distance_m};
      L.validate();  // the scenario already guarantees d_col < d_des < d_sep; a bad one refuses to start
      edge_limits_.push_back(L);
    }
    // The nominal start centroid anchors the master's arrows until the first odometry.
    for (const auto& q : sc_.formation.nominal_positions_ned_m) start_centroid_ += st::adapters::nedToEnu(q);
    if (N_ > 0) start_centroid_ /= static_cast<double>(N_);
    for (const st::core::UavId id : st::core::teamIds(N_)) {
      const std::string ns = "/uav" + st::core::to_string(id);
      subs_.push_back(nh.subscribe<nav_msgs::Odometry>(
          ns + "/odom", kStreamQueue, [this, id](const nav_msgs::Odometry::ConstPtr& m) { onOdom(id, *m); },
          ros::VoidConstPtr(), ros::TransportHints().tcpNoDelay()));
      subs_.push_back(nh.subscribe<st::VpState>(ns + "/vp", kStreamQueue,
                                                [this, id](const st::VpState::ConstPtr& m) { onVp(id, *m); },
                                                ros::VoidConstPtr(), ros::TransportHints().tcpNoDelay()));
    }
    subs_.push_back(nh.subscribe<st::MasterState>("/master/state", 1,
                                                  [this](const st::MasterState::ConstPtr& m) { onMaster(*m); }));
    pub_ = nh.advertise<visualization_msgs::MarkerArray>("/viz/markers", 2);
    pub_tracking_ = nh.advertise<st::TrackingWindow>("/viz/tracking", 16);
  }

  int run() {
    st::ros_util::PeriodicLoop loop({"viz", p_.rate_hz, p_.realtime, 10});
    st::ros_util::LoopDiagnosticsPublisher diag(pnh_, "viz");
    diag.add(loop);
    diag.start();
    ROS_INFO("viz_node: %.0f Hz, %d UAVs, %zu edges, %zu obstacles -> /viz/markers, /viz/tracking", p_.rate_hz, N_,
             sc_.formation.edges.size(), sc_.obstacles.size());
    t0_ = ros::Time::now();
    loop.run([this](const ros::Time&, const ros::Time& now) { step(now); });
    auto u = [](std::uint64_t v) { return static_cast<unsigned long long>(v); };
    // stderr directly: after ros::shutdown() rosconsole drops ROS_* output (as the other nodes).
    std::fprintf(stderr, "[ INFO] viz_node: stopped after %llu marker arrays, %llu VP-odometry pairs; rejected odom %llu, vp %llu, master state %llu\n",
                 u(published_), u(probe_.totalPairs()), u(odom_health_.rejected()), u(vp_health_.rejected()),
                 u(master_health_.rejected()));
    return 0;
  }

 private:
  void onOdom(st::core::UavId id, const nav_msgs::Odometry& m) {
    const auto& p = m.pose.pose;
    const double qn = std::sqrt(p.orientation.x * p.orientation.x + p.orientation.y * p.orientation.y +
                                p.orientation.z * p.orientation.z + p.orientation.w * p.orientation.w);
    const bool ok = finite(p.position) && std::isfinite(qn) && qn > 0.5;
    odom_health_.count(ok ? Rejection::kNone : Rejection::kNonFinite);
    if (!ok) return;
    UavView& u = uav_[id.index()];
    u.has_odom = true;
    u.odom_rx_s = t_loop_;
    u.pos_enu = vec(p.position);
    u.q_enu_flu = p.orientation;
    u.q_enu_flu.x /= qn, u.q_enu_flu.y /= qn, u.q_enu_flu.z /= qn, u.q_enu_flu.w /= qn;
    probe_.addOdom(id, m.header.stamp.toSec(), u.pos_enu);
    ++odom_rx_;
  }
  void onVp(st::core::UavId id, const st::VpState& m) {
    Rejection r = finite(m.position) ? Rejection::kNone : Rejection::kNonFinite;
    if (r == Rejection::kNone && static_cast<int>(m.id) != id.value()) r = Rejection::kMalformed;
    vp_health_.count(r);
    if (r != Rejection::kNone) return;
    UavView& u = uav_[id.index()];
    u.has_vp = true;
    u.vp_enu = vec(m.position);
    probe_.addVp(id, m.header.stamp.toSec(), u.vp_enu);
    ++vp_rx_;
  }
  void onMaster(const st::MasterState& m) {
    const bool ok = finite(m.q) && finite(m.tau) && finite(m.f_human) && std::isfinite(m.energy_J);
    master_health_.count(ok ? Rejection::kNone : Rejection::kNonFinite);
    if (!ok) return;
    master_ = m;
    has_master_ = true;
  }

  void step(const ros::Time& now) {
    t_loop_ = st::ros_util::since(now, t0_);
    st::ros_util::drainRos(nh_);
    visualization_msgs::MarkerArray out;
    addObstacles(&out.markers, now);
    const Vec3 anchor = addUavs(&out.markers, now) + Vec3(0, 0, p_.anchor_height_m);
    addEdges(&out.markers, now);
    if (has_master_) addMaster(&out.markers, anchor, now);
    pub_.publish(out);
    ++published_;
    publishTracking(now);
  }
  /// The tracking probe's window since the previous tick.
  void publishTracking(const ros::Time& now) {
    probe_.process(now.toSec());
    st::TrackingWindow w;
    w.header.stamp = now;
    w.header.frame_id = st::adapters::kWorldFrame;
    if (probe_.hasFirstOdom()) w.first_odom = ros::Time(probe_.firstOdom_s());
    for (const st::adapters::TrackingWindowUav& x : probe_.takeWindow()) {
      w.max_error_m.push_back(x.max_error_m);
      w.pairs.push_back(x.pairs);
      w.last_odom.push_back(x.pairs > 0 ? ros::Time(x.last_odom_s) : ros::Time());
    }
    w.odom_received = odom_rx_;
    w.vp_received = vp_rx_;
    w.rejected = odom_health_.rejected() + vp_health_.rejected();
    pub_tracking_.publish(w);
  }
  void addObstacles(std::vector<Marker>* ms, const ros::Time& now) const {
    for (std::size_t k = 0; k < obstacle_shapes_.size(); ++k) {
      const auto& s = obstacle_shapes_[k];
      const int type = s.type == st::adapters::VizShape::Type::kSphere     ? Marker::SPHERE
                       : s.type == st::adapters::VizShape::Type::kCylinder ? Marker::CYLINDER
                                                                          : Marker::CUBE;
      Marker m = marker("obstacles", static_cast<int>(k), type, now);
      m.pose.position = point(s.center_enu_m);
      m.pose.orientation.x = s.orientation_enu.x(), m.pose.orientation.y = s.orientation_enu.y();
      m.pose.orientation.z = s.orientation_enu.z(), m.pose.orientation.w = s.orientation_enu.w();
      m.scale.x = s.scale_m.x(), m.scale.y = s.scale_m.y(), m.scale.z = s.scale_m.z();
      const bool is_plane = sc_.obstacles[k].kind() == st::core::ObstacleKind::kPlane;
      m.color = colour(is_plane ? Rgba{0.35f, 0.35f, 0.35f, 0.35f} : Rgba{0.62f, 0.58f, 0.52f, 0.85f});
      ms->push_back(m);
    }
  }
  /// UAVs, VPs and trails; returns the team's centroid (the start's before any odometry).
  Vec3 addUavs(std::vector<Marker>* ms, const ros::Time& now) {
    Vec3 centroid = Vec3::Zero();
    int n_pos = 0;
    for (int i = 0; i < N_; ++i) {
      UavView& u = uav_[static_cast<std::size_t>(i)];
      const int marker_id = st::core::UavId::ofIndex(i).value();  // the markers' ids are the UAVs'
      if (u.has_vp) {
        Marker m = marker("vp", marker_id, Marker::SPHERE, now);
        m.pose.position = point(u.vp_enu);
        m.scale.x = m.scale.y = m.scale.z = kVpDiameter_m;
        m.color = colour(uavColour(i, 0.35f));
        ms->push_back(m);
      }
      if (!u.has_odom) continue;
      const bool fresh = t_loop_ - u.odom_rx_s <= p_.odom_timeout_s;
      centroid += u.pos_enu;
      ++n_pos;
      if (fresh) {
        u.trail.push_back(u.pos_enu);
        while (static_cast<int>(u.trail.size()) > p_.trail_length) u.trail.pop_front();
      }
      Marker body = marker("uav_body", marker_id, Marker::CYLINDER, now);
      body.pose.position = point(u.pos_enu);
      body.pose.orientation = u.q_enu_flu;
      body.scale.x = body.scale.y = 2.0 * kBodyRadius_m;
      body.scale.z = kBodyHeight_m;
      body.color = colour(uavColour(i, fresh ? 1.f : 0.3f));
      ms->push_back(body);
      Marker head = marker("uav_heading", marker_id, Marker::ARROW, now);
      head.pose = body.pose;  // pose form: the arrow points along the body's forward axis (FLU x)
      head.scale.x = 0.45, head.scale.y = 0.05, head.scale.z = 0.05;
      head.color = colour({0.1f, 0.1f, 0.1f, fresh ? 1.f : 0.3f});
      ms->push_back(head);
      Marker label = marker("uav_label", marker_id, Marker::TEXT_VIEW_FACING, now);
      label.pose.position = point(u.pos_enu + Vec3(0, 0, 0.35));
      label.scale.z = 0.25;
      label.text = "uav" + std::to_string(marker_id) + (fresh ? "" : " (stale)");
      label.color = colour(uavColour(i));
      ms->push_back(label);
      if (u.trail.size() >= 2) {
        Marker tr = marker("trails", marker_id, Marker::LINE_STRIP, now);
        tr.scale.x = 0.03;
        tr.color = colour(uavColour(i, 0.8f));
        tr.points.reserve(u.trail.size());
        for (const Vec3& q : u.trail) tr.points.push_back(point(q));
        ms->push_back(tr);
      }
    }
    return n_pos > 0 ? Vec3(centroid / n_pos) : start_centroid_;
  }
  /// The edges of G, coloured by their distance to phi^c's barriers.
  void addEdges(std::vector<Marker>* ms, const ros::Time& now) const {
    Marker edges = marker("edges", 0, Marker::LINE_LIST, now);
    edges.scale.x = 0.04;
    for (std::size_t k = 0; k < sc_.formation.edges.size(); ++k) {
      const auto& e = sc_.formation.edges[k];
      const UavView &a = uav_[static_cast<std::size_t>(e.i)], &b = uav_[static_cast<std::size_t>(e.j)];
      if (!a.has_odom || !b.has_odom) continue;
      const auto c = st::adapters::edgeColour((a.pos_enu - b.pos_enu).norm(), edge_limits_[k]);
      const std_msgs::ColorRGBA col = colour({static_cast<float>(c.r), static_cast<float>(c.g), static_cast<float>(c.b), 1.f});
      edges.points.push_back(point(a.pos_enu));
      edges.points.push_back(point(b.pos_enu));
      edges.colors.push_back(col);
      edges.colors.push_back(col);
    }
    ms->push_back(edges.points.empty() ? deleted("edges", 0, now) : edges);
  }
  /// The master: q (scaled), tau and f_human at the device tip, the energy reservoir.
  void addMaster(std::vector<Marker>* ms, const Vec3& anchor, const ros::Time& now) const {
    const Vec3 tip = anchor + p_.q_scale * vec(master_.q);
    ms->push_back(arrow("master", 0, anchor, tip, 0.04, {1.f, 1.f, 1.f, 0.9f}, now));
    Marker dev = marker("master", 1, Marker::SPHERE, now);
    dev.pose.position = point(tip);
    dev.scale.x = dev.scale.y = dev.scale.z = 0.15;
    dev.color = colour({1.f, 1.f, 1.f, 1.f});
    ms->push_back(dev);
    ms->push_back(arrow("master", 2, tip, tip + p_.force_scale_m_per_N * vec(master_.tau), 0.04, {0.9f, 0.1f, 0.9f, 1.f}, now));
    ms->push_back(arrow("master", 3, tip, tip + p_.force_scale_m_per_N * vec(master_.f_human), 0.04, {0.1f, 0.9f, 0.9f, 1.f}, now));
    Marker ml = marker("master", 4, Marker::TEXT_VIEW_FACING, now);
    ml.pose.position = point(anchor + Vec3(0, 0, -0.25));
    ml.scale.z = 0.2;
    ml.text = "q x" + std::to_string(static_cast<int>(std::lround(p_.q_scale))) + "  tau (magenta)  f_h (cyan)";
    ms->push_back(ml);
    const double E_max = sc_.pspm.E_max_J, bar_height = p_.energy_bar_height_m;
    const double E = master_.energy_J, frac = E_max > 0.0 ? std::clamp(E / E_max, 0.0, 1.0) : 0.0;
    const Vec3 base = anchor + Vec3(1.5, 0, 0);  // east of the anchor
    Marker frame = marker("energy", 0, Marker::CUBE, now);
    frame.pose.position = point(base + Vec3(0, 0, 0.5 * bar_height));
    frame.scale.x = frame.scale.y = 0.2, frame.scale.z = bar_height;
    frame.color = colour({0.8f, 0.8f, 0.8f, 0.25f});
    ms->push_back(frame);
    const double h = std::max(frac * bar_height, 1e-3);
    Marker bar = marker("energy", 1, Marker::CUBE, now);
    bar.pose.position = point(base + Vec3(0, 0, 0.5 * h));
    bar.scale.x = bar.scale.y = 0.16, bar.scale.z = h;
    bar.color = colour({static_cast<float>(1.0 - frac), static_cast<float>(frac), 0.2f, 0.9f});
    ms->push_back(bar);
    Marker text = marker("energy", 2, Marker::TEXT_VIEW_FACING, now);
    text.pose.position = point(base + Vec3(0, 0, bar_height + 0.25));
    text.scale.z = 0.25;
    char buf[64];
    std::snprintf(buf, sizeof(buf), "E = %.3f J / %.2f J", E, E_max);
    text.text = buf;
    text.color = colour({1.f, 1.f, 1.f, 1.f});
    ms->push_back(text);
  }

  ros::NodeHandle nh_, pnh_;
  const st::config::SystemConfig sc_;
  const VizParams p_;
  const int N_;
  std::vector<st::adapters::VizShape> obstacle_shapes_;
  std::vector<st::adapters::EdgeLimits> edge_limits_;
  Vec3 start_centroid_ = Vec3::Zero();
  std::vector<UavView> uav_;
  std::vector<ros::Subscriber> subs_;
  ros::Publisher pub_, pub_tracking_;
  st::adapters::TrackingProbe probe_;
  std::uint64_t odom_rx_ = 0, vp_rx_ = 0;
  ros::Time t0_;
  double t_loop_ = 0.0;
  bool has_master_ = false;
  st::MasterState master_;
  st::core::InputHealth odom_health_, vp_health_, master_health_;
  std::uint64_t published_ = 0;
};

int vizMain(ros::NodeHandle& nh, ros::NodeHandle& pnh) { return VizNode(nh, pnh).run(); }

}  // namespace

int main(int argc, char** argv) { return st::ros_util::runNode("viz_node", vizMain, argc, argv); }
