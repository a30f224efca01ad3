// A scenario: everything one flight of the whole human-swarm loop needs, resolved from a YAML
// file in config/scenarios/ plus `--set key=value` overrides (docs/scenarios.md, the
// scenario-runner contract). The file format is documented in docs/scenarios.md.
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
#include <stdexcept>
#include <string>
#include <vector>

#include "swarm_teleop/core/attitude_control.hpp"
#include "swarm_teleop/core/complementary_filter.hpp"
#include "swarm_teleop/core/formation.hpp"
#include "swarm_teleop/core/haptic_feedback.hpp"
#include "swarm_teleop/core/position_control.hpp"
#include "swarm_teleop/core/pspm.hpp"
#include "swarm_teleop/core/velocity_command.hpp"
#include "swarm_teleop/core/vp_integrator.hpp"
#include "swarm_teleop/sim/network_link.hpp"
#include "swarm_teleop/sim/plant.hpp"

namespace swarm_teleop {
namespace sim {

class ScenarioError : public std::runtime_error {
 public:
  explicit ScenarioError(const std::string& what) : std::runtime_error(what) {}
};

/// Loop rates [Hz]. The runner schedules all loops on one integer base tick (the least common
/// multiple of the rates), so every rate is exact; rates must be integers.
struct LoopRates {
  int physics_hz = 1000;   ///< Bullet step, [1000, 10000]
  int master_hz = 2500;    ///< PSPM master and device servo, [100, 10000]
  int attitude_hz = 500;   ///< IMU, complementary filter, eq. (9), mixer, [100, 2000]
  int vp_hz = 150;         ///< VP integration (10)-(12), (14), y_i, [10, 1000]
  int position_hz = 120;   ///< eqs. (7)-(8), [10, 1000]
};

/// What the summary reports beyond the contract's fields.
struct ReportSpec {
  /// When set (finite), summary.json counts the UAVs whose final North position exceeds it
  /// ("uavs_past_line"), e.g. the far side of the wall in experiment 1. NaN = not reported.
  double pass_line_north_m = std::numeric_limits<double>::quiet_NaN();
  /// Time from which the steady-state figures of Theorem 1 are averaged [s]; NaN = none.
  double steady_from_s = std::numeric_limits<double>::quiet_NaN();
};

struct Scenario {
  std::string name;
  std::string description;
  std::string file;             ///< the file it was loaded from
  double duration_s = 30.0;     ///< (0, 1e5]
  std::uint64_t seed = 1;
  LoopRates rates;
  int log_rate_hz = 100;        ///< set by the runner's --log-rate (0 = no log)

  core::Formation formation;    ///< graph G and nominal shape (N = formation.num_agents)
  PlantParams plant;            ///< world, UAV bodies, sensors, device, hand (initial states set)

  // ---- UAV control layer (identical on every UAV) -----------------------------------------
  core::PositionControlParams position;
  core::AttitudeControlParams attitude;
  core::ComplementaryFilterParams filter;
  /// true: the filter is aided by the mocap-differentiated acceleration (an extension of the
  /// paper, ComplementaryFilter::updateCompensated); false: Section III-B exactly.
  bool filter_aided = true;
  /// Memory theta of the mocap alpha-beta-gamma tracker (core/mocap_tracker.hpp), [0.05, 0.99].
  double mocap_tracker_theta = 0.5;

  // ---- VP control layer -------------------------------------------------------------------
  core::VpParams vp;
  std::vector<core::Obstacle> obstacles;  ///< also in plant.obstacles (the same list)

  // ---- teleoperation layer ----------------------------------------------------------------
  core::VelocityCommandParams teleop;
  core::PspmParams pspm;
  core::HapticFeedbackParams feedback;
  std::vector<int> control_set;  ///< N_t, 1-based ids
  std::vector<int> sensing_set;  ///< N_s, 1-based ids
  NetworkLinkParams network;     ///< each direction master <-> UAV (independent streams)

  ReportSpec report;

  /// The resolved scenario as YAML text (block style, keys in schema order).
  std::string resolved_yaml;
};

/// Loads and validates a scenario. Throws ScenarioError (message: "FILE: key: reason").
Scenario loadScenario(const std::string& file, const std::vector<std::string>& overrides = {});

/// The resolved scenario (resolved_yaml) as one line of JSON, for summary.json's "params".
std::string resolvedParamsJson(const Scenario& scenario);

}  // namespace sim
}  // namespace swarm_teleop
