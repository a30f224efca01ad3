// The whole human-swarm loop of the paper in one deterministic process: the engine behind the
// scenario_runner executable (docs/scenarios.md, the contract). It composes exactly the core
// objects that the ROS nodes run (the per-UAV stack, stack/uav_stack.hpp), around the simulated
// plant (plant.hpp), with the team side composed once (stack/team.hpp: the N stacks, the VPs'
// exchange and the proximity term) and the master side likewise (stack/master_side.hpp):
//
//   master, master_hz (2.5 kHz): PSPM (16) -> device (3) <- hand model; y(k) from the uplink
//     through the haptic feedback aggregator (15) or its variants;
//   VP layer, vp_hz (150 Hz), per UAV: u_t of eq. (14) from the q(k) received over the downlink
//     (control set N_t only), VP integration (10) with the potentials (11)-(12) of its
//     neighbours on G and the proximity term (10') with every VP within range (the positions of
//     the previous VP step: stack::Team's exchange) and the obstacles; the UAV
//     sends y_i = (x_dot_i, u^o_i) to the master (sensing set N_s only), the master sends its
//     q(k) to every UAV at this rate;
//   position loop, position_hz (120 Hz): motion capture pose -> velocity estimate -> eqs.
//     (7)-(8) tracking (p, p_dot, p_ddot) of its VP (a stale VP is held);
//   Safe Module, safe_module.rate_hz (250 Hz): watches the setpoints, the mocap and the IMU
//     heartbeat, forwards the setpoint or takes over (hover, land, blind descent);
//   attitude loop, attitude_hz (500 Hz): IMU -> complementary filter (III-B) -> eq. (9) ->
//     mixer -> rotor commands, with the IMU / setpoint-loss fallback;
//   physics, physics_hz (>= 1 kHz): Bullet.
// Every loop runs on one integer base tick (the least common multiple of the rates), so each
// rate is exact and the run is byte-for-byte reproducible. In a tick, the order is: network
// deliveries, master, VP, position, Safe Module, attitude, physics, log. The UAV layers are the
// nodes' own (stack/uav_stack.hpp); the scenario's `faults` are injected between them.
//
// The master <-> UAV network: one NetworkLink per UAV and direction (delay, jitter, loss,
// reordering, duplication), streams seeded from the scenario seed.
//
// Two ways to fly it: runScenario() to the end (the runner), or a ScenarioRun stepped by its
// caller (the Python module, docs/python.md), which may move the hand's target between steps.
// Stepped with the scripted hand, a ScenarioRun takes exactly runScenario()'s ticks, so its
// log.csv is byte-identical to the runner's.
#pragma once

#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "swarm_teleop/core/uav_id.hpp"
#include "swarm_teleop/sim/flight_figures.hpp"
#include "swarm_teleop/sim/run_log_writer.hpp"  // logHeader: log.csv's columns
#include "swarm_teleop/sim/run_state.hpp"
#include "swarm_teleop/sim/scenario.hpp"

namespace swarm_teleop {
namespace sim {

struct RunOptions {
  /// Log rate [Hz], [0, physics rate]; 0 = no log.csv. Default 100 Hz.
  double log_rate_hz = 100.0;
  /// Where log.csv goes; nullptr = no log even if log_rate_hz > 0.
  std::FILE* log = nullptr;
  /// Progress line on this stream every progress_period_wall_s of wall time (nullptr = none).
  std::FILE* progress = nullptr;
  double progress_period_wall_s = 2.0;
};

/// Theorem 1 steady-state averages over [report.steady_from_s, end].
struct SteadyState {
  bool valid = false;
  double from_s = 0.0;
  core::Vec3 q_m = core::Vec3::Zero();              ///< mean device position
  core::Vec3 f_N = core::Vec3::Zero();              ///< mean human force
  core::Vec3 sum_xdot_mps = core::Vec3::Zero();     ///< mean sum_i x_dot_i (true)
  core::Vec3 sum_uo_mps = core::Vec3::Zero();       ///< mean sum_i u^o_i
  double max_speed_mps = 0.0;                       ///< max |x_dot_i| over the window
  double max_qdot_mps = 0.0;                        ///< max |q_dot| over the window
  double min_E_J = 0.0;                             ///< min E(k) over the window
};

/// One UAV's Safe Module outcome.
struct UavOutcome {
  core::UavId uav;
  std::string final_mode;          ///< the Safe Module's mode at the end (pass_through, landed, ...)
  std::string attitude_mode;       ///< the attitude layer's fallback mode at the end
  bool taken_over = false;
  std::string takeover_reason;     ///< the first takeover's reason
  double takeover_s = 0.0;         ///< its time [s]
  double fault_s = 0.0;            ///< the first injected fault's onset [s] (+inf: none)
  double reaction_s = 0.0;         ///< takeover_s - fault_s (NaN without a fault)
  double max_rotor_residual_Nm = 0.0;  ///< the rotor fault detector's largest judged residual
  double max_mocap_innovation_m = 0.0;  ///< the Safe Module's largest mocap prediction error
  double max_attitude_error_rad = 0.0;  ///< its largest low-passed attitude error
  std::string blind_reason;             ///< the mocap verdict behind a blind descent ("none")
};

struct RunSummary {
  double sim_time_s = 0.0;
  double wall_time_s = 0.0;
  double uav_seconds_per_wall_second = 0.0;
  int num_uavs = 0;
  std::uint64_t collisions = 0, uav_uav_contacts = 0, uav_obstacle_contacts = 0;
  double min_interdistance_m = 0.0;
  double max_edge_distance_m = 0.0;
  std::uint64_t separations = 0;
  double min_obstacle_clearance_m = 0.0;
  double max_tracking_error_m = 0.0;
  double min_energy_reservoir_J = 0.0;
  double master_energy_in_J = 0.0;
  /// Master passivity (17): int_0^t f^T q_dot dt >= -(kappa(0) + P(0) + E(0)) at every t.
  /// The bound's right side [J] (kappa: the device's kinetic energy, P = ||q - ybar||_K^2/2 +
  /// ||q||_Kf^2/2, both at the start), the smallest running integral [J], and the master steps
  /// at which the integral was below the bound (more than 1e-9 J).
  double master_bound_J = 0.0;
  double min_master_energy_in_J = 0.0;
  std::uint64_t master_bound_violations = 0;
  double all_past_line_s = -1.0;          ///< first 100 Hz sample with every UAV past the line; -1 = never
  /// Contact events by what they hit: UAV-UAV pairs that are edges of G (the pairs eq. (11)
  /// keeps apart) and those that are not, UAV-floor (a plane obstacle: touchdowns) and UAV-other
  /// obstacle. Their sum is uav_uav_contacts + uav_obstacle_contacts.
  std::uint64_t contacts_uav_uav_in_g = 0, contacts_uav_uav_not_in_g = 0, contacts_floor = 0, contacts_obstacle = 0;
  /// The first contact events (at most kMaxContactEventsListed), for a replay.
  struct Contact {
    double t_s;
    core::UavId uav;
    bool with_uav;
    int other;     ///< the other UAV's id (UavId::value), or the obstacle's 0-based index
    const char* what;  ///< "uav_in_g", "uav_not_in_g", "floor", "obstacle"
  };
  std::vector<Contact> contact_events;
  static constexpr std::size_t kMaxContactEventsListed = 32;
  /// The pairs that are not edges of G (which eq. (11) does not keep apart): how many there are,
  /// the closest any came [m] (+inf: none within FlightFigures::kNonGTrack_m; NaN: none exist),
  /// and the closest approaches of those that came within it, closest first (at most
  /// kMaxNonGApproachesListed). 0-based pair indices.
  std::uint64_t non_g_pairs = 0;
  double min_non_g_interdistance_m = 0.0;
  std::vector<FlightFigures::PairApproach> non_g_approaches;
  static constexpr std::size_t kMaxNonGApproachesListed = 32;
  /// The proximity term (10'): VP steps with a pair within its range (summed over UAVs), and the
  /// most pairs within range at one step.
  std::uint64_t proximity_active_vp_steps = 0, proximity_max_pairs = 0;
  double cf_rms_error_deg = 0.0;
  double cf_max_error_deg = 0.0;
  double final_max_edge_error_m = 0.0;    ///< |d_ij - desired| at the end, over G
  int uavs_past_line = -1;                ///< report.pass_line_north_m; -1 = not asked
  double min_uav_altitude_m = 0.0;        ///< min -z over UAVs and time
  SteadyState steady;
  std::uint64_t pspm_passthrough = 0, pspm_modulated = 0;
  std::uint64_t device_saturations = 0;
  NetworkLinkCounts downlink, uplink;     ///< summed over UAVs
  std::uint64_t rejected_inputs = 0;      ///< sum of every unit's InputHealth rejections
  std::uint64_t ticks_master = 0, ticks_vp = 0, ticks_position = 0, ticks_safe = 0, ticks_attitude = 0,
                ticks_physics = 0, log_rows = 0;
  /// Physics steps taken by the free-flight shortcut (BulletWorldParams::free_flight_shortcut).
  std::uint64_t ticks_physics_shortcut = 0;
  /// Wall time per layer [s] (where the time goes; measured with steady_clock per layer).
  double wall_master_s = 0.0, wall_vp_s = 0.0, wall_position_s = 0.0, wall_safe_s = 0.0, wall_attitude_s = 0.0,
         wall_physics_s = 0.0, wall_log_s = 0.0, wall_figures_s = 0.0;
  std::vector<UavOutcome> uavs;  ///< per UAV, in id order
};

/// One run, stepped by its caller. The base tick loop of the header comment, executed a whole
/// number of physics steps at a time; between steps the plant is at t_s() and every loop has
/// run at each of its ticks before t_s(). Not thread-safe; distinct runs share nothing.
class ScenarioRun {
 public:
  /// Copies scenario and options (options.log and .progress are borrowed; they must outlive
  /// the run). Throws ScenarioError on an impossible schedule or log rate.
  ScenarioRun(const Scenario& scenario, const RunOptions& options);
  ~ScenarioRun();
  ScenarioRun(const ScenarioRun&) = delete;
  ScenarioRun& operator=(const ScenarioRun&) = delete;

  /// Advances by n >= 1 physics steps (fewer at the end: the run stops at the duration, after
  /// the last tick's loops and log row). Returns the physics steps taken. Throws
  /// std::logic_error after finish().
  long long step(long long n_physics_steps);
  /// Steps to the end.
  void runToEnd();
  bool done() const;
  double t_s() const;               ///< the plant's simulated time [s]
  double duration_s() const;
  double physicsPeriod_s() const;   ///< 1 / physics_hz [s]

  /// The hand's target from the next step on [m], device frame, each component in
  /// [-0.2, 0.2] (HumanHand::setTargetOverride). Returns false (and keeps the previous target)
  /// for a non-finite or out-of-range target.
  bool setHandTarget(const core::Vec3& target_m);
  /// Back to the scenario's operator script.
  void clearHandTarget();

  RunState state() const;
  /// The summary of the run so far (the whole run once done()); once: the run cannot be
  /// stepped after it. wall_time_s is the wall time spent inside step().
  RunSummary finish();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Runs the scenario to scenario.duration_s. Throws ScenarioError on an impossible schedule.
RunSummary runScenario(const Scenario& scenario, const RunOptions& options);

/// summary.json text: the contract's fields, the extras above and "params".
std::string summaryJson(const Scenario& scenario, const RunSummary& summary);

}  // namespace sim
}  // namespace swarm_teleop
