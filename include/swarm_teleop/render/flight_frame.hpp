// What one snapshot of a flight shows, and where it comes from (docs/pictures.md: OSMesa
// snapshots). ROS-free: Eigen, std and the core only (the bag reader, which needs ROS, is
// render/bag_track.hpp, a separate library).
//
// * FlightTrack: the time series of a flight, one TrackSample per log tick, all in world NED
//   (the core's frame, the paper's). From a scenario_runner run (loadRunnerLog: log.csv,
//   docs/scenarios.md) or from a recorded ROS bag (render/bag_track.hpp: ENU topics converted
//   to NED by adapters/ros_conversions.hpp, the one conversion place).
// * SceneSpec: the static part from the scenario: obstacles (core::Obstacle, NED) and the
//   edges of G with the limits of phi^c (eq. (11)) that colour them (adapters/viz_geometry.hpp).
// * FlightFrame: what the renderer draws at one time t: per UAV the position and attitude
//   (R body FRD -> world NED), its VP p_i and its trail (the positions of the last
//   TrailParams::length_s seconds), the edges and obstacles, and the device state (q, tau,
//   f_human, E) of the master. The renderer converts NED -> ENU (adapters/frames.hpp) itself.
//
// Units: SI (m, s, rad, N, J). Frames: world NED, body FRD.
#pragma once

#include <string>
#include <vector>

#include "swarm_teleop/adapters/viz_geometry.hpp"
#include "swarm_teleop/core/common.hpp"
#include "swarm_teleop/core/formation.hpp"
#include "swarm_teleop/core/obstacles.hpp"

namespace swarm_teleop {
namespace render {

using core::Mat3;
using core::Vec3;

/// One UAV at one log tick. has_pos / has_vp are false until the first valid datum.
struct UavSample {
  bool has_pos = false;
  Vec3 pos_ned_m = Vec3::Zero();  ///< x_i [m], NED
  Vec3 rpy_rad = Vec3::Zero();    ///< true attitude (roll, pitch, yaw), ZYX, NED/FRD (core/rotation.hpp)
  bool has_vp = false;
  Vec3 vp_ned_m = Vec3::Zero();   ///< p_i [m], NED
};

/// The master's device at one tick (eqs. (3), (16)). valid = false: not drawn.
struct DeviceSample {
  bool valid = false;
  Vec3 q_m = Vec3::Zero();        ///< device position q [m], device frame mapped to world NED
  Vec3 tau_N = Vec3::Zero();      ///< PSPM force tau of eq. (16) [N], NED
  Vec3 f_human_N = Vec3::Zero();  ///< human force f [N], NED
  double energy_J = 0.0;          ///< reservoir E [J]
};

struct TrackSample {
  double t_s = 0.0;                ///< flight time [s]
  std::vector<UavSample> uavs;     ///< size FlightTrack::num_uavs
  DeviceSample device;
};

/// A flight: samples in strictly increasing t_s.
struct FlightTrack {
  int num_uavs = 0;
  std::vector<TrackSample> samples;
  double startTime() const { return samples.empty() ? 0.0 : samples.front().t_s; }
  double endTime() const { return samples.empty() ? 0.0 : samples.back().t_s; }
  /// Index of the last sample with t_s <= t (0 when t is before the first). samples non-empty.
  std::size_t indexAt(double t_s) const;
};

/// One edge of G (0-based agents) with the limits that colour it (viz_geometry edgeColour).
struct EdgeSpec {
  int i = 0, j = 1;
  adapters::EdgeLimits limits;
};

/// The static scene of a scenario.
struct SceneSpec {
  std::vector<core::Obstacle> obstacles;  ///< NED
  std::vector<EdgeSpec> edges;
  double energy_max_J = 1.0;              ///< E-bar of PSPM (the energy bar's full height), > 0
};

/// SceneSpec from a formation (edges, d_des), the obstacle list and phi^c's d_col / d_sep
/// [m]. Throws core::ParamError ("viz.edge.*") unless 0 < d_col < d_des < d_sep for every edge,
/// or "render.energy_max_J" unless E_max > 0.
SceneSpec makeScene(const core::Formation& formation, const std::vector<core::Obstacle>& obstacles,
                    double collision_distance_m, double separation_distance_m, double energy_max_J);

/// Trails: the UAV positions of the last length_s seconds, one every spacing_s.
struct TrailParams {
  double length_s = 10.0;   ///< [0, 1e5]; 0 = no trail (the viz_node default: 200 ticks at 20 Hz)
  double spacing_s = 0.05;  ///< (0, 10]
  /// Throws core::ParamError naming "render.trail.length_s" / "render.trail.spacing_s".
  void validate() const;
};

struct UavFrame {
  bool valid = false;                    ///< false: no position yet (not drawn)
  Vec3 pos_ned_m = Vec3::Zero();
  Mat3 R_ned_frd = Mat3::Identity();     ///< body FRD -> world NED
  bool has_vp = false;
  Vec3 vp_ned_m = Vec3::Zero();
  std::vector<Vec3> trail_ned_m;         ///< oldest first, ends at pos_ned_m
};

struct FlightFrame {
  double t_s = 0.0;
  std::vector<UavFrame> uavs;
  std::vector<EdgeSpec> edges;
  std::vector<core::Obstacle> obstacles;
  DeviceSample device;
  double energy_max_J = 1.0;
};

/// The frame at t (the last sample at or before t; t clamped to the track). track non-empty,
/// trail valid (std::invalid_argument / core::ParamError otherwise).
FlightFrame frameAt(const FlightTrack& track, const SceneSpec& scene, double t_s, const TrailParams& trail = {});

/// A scenario_runner log.csv (docs/scenarios.md): columns t, q_*, tau_*, f_*, E, x{i}_*,
/// p{i}_*, rpy{i}_* are read (others ignored); N = the number of x{i}_0 columns. Throws
/// std::runtime_error naming the file (and line / column) when the file is missing, a needed
/// column is absent, a value does not parse, or t does not increase. Rows with a non-finite
/// value keep that UAV's / the device's previous state (safe hold; counted in *rejected_rows).
FlightTrack loadRunnerLog(const std::string& csv_path, std::size_t* rejected_rows = nullptr);

}  // namespace render
}  // namespace swarm_teleop
