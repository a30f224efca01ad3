// The system configuration: what the on-board computers and the haptic computer know, and all
// that the flight nodes read. Loop rates, the vehicle model of the controllers, gains, the
// formation and its graph, the potentials and the obstacle map, PSPM and the haptic feedback,
// the agent sets, and the sensors' limits and latencies as the software assumes them.
//
// It is the part of a scenario file (docs/scenarios.md) outside the simulator's sections. The
// simulator's sections, `plant` (bodies, sensor noise, wind, device friction), `operator` (the
// human model) and `report` (the runner's summary), are skipped here without being read:
// a system-only file has none of them and starts every node; a full scenario file serves the
// nodes and the simulator alike (docs/flying_real_vehicles.md). sim::loadScenario reads the
// same system sections and then the simulator's.
//
// Loading is strict, as for scenarios: an unknown key, a missing required key, a wrong type or
// an out-of-range value throws ScenarioError naming the file and the dotted key. The resolved
// configuration (file + overrides + defaults) is kept as YAML (resolved_yaml).
//
// Frame: NED world (x North, y East, z Down), SI units; angles in degrees in the file only.
#pragma once

#include <yaml-cpp/yaml.h>

#include <cstdint>
#include <string>
#include <vector>

#include "swarm_teleop/config/yaml_section.hpp"
#include "swarm_teleop/core/attitude_control.hpp"
#include "swarm_teleop/core/complementary_filter.hpp"
#include "swarm_teleop/core/formation.hpp"
#include "swarm_teleop/core/haptic_feedback.hpp"
#include "swarm_teleop/core/obstacles.hpp"
#include "swarm_teleop/core/operator_presence.hpp"
#include "swarm_teleop/core/position_control.hpp"
#include "swarm_teleop/core/pspm.hpp"
#include "swarm_teleop/core/quadrotor_params.hpp"
#include "swarm_teleop/core/tracking_leash.hpp"
#include "swarm_teleop/core/uav_id.hpp"
#include "swarm_teleop/core/velocity_command.hpp"
#include "swarm_teleop/core/vp_integrator.hpp"
#include "swarm_teleop/wire/network_link.hpp"
#include "swarm_teleop/wire/samples.hpp"
#include "swarm_teleop/stack/attitude_layer.hpp"
#include "swarm_teleop/stack/position_layer.hpp"
#include "swarm_teleop/stack/safe_layer.hpp"
#include "swarm_teleop/stack/vp_layer.hpp"

namespace swarm_teleop {
namespace config {

/// Loop rates [Hz]. The runner schedules all loops on one integer base tick (the least common
/// multiple of the rates), so every rate is exact; rates must be integers.
struct LoopRates {
  int physics_hz = 1000;   ///< Bullet step (simulator only), [1000, 10000]
  int master_hz = 2500;    ///< PSPM master and device servo, [100, 10000]
  int attitude_hz = 500;   ///< IMU, complementary filter, eq. (9), mixer, [100, 2000]
  int vp_hz = 150;         ///< VP integration (10)-(12), (14), y_i, [10, 1000]
  int position_hz = 120;   ///< eqs. (7)-(8), [10, 1000]
};

/// The motion-capture feed as the software assumes it.
struct MocapAssumptions {
  double rate_hz = 120.0;    ///< sample rate [Hz], [1, 1000] (default: the position loop's rate)
  double latency_s = 0.005;  ///< sampling-to-delivery latency [s], [0, 1]; compensated by the tracker
};

/// The haptic device (Omega.3) as the haptic computer knows it (data sheet).
struct DeviceLimits {
  double half_edge_m = 0.06;    ///< workspace half-edge [m], [0.01, 1]
  double force_limit_N = 10.0;  ///< norm limit on tau [N], [0.1, 1e3]
};

struct SystemConfig {
  std::string name;
  std::string description;
  std::string file;             ///< the file it was loaded from
  double duration_s = 30.0;     ///< (0, 1e5]
  std::uint64_t seed = 1;       ///< seed of every random stream (core/seed_streams.hpp)
  LoopRates rates;

  /// Graph G and nominal shape (N = formation.num_agents). The nominal positions are placed at
  /// uavs.start_ned_m (turned by uavs.yaw_deg): they are also where each UAV and its VP start.
  core::Formation formation;
  core::QuadrotorParams vehicle;  ///< the controllers' vehicle model (MK-Quadro, Section III-A)

  // ---- UAV control layer (identical on every UAV) -----------------------------------------
  core::PositionControlParams position;
  core::AttitudeControlParams attitude;
  core::ComplementaryFilterParams filter;
  /// true: the filter is aided by the mocap-differentiated acceleration (an extension of the
  /// paper, ComplementaryFilter::updateCompensated); false: Section III-B exactly.
  bool filter_aided = true;
  /// Memory theta of the mocap alpha-beta-gamma tracker (core/mocap_tracker.hpp), [0.05, 0.99].
  double mocap_tracker_theta = core::MocapTrackerParams{}.theta;
  wire::ImuLimits imu_limits;  ///< the IMU's ranges and resolutions (data sheet)
  MocapAssumptions mocap;
  /// The Safe Module's thresholds and rate (safe_module.*); its hover controller and nominal
  /// setpoint rate are the position loop's (set by the loader).
  stack::SafeLayerParams safe;
  /// The attitude loop's IMU / setpoint-loss fallback (attitude_fallback.*).
  core::AttitudeFallbackParams attitude_fallback;
  /// The attitude loop's lost-rotor detector (rotor_fault.*).
  core::RotorFaultParams rotor_fault;

  // ---- VP control layer -------------------------------------------------------------------
  core::VpParams vp;
  /// u^t of eq. (14) yields to the tracking error (vp.leash_*; core/tracking_leash.hpp).
  core::TrackingLeashParams leash;
  std::vector<core::Obstacle> obstacles;  ///< the obstacle map of the potentials (12)

  // ---- teleoperation layer ----------------------------------------------------------------
  core::VelocityCommandParams teleop;
  core::PspmParams pspm;
  core::HapticFeedbackParams feedback;
  std::vector<int> control_set;  ///< N_t, 1-based ids
  std::vector<int> sensing_set;  ///< N_s, 1-based ids
  DeviceLimits device;
  /// The operator's presence at the device (device.presence_sensor, release_s,
  /// release_damping_Nspm; core/operator_presence.hpp).
  core::OperatorPresenceParams presence;
  /// Each direction master <-> UAV, as emulated by the runner and link_emulator_node
  /// (independent streams); the real network replaces it.
  wire::NetworkLinkParams network = emulatedLinkDefaults();
  /// The link between the vehicles, each UAV's VP to the others (the team exchange), as
  /// link_emulator_node emulates it; the real network replaces it. The runner's team exchange is
  /// ideal (stack::Team).
  wire::NetworkLinkParams team_network = emulatedLinkDefaults();

  /// The emulated links' defaults (network.* and team_network.*): a 20 ms one-way delay and no
  /// other impairment; the rest is wire::NetworkLinkParams' own defaults.
  static wire::NetworkLinkParams emulatedLinkDefaults() {
    wire::NetworkLinkParams n;
    n.delay_s = 20.0 * 1e-3;
    return n;
  }

  /// The resolved configuration as YAML text (block style, keys in schema order).
  std::string resolved_yaml;

  int numUavs() const { return formation.num_agents; }
  /// Where UAV `id` and its VP start [m], NED (std::out_of_range outside the team).
  const core::Vec3& startPosition_ned_m(core::UavId id) const {
    return formation.nominal_positions_ned_m.at(id.isUav() ? id.index() : formation.nominal_positions_ned_m.size());
  }
};

/// The per-UAV stack's layer parameters, as every node and the runner build them.
/// The attitude loop's heartbeat to the Safe Module [Hz]: the IMU's age, the attitude estimate
/// and a lost rotor, in the nodes (the Heartbeat message) and the runner alike.
constexpr int kHeartbeatHz = 100;
stack::AttitudeLayerParams attitudeLayerParams(const SystemConfig& sys);
stack::PositionLayerParams positionLayerParams(const SystemConfig& sys);
stack::SafeLayerParams safeLayerParams(const SystemConfig& sys);
stack::VpLayerParams vpLayerParams(const SystemConfig& sys);

/// The top-level sections that belong to the simulator (skipped by loadSystemConfig).
const std::vector<std::string>& simulatorSections();

/// Loads and validates the system configuration of `file` (a system-only file or a full
/// scenario) with `--set`-style overrides "dotted.key=VALUE". Throws ScenarioError.
SystemConfig loadSystemConfig(const std::string& file, const std::vector<std::string>& overrides = {});

// ---- for loaders that build on the system configuration (sim::loadScenario) ---------------

/// Reads `file` (and `extra_files`, whose top-level sections are added; a section present in
/// two files is an error naming both) and applies the overrides. Throws ScenarioError.
YAML::Node loadConfigTree(const std::string& file, const std::vector<std::string>& extra_files,
                          const std::vector<std::string>& overrides);
/// Reads the system sections of `top` (the file's root) into *out, recording the resolved
/// values in `top`; the caller reads its own sections and calls top.done(). Formation files
/// are relative to top.file()'s directory.
void readSystemSections(detail::Section& top, SystemConfig* out);
/// A resolved tree as YAML text (block style), for resolved_yaml.
std::string emitYaml(const YAML::Node& resolved);
/// The core's validation of every system part (a backstop: names the core's keys).
void validateSystem(const SystemConfig& sys);

}  // namespace config
}  // namespace swarm_teleop
