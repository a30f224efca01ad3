// A scenario: everything one flight of the whole human-swarm loop needs, resolved from a YAML
// file in config/scenarios/ plus `--set key=value` overrides (docs/scenarios.md, the
// scenario-runner contract). The file format is documented in docs/scenarios.md.
//
// A scenario is the system configuration (config/system_config.hpp: what the flight software
// knows; the nodes read only that part) plus the simulator's sections: `plant` (bodies, sensor
// noise, wind, device friction), `operator` (the human model) and `report`. The plant part may
// come from a file of its own (loadScenario's plant_files), so that the nodes of a flight can
// read a system-only file while sim_node adds the plant.
//
// Loading is strict: an unknown key, a missing required key, a wrong type or an out-of-range
// value throws ScenarioError naming the file and the dotted key. Every value that the file
// does not give takes a documented default, and the *resolved* scenario (file + overrides +
// defaults) is kept as a YAML tree (resolved_yaml) for summary.json's "params".
//
// Overrides: "a.b.c=VALUE" sets the scenario value at dotted path a.b.c before validation;
// VALUE is parsed as YAML ("0.1", "[1,2]", "velocity"). An override of a key the schema does
// not know fails exactly like an unknown key in the file.
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "swarm_teleop/config/system_config.hpp"
#include "swarm_teleop/core/uav_id.hpp"
#include "swarm_teleop/wire/network_link.hpp"
#include "swarm_teleop/sim/plant.hpp"

namespace swarm_teleop {
namespace sim {

using config::LoopRates;
using config::ScenarioError;
using wire::NetworkLink;
using wire::NetworkLinkCounts;
using wire::NetworkLinkParams;

/// What the summary reports beyond the contract's fields.
struct ReportSpec {
  /// When set (finite), summary.json counts the UAVs whose final North position exceeds it
  /// ("uavs_past_line"), e.g. the far side of the wall in experiment 1. NaN = not reported.
  double pass_line_north_m = std::numeric_limits<double>::quiet_NaN();
  /// Time from which the steady-state figures of Theorem 1 are averaged [s]; NaN = none.
  double steady_from_s = std::numeric_limits<double>::quiet_NaN();
};

/// A fault injected by the runner into one UAV's stack or plant (scenario key `faults`, a list of
/// {kind, uav, at_s, duration_s, magnitude}), active in [at_s, at_s + duration_s) (duration_s
/// omitted: to the end of the run). docs/scenarios.md "Faults" lists what each kind does, the
/// meaning, unit and default of its magnitude, and the Safe Module rule it meets.
enum class FaultKind {
  kPositionSilent,   ///< the position loop's setpoints stop reaching the Safe Module
  kNanSetpoint,      ///< the setpoints it receives are NaN
  kSetpointRate,     ///< only a fraction (magnitude) of the setpoints arrive
  kSetpointStall,    ///< every 0.25 s the setpoints are held back magnitude [s], then arrive at once
  kSetpointTilt,     ///< the setpoints arrive with roll = magnitude [rad]
  kMocapFreeze,      ///< the motion capture repeats the UAV's last pose
  kMocapDropout,     ///< no mocap sample arrives
  kMocapJump,        ///< the mocap position is offset by magnitude [m] north
  kImuLoss,          ///< the attitude loop receives no IMU sample
  kImuSaturation,    ///< the gyro's x axis reads its full scale (flagged saturated)
  kImuBias,          ///< a gyro bias step of magnitude [rad/s] about body x
  kRotorLoss,        ///< rotor 1 (front) gives no thrust
  kRotorDegrade,     ///< rotor 1 loses the fraction magnitude of its thrust
  kPositionRestart,  ///< the position layer dies, and after duration_s a fresh one starts
  kMasterLost,       ///< no message between the master and this UAV, either way
  kClockJump         ///< at at_s the UAV's clock steps back by magnitude [s]
};
constexpr int kNumFaultKinds = 16;
const char* toString(FaultKind kind);

struct FaultSpec {
  FaultKind kind = FaultKind::kPositionSilent;
  core::UavId uav{1};  ///< in [1, N]
  double at_s = 0.0;  ///< onset [s], [0, duration_s]
  double duration_s = std::numeric_limits<double>::infinity();  ///< (0, inf]; inf: to the end
  double magnitude = 0.0;  ///< kind-specific (see FaultKind); the kind's default when omitted
  bool activeAt(double t_s) const { return t_s >= at_s && t_s < at_s + duration_s; }
};

/// The system configuration (the flight software's part, inherited) and the simulator's.
struct Scenario : config::SystemConfig {
  int log_rate_hz = 100;        ///< set by the runner's --log-rate (0 = no log)
  /// World, UAV bodies, sensors, device, hand (initial states set). The plant's vehicle,
  /// sensor limits and latency are the system's (the simulated hardware is as specified).
  PlantParams plant;
  ReportSpec report;
  std::vector<FaultSpec> faults;  ///< injected by the runner, in the file's order
};

/// Loads and validates a scenario: `file`, plus the top-level sections of each of
/// `plant_files` (e.g. a plant-only file next to a system-only one), then `overrides`.
/// Throws ScenarioError (message: "FILE: key: reason").
Scenario loadScenario(const std::string& file, const std::vector<std::string>& overrides = {},
                      const std::vector<std::string>& plant_files = {});

/// The resolved scenario (resolved_yaml) as one line of JSON, for summary.json's "params".
std::string resolvedParamsJson(const Scenario& scenario);

}  // namespace sim
}  // namespace swarm_teleop
