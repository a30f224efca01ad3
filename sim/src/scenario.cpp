// Strict scenario loading (scenario.hpp). The file is read through a `Section` that consumes
// keys one by one, validating type and range at the point of reading and writing the resolved
// value (given or default) into an output YAML tree in schema order; at the end of a section
// any key that was not consumed is an unknown key. The system sections are read by
// config::readSystemSections (src/config/system_config.cpp), the simulator's here: each key's
// schema is written exactly once, and docs/scenarios.md documents the same keys.
#include "swarm_teleop/sim/scenario.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cstdlib>
#include <cmath>
#include <set>
#include <sstream>

#include "swarm_teleop/config/yaml_section.hpp"
#include "swarm_teleop/config/formation_yaml.hpp"
#include "swarm_teleop/config/yaml_node.hpp"
#include "swarm_teleop/core/agent_sets.hpp"
#include "swarm_teleop/core/rotation.hpp"

namespace swarm_teleop {
namespace sim {

namespace {

using core::Vec3;

constexpr double kDeg = core::kPi / 180.0;
using config::detail::fmt;
using config::detail::Section;
using config::detail::toJson;

std::vector<OperatorKeyframe> buildScript(YAML::Node list, const std::string& file, YAML::Node* resolved) {
  std::vector<OperatorKeyframe> script;
  YAML::Node out(YAML::NodeType::Sequence);
  if (list && !list.IsNull()) {
    if (!list.IsSequence()) throw ScenarioError(file + ": operator.script: expected a list of keyframes");
    for (std::size_t i = 0; i < list.size(); ++i) {
      Section s(list[i], "operator.script[" + std::to_string(i) + "]", &file);
      OperatorKeyframe k;
      k.t_s = s.req("t_s", 0.0, 1e5);
      k.target_m = s.vec3("target_m", Vec3::Zero(), -0.2, 0.2);
      k.hold = s.flag("hold", k.hold);
      k.released = s.flag("released", k.released);
      script.push_back(k);
      YAML::Node r = s.done();
      r.SetStyle(YAML::EmitterStyle::Flow);
      out.push_back(r);
    }
  }
  *resolved = out;
  return script;
}

/// Per kind: its magnitude's default and range (lo == hi == 0: the kind takes no magnitude).
struct FaultMagnitude {
  double def, lo, hi;
};
FaultMagnitude magnitudeOf(FaultKind k) {
  switch (k) {
    case FaultKind::kSetpointRate: return {0.5, 0.0, 1.0};
    case FaultKind::kSetpointStall: return {0.03, 0.001, 1.0};
    case FaultKind::kSetpointTilt: return {1.0, -3.2, 3.2};
    case FaultKind::kMocapJump: return {0.5, -100.0, 100.0};
    case FaultKind::kImuBias: return {0.3, -10.0, 10.0};
    case FaultKind::kRotorDegrade: return {0.5, 0.0, 1.0};
    case FaultKind::kClockJump: return {1.0, 0.0, 1e4};
    default: return {0.0, 0.0, 0.0};
  }
}

std::vector<FaultSpec> buildFaults(YAML::Node list, const std::string& file, int num_uavs, double duration_s,
                                   YAML::Node* resolved) {
  std::vector<FaultSpec> faults;
  YAML::Node out(YAML::NodeType::Sequence);
  std::vector<std::string> kinds;
  for (int k = 0; k < kNumFaultKinds; ++k) kinds.push_back(toString(static_cast<FaultKind>(k)));
  if (list && !list.IsNull()) {
    if (!list.IsSequence()) throw ScenarioError(file + ": faults: expected a list of {kind, uav, at_s}");
    for (std::size_t i = 0; i < list.size(); ++i) {
      Section s(list[i], "faults[" + std::to_string(i) + "]", &file);
      FaultSpec f;
      const std::string kind = s.str("kind", "", kinds);
      for (int k = 0; k < kNumFaultKinds; ++k)
        if (kind == kinds[static_cast<std::size_t>(k)]) f.kind = static_cast<FaultKind>(k);
      if (!s.has("uav")) s.fail(s.key("uav"), "missing required key");
      f.uav = core::UavId(s.integer("uav", 1, 1, num_uavs));
      f.at_s = s.req("at_s", 0.0, duration_s);
      if (s.has("duration_s")) f.duration_s = s.num("duration_s", 1.0, 1e-6, 1e6);
      else if (f.kind == FaultKind::kPositionRestart) f.duration_s = 2.0;  // a process restart takes seconds
      const FaultMagnitude m = magnitudeOf(f.kind);
      if (m.lo == 0.0 && m.hi == 0.0) {
        if (s.has("magnitude")) s.fail(s.key("magnitude"), "fault kind " + kind + " takes no magnitude");
      } else {
        f.magnitude = s.num("magnitude", m.def, m.lo, m.hi);
      }
      faults.push_back(f);
      YAML::Node r = s.done();
      r.SetStyle(YAML::EmitterStyle::Flow);
      out.push_back(r);
    }
  }
  *resolved = out;
  return faults;
}

}  // namespace

const char* toString(FaultKind kind) {
  switch (kind) {
    case FaultKind::kPositionSilent: return "position_silent";
    case FaultKind::kNanSetpoint: return "nan_setpoint";
    case FaultKind::kSetpointRate: return "setpoint_rate";
    case FaultKind::kSetpointStall: return "setpoint_stall";
    case FaultKind::kSetpointTilt: return "setpoint_tilt";
    case FaultKind::kMocapFreeze: return "mocap_freeze";
    case FaultKind::kMocapDropout: return "mocap_dropout";
    case FaultKind::kMocapJump: return "mocap_jump";
    case FaultKind::kImuLoss: return "imu_loss";
    case FaultKind::kImuSaturation: return "imu_saturation";
    case FaultKind::kImuBias: return "imu_bias";
    case FaultKind::kRotorLoss: return "rotor_loss";
    case FaultKind::kRotorDegrade: return "rotor_degrade";
    case FaultKind::kPositionRestart: return "position_restart";
    case FaultKind::kMasterLost: return "master_lost";
    case FaultKind::kClockJump: return "clock_jump";
  }
  return "unknown";
}

std::string resolvedParamsJson(const Scenario& scenario) {
  std::string out;
  toJson(YAML::Load(scenario.resolved_yaml), &out);
  return out;
}

namespace {

/// The plant's parts that the system specifies (the vehicle, the sensors' limits and rates, the
/// device): the simulated hardware is as the system configuration says.
void plantFromSystem(Scenario& sc) {
  sc.plant.quadrotor.vehicle = sc.vehicle;
  ImuParams& ip = sc.plant.imu;
  ip.rate_hz = sc.rates.attitude_hz;
  ip.accel_resolution_mps2 = sc.imu_limits.accel_resolution_mps2;
  ip.accel_range_mps2 = sc.imu_limits.accel_range_mps2;
  ip.gyro_resolution_rps = sc.imu_limits.gyro_resolution_rps;
  ip.gyro_range_rps = sc.imu_limits.gyro_range_rps;
  MocapParams& mp = sc.plant.mocap;
  mp.rate_hz = sc.mocap.rate_hz;
  mp.latency_s = sc.mocap.latency_s;
  sc.plant.device.half_edge_m = sc.device.half_edge_m;
  sc.plant.device.force_limit_N = sc.device.force_limit_N;
  sc.plant.device.dt_s = 1.0 / sc.rates.master_hz;
}

/// plant.*: the simulated hardware's own (drag, sensor noise, wind, device friction, physics).
void readPlant(Section& top, const std::string& file, Scenario& sc) {
  ImuParams& ip = sc.plant.imu;
  MocapParams& mp = sc.plant.mocap;
  {
    Section pl = top.sub("plant");
    {
      Section s = pl.sub("vehicle");
      sc.plant.quadrotor.drag_coeff_Nspm = s.num("drag_coeff_Nspm", sc.plant.quadrotor.drag_coeff_Nspm, 0.0, 100.0);
      sc.plant.quadrotor.collision_radius_m =
          s.num("collision_radius_m", sc.plant.quadrotor.collision_radius_m, 0.05, 5.0);
      pl.put("vehicle", s.done());
    }
    {
      Section im = pl.sub("imu");
      ip.accel_noise_std_mps2 = im.num("accel_noise_std_mps2", ip.accel_noise_std_mps2, 0.0, 10.0);
      ip.accel_bias_std_mps2 = im.num("accel_bias_std_mps2", ip.accel_bias_std_mps2, 0.0, 5.0);
      ip.gyro_noise_std_rps = im.num("gyro_noise_std_rps", ip.gyro_noise_std_rps, 0.0, 1.0);
      ip.gyro_bias_std_rps = im.num("gyro_bias_std_rps", ip.gyro_bias_std_rps, 0.0, 1.0);
      ip.gyro_bias_walk_rps_per_sqrt_s = im.num("gyro_bias_walk_rps_per_sqrt_s", ip.gyro_bias_walk_rps_per_sqrt_s, 0.0, 1.0);
      pl.put("imu", im.done());
    }
    {
      Section mc = pl.sub("mocap");
      mp.position_noise_std_m = mc.num("position_noise_std_m", mp.position_noise_std_m, 0.0, 0.1);
      mc.numInUnit("attitude_noise_std_deg", &mp.attitude_noise_std_rad, kDeg, 0.0, 5.0);
      mp.dropout = mc.num("dropout", mp.dropout, 0.0, 0.9);
      pl.put("mocap", mc.done());
    }
    {
      Section s = pl.sub("wind");
      WindParams& w = sc.plant.wind;
      w.mean_force_ned_N = s.vec3("mean_force_ned_N", w.mean_force_ned_N, -50.0, 50.0);
      w.turbulence_std_N = s.num("turbulence_std_N", w.turbulence_std_N, 0.0, 20.0);
      w.turbulence_tau_s = s.num("turbulence_tau_s", w.turbulence_tau_s, 1e-3, 100.0);
      YAML::Node gl = s.raw("gusts");
      YAML::Node gout(YAML::NodeType::Sequence);
      if (gl && !gl.IsNull()) {
        if (!gl.IsSequence()) s.fail(s.key("gusts"), "expected a list");
        for (std::size_t i = 0; i < gl.size(); ++i) {
          Section g(gl[i], "plant.wind.gusts[" + std::to_string(i) + "]", &file);
          DiscreteGust d;
          d.start_s = g.req("start_s", 0.0, 1e5);
          d.duration_s = g.req("duration_s", 1e-3, 100.0);
          d.amplitude_ned_N = g.vec3("amplitude_ned_N", Vec3::Zero(), -50.0, 50.0);
          w.gusts.push_back(d);
          gout.push_back(g.done());
        }
      }
      s.put("gusts", gout);
      pl.put("wind", s.done());
    }
    {
      Section s = pl.sub("device");
      sc.plant.device.viscous_damping_Nspm = s.num("viscous_damping_Nspm", sc.plant.device.viscous_damping_Nspm, 0.0, 100.0);
      pl.put("device", s.done());
    }
    {
      Section s = pl.sub("physics");
      BulletWorldParams& w = sc.plant.world;
      w.free_flight_shortcut = s.flag("free_flight_shortcut", w.free_flight_shortcut);
      w.shortcut_clearance_m = s.num("shortcut_clearance_m", w.shortcut_clearance_m, 0.05, 10.0);
      pl.put("physics", s.done());
    }
    top.put("plant", pl.done());
  }
}

/// operator.*, report.* and faults: the simulated hand and its script, what the report measures,
/// the faults the runner injects.
void readOperatorReportFaults(Section& top, const std::string& file, Scenario& sc) {
  {  // ---- the simulated operator
    Section s = top.sub("operator");
    HumanHandParams& h = sc.plant.hand;
    h.stiffness_Npm = s.num("stiffness_Npm", h.stiffness_Npm, 0.0, 5000.0);
    h.damping_Nspm = s.num("damping_Nspm", h.damping_Nspm, 0.0, 200.0);
    h.max_force_N = s.num("max_force_N", h.max_force_N, 0.1, 100.0);
    YAML::Node sres;
    h.script = buildScript(s.raw("script"), file, &sres);
    s.put("script", sres);
    top.put("operator", s.done());
  }
  {
    Section s = top.sub("report");
    sc.report.pass_line_north_m = s.num("pass_line_north_m", std::numeric_limits<double>::quiet_NaN(), -1e4, 1e4);
    sc.report.steady_from_s = s.num("steady_from_s", std::numeric_limits<double>::quiet_NaN(), 0.0, 1e5);
    top.put("report", s.done());
  }
  {
    YAML::Node fres;
    sc.faults = buildFaults(top.raw("faults"), file, sc.numUavs(), sc.duration_s, &fres);
    top.put("faults", fres);
  }
}

/// The plant's world and start: the system's obstacles, the physics step, the seed, each UAV at
/// its formation position.
void plantWorldAndStart(Scenario& sc) {
  sc.plant.obstacles = sc.obstacles;
  sc.plant.physics_dt_s = 1.0 / sc.rates.physics_hz;
  sc.plant.seed = sc.seed;
  sc.plant.initial_states.clear();
  for (const auto& p : sc.formation.nominal_positions_ned_m) {
    core::RigidBodyState s0;
    s0.pos_ned_m = p;
    sc.plant.initial_states.push_back(s0);
  }

}

}  // namespace

Scenario loadScenario(const std::string& file, const std::vector<std::string>& overrides,
                      const std::vector<std::string>& plant_files) {
  YAML::Node root = config::loadConfigTree(file, plant_files, overrides);

  Scenario sc;
  Section top(root, "", &file);
  config::readSystemSections(top, &sc);
  plantFromSystem(sc);
  readPlant(top, file, sc);
  readOperatorReportFaults(top, file, sc);
  YAML::Node resolved = top.done();
  plantWorldAndStart(sc);

  // Backstop: the core's own validation (names the core's keys).
  config::validateSystem(sc);
  try {
    sc.plant.validate();
  } catch (const core::ParamError& e) {
    throw ScenarioError(file + ": " + e.what());
  }

  sc.resolved_yaml = config::emitYaml(resolved);
  return sc;
}

}  // namespace sim
}  // namespace swarm_teleop
