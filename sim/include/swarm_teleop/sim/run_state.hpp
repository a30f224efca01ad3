// The state of a scenario run between two steps (ScenarioRun::state(), scenario_run.hpp): what a
// caller that steps the run itself sees (the Python module's state, docs/python.md). A copy,
// taken when asked; per-UAV vectors in id order (index UavId::index()). World frame NED, device
// frame as the master maps it (x North, y East, z Down), SI units; the names carry both.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "swarm_teleop/core/common.hpp"

namespace swarm_teleop {
namespace sim {

struct RunState {
  double t_s = 0.0;            ///< simulated time of the plant [s] (physics steps / physics_hz)
  std::uint64_t physics_steps = 0;
  bool done = false;           ///< the run has reached the scenario's duration

  // Per UAV, the truth (Bullet) ...
  std::vector<core::Vec3> pos_ned_m, vel_ned_mps;
  std::vector<core::Vec3> rpy_rad;              ///< roll, pitch, yaw (ZYX) of the true attitude
  // ... and the flight software's estimate: the position loop's tracked state (motion capture,
  // velocity estimate) and the complementary filter's roll / pitch with the pose's yaw.
  std::vector<core::Vec3> est_pos_ned_m, est_vel_ned_mps, est_rpy_rad;
  // Per UAV, its virtual point p_i, p_dot_i (eq. (10)).
  std::vector<core::Vec3> vp_pos_ned_m, vp_vel_ned_mps;
  /// Per UAV, the distance of its centre to the nearest obstacle that is not a plane (the
  /// floor) [m]; +inf without such an obstacle.
  std::vector<double> obstacle_distance_m;
  /// Per UAV, the Safe Module's mode (core::toString(SafeMode)) and whether it has taken over.
  std::vector<std::string> safe_mode;
  std::vector<bool> taken_over;

  // The device (eq. (3)) and the master.
  core::Vec3 q_m = core::Vec3::Zero();        ///< tip position, device frame
  core::Vec3 qdot_mps = core::Vec3::Zero();   ///< tip velocity
  core::Vec3 tau_N = core::Vec3::Zero();      ///< the master's force of eq. (16), the last one
  core::Vec3 hand_force_N = core::Vec3::Zero();  ///< the hand's force f on the device, the last one
  core::Vec3 hand_target_m = core::Vec3::Zero();  ///< where the hand pulls (override or script)
  double E_J = 0.0;                           ///< PSPM's reservoir E(k)

  // The team as one body: its centroid and mean velocity (means over the UAVs, truth), the
  // nearest obstacle of any UAV (min of obstacle_distance_m), and its rear (min North).
  core::Vec3 centroid_ned_m = core::Vec3::Zero();
  core::Vec3 centroid_vel_ned_mps = core::Vec3::Zero();
  double min_obstacle_distance_m = 0.0;
  double min_north_m = 0.0;

  // Running figures (so far).
  std::uint64_t uav_uav_contacts = 0, uav_obstacle_contacts = 0;  ///< contact events
  std::uint64_t separations = 0;             ///< separation episodes (an edge of G beyond d_s)
  double max_edge_error_m = 0.0;             ///< now: max over G of | |x_i - x_j| - d_des |
  std::uint64_t takeovers = 0;               ///< UAVs the Safe Module has taken over
};

}  // namespace sim
}  // namespace swarm_teleop
