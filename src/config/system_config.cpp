// The system configuration loader (system_config.hpp; keys: docs/scenarios.md).
#include "swarm_teleop/config/system_config.hpp"
#include "swarm_teleop/stack/team.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <sstream>

#include "swarm_teleop/config/formation_yaml.hpp"
#include "swarm_teleop/core/rotation.hpp"

namespace swarm_teleop {
namespace config {

namespace {

using core::Vec3;
using detail::Section;

constexpr double kDeg = core::kPi / 180.0;

/// Sets `value` (YAML text) at dotted `path` in `root`, creating maps on the way.
void applyOverride(YAML::Node root, const std::string& spec, const std::string& file) {
  const auto eq = spec.find('=');
  if (eq == std::string::npos || eq == 0)
    throw ScenarioError(file + ": --set '" + spec + "': expected key=value");
  const std::string path = spec.substr(0, eq);
  YAML::Node value;
  try {
    value = YAML::Load(spec.substr(eq + 1));
  } catch (const YAML::Exception& e) {
    throw ScenarioError(file + ": --set " + path + ": value is not valid YAML: " + e.what());
  }
  const std::string shape = yamlShapeError(value, path);
  if (!shape.empty()) throw ScenarioError(file + ": --set " + shape);
  std::vector<std::string> parts;
  std::stringstream ss(path);
  for (std::string p; std::getline(ss, p, '.');) {
    if (p.empty()) throw ScenarioError(file + ": --set " + path + ": empty key component");
    parts.push_back(p);
  }
  // yaml-cpp's operator[] returns handles that alias the tree; walk with explicit copies.
  std::vector<YAML::Node> chain{root};
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
    YAML::Node cur = chain.back();
    if (!cur[parts[i]] || cur[parts[i]].IsNull()) cur[parts[i]] = YAML::Node(YAML::NodeType::Map);
    if (!cur[parts[i]].IsMap())
      throw ScenarioError(file + ": --set " + path + ": '" + parts[i] + "' is not a map");
    chain.push_back(cur[parts[i]]);
  }
  chain.back()[parts.back()] = value;
}

core::Formation buildFormation(Section s, int* count_out, const std::string& scenario_dir,
                               YAML::Node* resolved, Section& uavs) {
  const std::string type = s.str("type", "square", {"square", "tetrahedron", "ring", "grid", "file"});
  core::Formation f;
  try {
    if (type == "square" || type == "tetrahedron") {
      const double edge = s.num("edge_m", 2.0, 0.5, 50.0);
      f = type == "square" ? core::Formation::square(edge) : core::Formation::tetrahedron(edge);
      if (*count_out != 0 && *count_out != f.num_agents)
        uavs.fail(uavs.key("count"), "formation '" + type + "' has exactly " +
                                         std::to_string(f.num_agents) + " UAVs, got " +
                                         std::to_string(*count_out) + " (use ring or grid to scale)");
    } else if (type == "ring" || type == "grid") {
      const double spacing = s.num("spacing_m", 2.0, 0.5, 50.0);
      if (*count_out == 0) uavs.fail(uavs.key("count"), "required for formation '" + type + "'");
      f = type == "ring" ? core::Formation::ring(*count_out, spacing)
                         : core::Formation::grid(*count_out, spacing);
    } else {
      std::string path = s.str("file", "");
      if (path.empty()) s.fail(s.key("file"), "required for formation type 'file'");
      if (path[0] != '/') path = scenario_dir + "/" + path;
      f = loadFormationFile(path);
      // Formation files carry their own altitude; the scenario's start offset adds to it.
    }
  } catch (const ScenarioError&) {
    throw;  // already names the file and the key
  } catch (const ConfigError& e) {
    s.fail(s.key("file"), e.what());
  } catch (const core::ParamError& e) {
    s.fail(s.path(), e.what());
  }
  *count_out = f.num_agents;
  *resolved = s.done();
  return f;
}

std::vector<core::Obstacle> buildObstacles(YAML::Node list, const std::string& file,
                                           YAML::Node* resolved) {
  std::vector<core::Obstacle> obs;
  YAML::Node out(YAML::NodeType::Sequence);
  if (!list || list.IsNull()) {
    *resolved = out;
    return obs;
  }
  if (!list.IsSequence()) throw ScenarioError(file + ": obstacles: expected a list");
  for (std::size_t i = 0; i < list.size(); ++i) {
    Section s(list[i], "obstacles[" + std::to_string(i) + "]", &file);
    const std::string type =
        s.str("type", "", {"wall_with_gap", "box", "sphere", "cylinder", "plane"});
    try {
      if (type == "wall_with_gap") {
        const double north = s.req("north_m", -1e3, 1e3);
        const double thick = s.num("thickness_m", 0.2, 0.01, 10.0);
        const double ce = s.num("center_east_m", 0.0, -1e3, 1e3);
        const double hl = s.num("half_length_m", 8.0, 0.1, 1e3);
        const double h = s.num("height_m", 4.0, 0.1, 100.0);
        const double gc = s.num("gap_center_east_m", 0.0, -1e3, 1e3);
        const double gw = s.req("gap_width_m", 0.0, 2e3);
        for (auto& o : core::makeWallWithGap(north, thick, ce, hl, h, gc, gw)) obs.push_back(o);
      } else if (type == "box") {
        const Vec3 c = s.vec3("center_ned_m", Vec3::Zero(), -1e4, 1e4);
        const Vec3 he = s.vec3("half_extents_m", Vec3::Constant(0.5), 1e-3, 1e3);
        const double yaw = s.num("yaw_deg", 0.0, -360.0, 360.0);
        obs.push_back(core::Obstacle::box(c, he, yaw * kDeg));
      } else if (type == "sphere") {
        const Vec3 c = s.vec3("center_ned_m", Vec3::Zero(), -1e4, 1e4);
        obs.push_back(core::Obstacle::sphere(c, s.req("radius_m", 1e-3, 1e3)));
      } else if (type == "cylinder") {
        const Vec3 c = s.vec3("center_ned_m", Vec3::Zero(), -1e4, 1e4);  // z ignored
        const double r = s.req("radius_m", 1e-3, 1e3);
        const double zmin = s.num("z_min_ned_m", -4.0, -1e3, 1e3);
        const double zmax = s.num("z_max_ned_m", 0.0, -1e3, 1e3);
        obs.push_back(core::Obstacle::cylinder(core::Vec2(c.x(), c.y()), r, zmin, zmax));
      } else {
        const Vec3 p = s.vec3("point_ned_m", Vec3::Zero(), -1e4, 1e4);
        const Vec3 n = s.vec3("normal_ned", Vec3(0, 0, -1), -1.0, 1.0);
        obs.push_back(core::Obstacle::plane(p, n));
      }
    } catch (const core::ParamError& e) {
      s.fail(s.path(), e.what());
    }
    out.push_back(s.done());
  }
  *resolved = out;
  return obs;
}

YAML::Node loadYamlFile(const std::string& file) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(file);
  } catch (const YAML::BadFile&) {
    throw ScenarioError(file + ": cannot open file");
  } catch (const YAML::Exception& e) {
    throw ScenarioError(file + ": YAML syntax error: " + e.what());
  }
  if (!root.IsMap()) throw ScenarioError(file + ": expected a map at the top level");
  const std::string shape = yamlShapeError(root);
  if (!shape.empty()) throw ScenarioError(file + ": " + shape);
  return root;
}

std::string directoryOf(const std::string& file) {
  return file.find('/') == std::string::npos ? "." : file.substr(0, file.rfind('/'));
}

/// name, description, duration_s, seed.
void readHeader(Section& top, SystemConfig& sc) {
  sc.file = top.file();
  sc.name = top.str("name", "");
  if (sc.name.empty()) top.fail("name", "missing required key");
  sc.description = top.str("description", "");
  sc.duration_s = top.num("duration_s", sc.duration_s, 1e-3, 1e5);
  sc.seed = static_cast<std::uint64_t>(top.integer("seed", static_cast<int>(sc.seed), 0, 2000000000));
}

/// rates.* (integers: the runner schedules them on one base tick).
void readRates(Section& top, SystemConfig& sc) {
  {  // ---- rates
    Section s = top.sub("rates");
    sc.rates.physics_hz = s.integer("physics_hz", sc.rates.physics_hz, 1000, 10000);
    sc.rates.master_hz = s.integer("master_hz", sc.rates.master_hz, 100, 10000);
    sc.rates.attitude_hz = s.integer("attitude_hz", sc.rates.attitude_hz, 100, 2000);
    sc.rates.vp_hz = s.integer("vp_hz", sc.rates.vp_hz, 10, 1000);
    sc.rates.position_hz = s.integer("position_hz", sc.rates.position_hz, 10, 1000);
    top.put("rates", s.done());
  }
}

/// uavs.*: the formation (graph G, nominal shape) placed at start_ned_m, turned by yaw_deg.
void readUavs(Section& top, const std::string& dir, SystemConfig& sc) {
  Vec3 start_ned_m;
  double yaw_rad = 0.0;
  {
    Section u = top.sub("uavs");
    int count = u.integer("count", 0, 0, 4096);
    YAML::Node fres;
    sc.formation = buildFormation(u.sub("formation"), &count, dir, &fres, u);
    u.put("formation", fres);
    u.put("count", YAML::Node(count));
    start_ned_m = u.vec3("start_ned_m", Vec3(0, 0, -1.5), -1e4, 1e4);
    yaw_rad = u.num("yaw_deg", 0.0, -360.0, 360.0) * kDeg;
    top.put("uavs", u.done());
  }
  const int N = sc.formation.num_agents;
  {  // nominal shape turned by yaw about its centroid, then placed at start_ned_m
    Vec3 c = Vec3::Zero();
    for (const auto& p : sc.formation.nominal_positions_ned_m) c += p / N;
    const core::Mat3 Rz = core::rotZ(yaw_rad);
    for (auto& p : sc.formation.nominal_positions_ned_m) p = start_ned_m + Rz * (p - c);
  }
}

/// vehicle.*: the MK-Quadro as the controllers model it (Section III-A).
void readVehicle(Section& top, SystemConfig& sc) {
  core::QuadrotorParams& quad = sc.vehicle;
  {  // ---- vehicle (MK-Quadro, Section III-A), as the controllers model it
    Section s = top.sub("vehicle");
    quad.mass_kg = s.num("mass_kg", quad.mass_kg, 0.1, 20.0);
    quad.inertia_diag_kgm2 = s.vec3("inertia_diag_kgm2", quad.inertia_diag_kgm2, 1e-5, 10.0);
    quad.arm_length_m = s.num("arm_length_m", quad.arm_length_m, 0.05, 2.0);
    quad.rotor_force_max_N = s.num("rotor_force_max_N", quad.rotor_force_max_N, 0.5, 100.0);
    quad.motor_time_constant_s = s.num("motor_time_constant_s", quad.motor_time_constant_s, 1e-3, 1.0);
    top.put("vehicle", s.done());
  }
  sc.position.quad = quad;
  sc.attitude.quad = quad;
}

/// position_control.*, attitude_control.*, filter.*: eqs. (7)-(9), Section III-B.
void readUavControl(Section& top, SystemConfig& sc) {
  {  // ---- UAV control layer
    Section s = top.sub("position_control");
    sc.position.kp_p = s.scalarOrVec3("kp", sc.position.kp_p, 0.0, 1e3);  // defaults: the core's
    sc.position.kd_p = s.scalarOrVec3("kd", sc.position.kd_p, 0.0, 1e3);
    sc.position.max_tilt_rad = s.num("max_tilt_deg", sc.position.max_tilt_rad / kDeg, 1.0, 60.0) * kDeg;
    top.put("position_control", s.done());
  }
  {
    Section s = top.sub("attitude_control");
    sc.attitude.kp_A = s.vec3("kp", sc.attitude.kp_A, 0.0, 1e4);
    sc.attitude.kd_A = s.vec3("kd", sc.attitude.kd_A, 0.0, 1e3);
    sc.attitude.max_tilt_rate_rps = s.num("max_tilt_rate_dps", sc.attitude.max_tilt_rate_rps / kDeg, 1.0, 5000.0) * kDeg;
    top.put("attitude_control", s.done());
  }
  {
    Section s = top.sub("filter");
    sc.filter.gain_k_per_s = s.num("gain_k_per_s", sc.filter.gain_k_per_s, 0.0, 100.0);
    sc.filter_aided = s.flag("aided", sc.filter_aided);
    sc.mocap_tracker_theta = s.num("mocap_tracker_theta", core::MocapTrackerParams{}.theta, 0.05, 0.99);
    top.put("filter", s.done());
  }
  sc.filter.dt_s = 1.0 / sc.rates.attitude_hz;
}

/// sensors.*: the IMU and the mocap as the software assumes them (their noise is the plant's).
void readSensors(Section& top, SystemConfig& sc) {
  {  // ---- sensors, as the software assumes them (their noise is the plant's)
    Section s = top.sub("sensors");
    Section im = s.sub("imu");
    wire::ImuLimits& il = sc.imu_limits;
    im.numInUnit("accel_resolution_g", &il.accel_resolution_mps2, core::kGravity_mps2, 1e-6, 0.1);
    im.numInUnit("accel_range_g", &il.accel_range_mps2, core::kGravity_mps2, 0.5, 100.0);
    im.numInUnit("gyro_resolution_dps", &il.gyro_resolution_rps, kDeg, 1e-4, 10.0);
    im.numInUnit("gyro_range_dps", &il.gyro_range_rps, kDeg, 10.0, 5000.0);
    s.put("imu", im.done());
    Section mc = s.sub("mocap");
    sc.mocap.rate_hz = mc.num("rate_hz", sc.rates.position_hz, 1.0, 1000.0);
    mc.numInUnit("latency_ms", &sc.mocap.latency_s, 1e-3, 0.0, 1000.0);
    s.put("mocap", mc.done());
    top.put("sensors", s.done());
  }
}

/// safe_module.*: core::SafeModuleParams, defaults stack::SafeLayerParams; its hover
/// controller and nominal rate are the position loop's.
void readSafeModule(Section& top, SystemConfig& sc) {
  {  // ---- Safe Module thresholds (core::SafeModuleParams; defaults stack::SafeLayerParams)
    Section s = top.sub("safe_module");
    stack::SafeLayerParams& sl = sc.safe;
    core::SafeModuleParams& m = sl.module;
    sl.rate_hz = s.num("rate_hz", sl.rate_hz, 50.0, 2000.0);
    m.setpoint_timeout_s = s.num("setpoint_timeout_ms", m.setpoint_timeout_s * 1e3, 1.0, 10000.0) * 1e-3;
    m.min_rate_fraction = s.num("min_rate_fraction", m.min_rate_fraction, 0.01, 1.0);
    m.rate_window_s = s.num("rate_window_s", m.rate_window_s, 0.01, 10.0);
    m.max_jitter_s = s.num("max_jitter_ms", m.max_jitter_s * 1e3, 0.1, 10000.0) * 1e-3;
    m.mocap_timeout_s = s.num("mocap_timeout_ms", m.mocap_timeout_s * 1e3, 1.0, 10000.0) * 1e-3;
    m.mocap_frozen_s = s.num("mocap_frozen_ms", m.mocap_frozen_s * 1e3, 1.0, 10000.0) * 1e-3;
    m.imu_timeout_s = s.num("imu_timeout_ms", m.imu_timeout_s * 1e3, 1.0, 10000.0) * 1e-3;
    m.mocap_max_jump_m = s.num("mocap_max_jump_m", m.mocap_max_jump_m, 0.001, 100.0);
    m.max_attitude_error_rad = s.num("max_attitude_error_deg", m.max_attitude_error_rad / kDeg, 0.1, 180.0) * kDeg;
    m.attitude_error_tau_s = s.num("attitude_error_tau_ms", m.attitude_error_tau_s * 1e3, 1.0, 10000.0) * 1e-3;
    m.clock_jump_tolerance_s = s.num("clock_jump_tolerance_ms", m.clock_jump_tolerance_s * 1e3, 0.1, 10000.0) * 1e-3;
    m.hover_s = s.num("hover_s", m.hover_s, 0.0, 600.0);
    m.landing_speed_mps = s.num("landing_speed_mps", m.landing_speed_mps, 0.01, 5.0);
    top.put("safe_module", s.done());
    m.setpoint_nominal_rate_hz = sc.rates.position_hz;
    m.hover_controller = sc.position;
    sl.tracker.theta = sc.mocap_tracker_theta;
    sl.output_divider = std::max(1, static_cast<int>(std::lround(sl.rate_hz / sc.rates.position_hz)));
  }
}

/// attitude_fallback.*: core::AttitudeFallbackParams (the Safe Module's blind descent shares
/// its thrust and bound).
void readAttitudeFallback(Section& top, SystemConfig& sc) {
  {  // ---- the attitude loop's fallback (core::AttitudeFallbackParams)
    Section s = top.sub("attitude_fallback");
    core::AttitudeFallbackParams& f = sc.attitude_fallback;
    f.setpoint_timeout_s = s.num("setpoint_timeout_ms", f.setpoint_timeout_s * 1e3, 1.0, 10000.0) * 1e-3;
    f.imu_timeout_s = s.num("imu_timeout_ms", f.imu_timeout_s * 1e3, 1.0, 1000.0) * 1e-3;
    f.start_armed = s.flag("start_armed", f.start_armed);
    f.blind.thrust_fraction = s.num("blind_thrust_fraction", f.blind.thrust_fraction, 0.5, 0.99);
    f.blind.max_s = s.num("blind_max_s", f.blind.max_s, 0.01, 60.0);
    top.put("attitude_fallback", s.done());
    // The Safe Module's own blind descent uses the same thrust and bound.
    sc.safe.module.blind_descent_thrust_fraction = f.blind.thrust_fraction;
    sc.safe.module.blind_descent_max_s = f.blind.max_s;
  }
}

/// rotor_fault.*: core::RotorFaultParams (the attitude loop's lost-rotor detector).
void readRotorFault(Section& top, SystemConfig& sc) {
  Section s = top.sub("rotor_fault");
  core::RotorFaultParams& r = sc.rotor_fault;
  r.enabled = s.flag("enabled", r.enabled);
  r.torque_threshold_Nm = s.num("torque_threshold_Nm", r.torque_threshold_Nm, 0.01, 10.0);
  r.persistence_s = s.num("persistence_ms", r.persistence_s * 1e3, 0.0, 1000.0) * 1e-3;
  r.filter_tau_s = s.num("filter_tau_ms", r.filter_tau_s * 1e3, 1.0, 1000.0) * 1e-3;
  top.put("rotor_fault", s.done());
}

/// vp.*: eqs. (10)-(12).
void readVp(Section& top, SystemConfig& sc) {
  {  // ---- VP layer, eqs. (10)-(12)
    Section s = top.sub("vp");
    core::VpParams& v = sc.vp;
    v.dt_s = 1.0 / sc.rates.vp_hz;
    v.inter_vp.collision_distance_m = s.num("collision_distance_m", v.inter_vp.collision_distance_m, 0.05, 100.0);
    v.inter_vp.separation_distance_m = s.num("separation_distance_m", v.inter_vp.separation_distance_m, 0.1, 1e3);
    v.inter_vp.stiffness_ps = s.num("stiffness_per_s", v.inter_vp.stiffness_ps, 0.0, 100.0);
    v.inter_vp.max_gradient_mps = s.num("max_inter_vp_action_mps", v.inter_vp.max_gradient_mps, 0.01, 100.0);
    v.obstacle.influence_distance_m = s.num("obstacle_influence_m", v.obstacle.influence_distance_m, 0.01, 100.0);
    v.obstacle.collision_margin_m = s.num("obstacle_margin_m", v.obstacle.collision_margin_m, 0.0, 10.0);
    v.obstacle.gain_m4ps = s.num("obstacle_gain", v.obstacle.gain_m4ps, 0.0, 100.0);
    v.obstacle.max_gradient_mps = s.num("max_obstacle_action_mps", v.obstacle.max_gradient_mps, 0.01, 100.0);
    v.max_speed_mps = s.num("max_speed_mps", v.max_speed_mps, 0.01, 100.0);
    v.accel_filter_tau_s = s.num("accel_filter_tau_s", v.accel_filter_tau_s, 0.0, 1.0);
    v.obstacle_braking_mps2 = s.num("obstacle_braking_mps2", v.obstacle_braking_mps2, 0.0, 100.0);
    // The proximity term (10') between every pair within range: defaults and accepted ranges
    // are core::ProximityParams' (checked again, with the cross-key rule, by its validate()).
    core::ProximityParams& px = v.proximity;
    using PP = core::ProximityParams;
    px.enabled = s.flag("proximity", px.enabled);
    px.range_m = s.num("proximity_range_m", px.range_m, 1e-3, PP::kMaxRange_m);
    px.distance_m = s.num("proximity_distance_m", px.distance_m, 0.0, PP::kMaxRange_m);
    px.gain_m4ps = s.num("proximity_gain", px.gain_m4ps, 1e-6, PP::kMaxGain_m4ps);
    px.max_gradient_mps = s.num("max_proximity_action_mps", px.max_gradient_mps, 1e-3, PP::kMaxGradient_mps);
    if (!(px.distance_m < px.range_m)) s.fail(s.key("proximity_distance_m"), "must be < vp.proximity_range_m");
    // The leash of u^t (core::TrackingLeashParams).
    core::TrackingLeashParams& l = sc.leash;
    l.enabled = s.flag("leash", l.enabled);
    l.free_m = s.num("leash_free_m", l.free_m, 1e-3, 10.0);
    l.stop_m = s.num("leash_stop_m", l.stop_m, 1e-3, 10.0);
    if (!(l.free_m < l.stop_m)) s.fail(s.key("leash_free_m"), "must be < vp.leash_stop_m");
    top.put("vp", s.done());
  }
}

/// teleop.*, pspm.*, sets.*, feedback.*: eqs. (14)-(16).
void readTeleoperation(Section& top, SystemConfig& sc) {
  const int N = sc.formation.num_agents;
  {  // ---- teleoperation layer, eqs. (14)-(16)
    Section s = top.sub("teleop");
    sc.teleop.lambda = s.num("lambda", sc.teleop.lambda, 1e-3, 1e4);
    sc.teleop.filter.time_constant_s = s.num("filter_time_constant_s", sc.teleop.filter.time_constant_s, 1e-4, 100.0);
    sc.teleop.filter.dt_s = 1.0 / sc.rates.vp_hz;
    top.put("teleop", s.done());
  }
  {
    Section s = top.sub("pspm");
    sc.pspm.B_Nspm = s.scalarOrVec3("B", sc.pspm.B_Nspm, 0.0, 1e4);
    sc.pspm.K_Npm = s.scalarOrVec3("K", sc.pspm.K_Npm, 0.0, 1e5);
    sc.pspm.Kf_Npm = s.scalarOrVec3("K_f", sc.pspm.Kf_Npm, 0.0, 1e5);
    sc.pspm.E0_J = s.num("E0", sc.pspm.E0_J, 0.0, 1e4);
    sc.pspm.E_max_J = s.num("E_max", sc.pspm.E_max_J, 0.0, 1e4);
    if (sc.pspm.E0_J > sc.pspm.E_max_J) s.fail(s.key("E0"), "must not exceed pspm.E_max");
    sc.pspm.zoh_compensation = s.flag("zoh_compensation", sc.pspm.zoh_compensation);
    top.put("pspm", s.done());
  }
  {
    Section s = top.sub("sets");
    sc.control_set = s.idList("control", N, /*allow_empty=*/true);
    sc.sensing_set = s.idList("sensing", N, /*allow_empty=*/false);
    top.put("sets", s.done());
  }
  {
    Section s = top.sub("feedback");
    sc.feedback.num_agents = N;
    sc.feedback.lambda = sc.teleop.lambda;
    sc.feedback.mode = core::parseFeedbackMode(
        s.str("mode", "velocity_and_obstacle", {"velocity_and_obstacle", "velocity", "obstacle", "leader"}));
    sc.feedback.leader_id = core::UavId(s.integer("leader", sc.feedback.leader_id.value(), 1, N));
    sc.feedback.obstacle_gain = s.num("obstacle_gain", sc.feedback.obstacle_gain, 0.0, 1e3);
    top.put("feedback", s.done());
  }
}

/// One emulated link's section (network.* and team_network.*: wire::NetworkLinkParams).
wire::NetworkLinkParams readLink(Section& top, const std::string& name, wire::NetworkLinkParams n) {
  Section s = top.sub(name);
  s.numInUnit("delay_ms", &n.delay_s, 1e-3, 0.0, 10000.0);
  s.numInUnit("jitter_ms", &n.jitter_s, 1e-3, 0.0, 10000.0);
  n.loss = s.num("loss", n.loss, 0.0, 0.99);
  n.reorder = s.num("reorder", n.reorder, 0.0, 1.0);
  n.duplicate = s.num("duplicate", n.duplicate, 0.0, 1.0);
  s.numInUnit("reorder_extra_ms", &n.reorder_extra_s, 1e-3, 1e-3, 10000.0);
  s.numInUnit("dup_lag_ms", &n.dup_lag_s, 1e-3, 1e-3, 10000.0);
  n.burst_len = s.num("burst_len", n.burst_len, 1.0, 1e4);
  n.outage_at_s = s.num("outage_at_s", n.outage_at_s, 0.0, 1e6);
  n.outage_s = s.num("outage_s", n.outage_s, 0.0, 1e6);
  top.put(name, s.done());
  return n;
}

/// network.*: the emulated master <-> UAV link; team_network.*: the emulated link between the
/// vehicles (the team exchange of the ROS flight's link emulator).
void readNetwork(Section& top, SystemConfig& sc) {
  sc.network = readLink(top, "network", sc.network);
  sc.team_network = readLink(top, "team_network", sc.team_network);
}

/// device.*: the Omega.3 as its data sheet gives it (eq. (3)).
void readDevice(Section& top, SystemConfig& sc) {
  {  // ---- haptic device, eq. (3) (Omega.3), as its data sheet gives it
    Section s = top.sub("device");
    sc.device.half_edge_m = s.num("half_edge_m", sc.device.half_edge_m, 0.01, 1.0);
    sc.device.force_limit_N = s.num("force_limit_N", sc.device.force_limit_N, 0.1, 1e3);
    core::OperatorPresenceParams& pr = sc.presence;  // the deadman (core::OperatorPresenceParams)
    pr.sensor = s.flag("presence_sensor", pr.sensor);
    pr.release_s = s.num("release_s", pr.release_s, 0.0, 10.0);
    pr.release_damping_Nspm = s.num("release_damping_Nspm", pr.release_damping_Nspm, 0.0, 1e3);
    top.put("device", s.done());
  }
}

/// obstacles: the obstacle map of the potentials (12).
void readObstacles(Section& top, SystemConfig& sc) {
  {
    YAML::Node ores;
    sc.obstacles = buildObstacles(top.raw("obstacles"), top.file(), &ores);
    top.put("obstacles", ores);
  }
}

}  // namespace

stack::AttitudeLayerParams attitudeLayerParams(const SystemConfig& sys) {
  stack::AttitudeLayerParams p;
  p.filter = sys.filter;
  p.filter_aided = sys.filter_aided;
  p.control = sys.attitude;
  p.fallback = sys.attitude_fallback;
  p.rotor_fault = sys.rotor_fault;
  p.heartbeat_divider = std::max(1, sys.rates.attitude_hz / kHeartbeatHz);
  return p;
}

stack::PositionLayerParams positionLayerParams(const SystemConfig& sys) {
  stack::PositionLayerParams p;
  p.control = sys.position;
  p.tracker.theta = sys.mocap_tracker_theta;
  p.tracker.latency_s = sys.mocap.latency_s;  // the tracker's latency is known: predict over it
  return p;
}

stack::SafeLayerParams safeLayerParams(const SystemConfig& sys) { return sys.safe; }

stack::VpLayerParams vpLayerParams(const SystemConfig& sys) {
  stack::VpLayerParams p;
  p.vp = sys.vp;
  p.teleop = sys.teleop;
  p.leash = sys.leash;
  return p;
}

const std::vector<std::string>& simulatorSections() {
  static const std::vector<std::string> sections{"plant", "operator", "report", "faults"};
  return sections;
}

YAML::Node loadConfigTree(const std::string& file, const std::vector<std::string>& extra_files,
                          const std::vector<std::string>& overrides) {
  YAML::Node root = loadYamlFile(file);
  for (const auto& extra : extra_files) {
    const YAML::Node part = loadYamlFile(extra);
    for (const auto& kv : part) {
      const std::string k = kv.first.as<std::string>();
      if (root[k]) throw ScenarioError(extra + ": " + k + ": already given by " + file + " (a section belongs to one file)");
      root[k] = kv.second;
    }
  }
  for (const auto& o : overrides) applyOverride(root, o, file);
  return root;
}

void readSystemSections(Section& top, SystemConfig* out) {
  SystemConfig& sc = *out;
  const std::string dir = directoryOf(top.file());
  readHeader(top, sc);
  readRates(top, sc);
  readUavs(top, dir, sc);
  readVehicle(top, sc);
  readUavControl(top, sc);  // after the vehicle (the controllers' model) and the rates
  readSensors(top, sc);
  readSafeModule(top, sc);  // after the position control (its hover controller)
  readAttitudeFallback(top, sc);
  readRotorFault(top, sc);
  readVp(top, sc);
  readTeleoperation(top, sc);  // after the formation (N for the sets)
  readNetwork(top, sc);
  readDevice(top, sc);
  readObstacles(top, sc);
}

void validateSystem(const SystemConfig& sc) {
  try {
    sc.vehicle.validate();
    sc.position.validate();
    sc.attitude.validate();
    sc.filter.validate();
    sc.imu_limits.validate();
    sc.vp.validate();
    sc.leash.validate();
    sc.presence.validate();
    stack::checkFormation(sc.vp, sc.formation);  // edges inside (11)'s barriers, (10') idle in the shape
    sc.teleop.validate();
    sc.pspm.validate();
    sc.feedback.validate();
    sc.network.validate();
    sc.team_network.validate();
    sc.safe.validate();
    sc.attitude_fallback.validate();
    sc.rotor_fault.validate();
  } catch (const core::ParamError& e) {
    throw ScenarioError(sc.file + ": " + e.what());
  }
}

SystemConfig loadSystemConfig(const std::string& file, const std::vector<std::string>& overrides) {
  YAML::Node root = loadConfigTree(file, {}, overrides);
  SystemConfig sc;
  Section top(root, "", &file);
  readSystemSections(top, &sc);
  for (const auto& k : simulatorSections()) top.skip(k);
  YAML::Node resolved = top.done();
  validateSystem(sc);
  sc.resolved_yaml = emitYaml(resolved);
  return sc;
}

std::string emitYaml(const YAML::Node& resolved) {
  YAML::Emitter em;
  em << resolved;
  return em.c_str();
}

}  // namespace config
}  // namespace swarm_teleop
