// Strict scenario loading (scenario.hpp). The file is read through a `Section` that consumes
// keys one by one, validating type and range at the point of reading and writing the resolved
// value (given or default) into an output YAML tree in schema order; at the end of a section
// any key that was not consumed is an unknown key. So the schema is written exactly once, here,
// and docs/scenarios.md documents the same keys.
#include "swarm_teleop/sim/scenario.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cstdlib>
#include <cmath>
#include <set>
#include <sstream>

#include "swarm_teleop/config/formation_yaml.hpp"
#include "swarm_teleop/config/yaml_node.hpp"
#include "swarm_teleop/core/agent_sets.hpp"
#include "swarm_teleop/core/rotation.hpp"

namespace swarm_teleop {
namespace sim {

namespace {

using core::Vec3;

constexpr double kDeg = core::kPi / 180.0;

std::string fmt(double v) {  // shortest form that round-trips to 12 significant digits
  std::ostringstream os;
  os.precision(12);
  os << v;
  return os.str();
}

void appendJsonString(std::string* out, const std::string& s) {
  *out += '"';
  for (char c : s) {
    if (c == '"' || c == '\\') { *out += '\\'; *out += c; }
    else if (c == '\n') *out += "\\n";
    else if (static_cast<unsigned char>(c) < 0x20) *out += ' ';
    else *out += c;
  }
  *out += '"';
}

bool looksNumeric(const std::string& s) {
  if (s.empty()) return false;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size() && std::isfinite(v) && s.find_first_of("xXnN") == std::string::npos;
}

void toJson(const YAML::Node& n, std::string* out) {
  if (!n || n.IsNull()) {
    *out += "null";
  } else if (n.IsScalar()) {
    const std::string& v = n.Scalar();
    if (looksNumeric(v) || v == "true" || v == "false") *out += v;
    else appendJsonString(out, v);
  } else if (n.IsSequence()) {
    *out += '[';
    for (std::size_t i = 0; i < n.size(); ++i) {
      if (i) *out += ", ";
      toJson(n[i], out);
    }
    *out += ']';
  } else {
    *out += '{';
    bool first = true;
    for (const auto& kv : n) {
      if (!first) *out += ", ";
      first = false;
      appendJsonString(out, kv.first.as<std::string>());
      *out += ": ";
      toJson(kv.second, out);
    }
    *out += '}';
  }
}

/// One map of the scenario: reads keys with validation, records the resolved values.
class Section {
 public:
  Section(YAML::Node in, std::string path, const std::string* file)
      : in_(std::move(in)), path_(std::move(path)), file_(file), out_(YAML::NodeType::Map) {
    if (in_ && !in_.IsNull() && !in_.IsMap()) fail(path_, "expected a map");
  }

  [[noreturn]] void fail(const std::string& key, const std::string& msg) const {
    throw ScenarioError(*file_ + ": " + (key.empty() ? std::string("<root>") : key) + ": " + msg);
  }
  std::string key(const std::string& k) const { return path_.empty() ? k : path_ + "." + k; }
  bool has(const std::string& k) const { return in_ && in_.IsMap() && in_[k]; }
  YAML::Node raw(const std::string& k) {
    used_.insert(k);
    return has(k) ? in_[k] : YAML::Node();
  }

  double num(const std::string& k, double def, double lo, double hi) {
    double v = def;
    if (has(k)) {
      v = scalar(raw(k), key(k));
    } else {
      used_.insert(k);
      if (std::isnan(def)) {  // optional value, absent: stays "not set"
        out_[k] = YAML::Node(YAML::NodeType::Null);
        return def;
      }
    }
    range(key(k), v, lo, hi);
    out_[k] = fmt(v);
    return v;
  }
  /// A required number.
  double req(const std::string& k, double lo, double hi) {
    if (!has(k)) fail(key(k), "missing required key");
    return num(k, 0.0, lo, hi);
  }
  int integer(const std::string& k, int def, int lo, int hi) {
    int v = def;
    if (has(k)) {
      const double d = scalar(raw(k), key(k));
      if (d != std::floor(d) || std::abs(d) > 2e9) fail(key(k), "expected an integer, got " + fmt(d));
      v = static_cast<int>(d);
    } else {
      used_.insert(k);
    }
    if (v < lo || v > hi)
      fail(key(k), std::to_string(v) + " is out of range [" + std::to_string(lo) + ", " +
                       std::to_string(hi) + "]");
    out_[k] = v;
    return v;
  }
  bool flag(const std::string& k, bool def) {
    bool v = def;
    if (has(k)) {
      YAML::Node n = raw(k);
      try {
        if (!n.IsScalar()) throw YAML::Exception(YAML::Mark(), "");
        v = n.as<bool>();
      } catch (const YAML::Exception&) {
        fail(key(k), "expected true or false");
      }
    } else {
      used_.insert(k);
    }
    out_[k] = v;
    return v;
  }
  std::string str(const std::string& k, const std::string& def,
                  std::initializer_list<const char*> allowed = {}) {
    std::string v = def;
    if (has(k)) {
      YAML::Node n = raw(k);
      if (!n.IsScalar()) fail(key(k), "expected a string");
      v = n.Scalar();
    } else {
      used_.insert(k);
    }
    if (allowed.size() > 0 &&
        std::none_of(allowed.begin(), allowed.end(), [&](const char* a) { return v == a; })) {
      std::string list;
      for (const char* a : allowed) list += std::string(list.empty() ? "" : ", ") + a;
      fail(key(k), "'" + v + "' is not one of: " + list);
    }
    out_[k] = v;
    return v;
  }
  /// [x, y, z] with every component in [lo, hi].
  Vec3 vec3(const std::string& k, const Vec3& def, double lo, double hi) {
    Vec3 v = def;
    if (has(k)) v = vector3(raw(k), key(k), /*allow_scalar=*/false);
    else used_.insert(k);
    for (int i = 0; i < 3; ++i) range(key(k) + "[" + std::to_string(i) + "]", v(i), lo, hi);
    writeVec3(k, v);
    return v;
  }
  /// A scalar (same on all three axes) or [a, b, c].
  Vec3 scalarOrVec3(const std::string& k, const Vec3& def, double lo, double hi) {
    Vec3 v = def;
    if (has(k)) v = vector3(raw(k), key(k), /*allow_scalar=*/true);
    else used_.insert(k);
    for (int i = 0; i < 3; ++i) range(key(k) + "[" + std::to_string(i) + "]", v(i), lo, hi);
    writeVec3(k, v);
    return v;
  }
  /// "all" or a list of 1-based ids.
  std::vector<int> idList(const std::string& k, int n, bool allow_empty) {
    std::vector<int> ids;
    YAML::Node node = raw(k);
    if (!node || node.IsNull() || (node.IsScalar() && node.Scalar() == "all")) {
      for (int i = 1; i <= n; ++i) ids.push_back(i);
    } else if (node.IsSequence()) {
      for (std::size_t i = 0; i < node.size(); ++i) {
        const double d = scalar(node[i], key(k) + "[" + std::to_string(i) + "]");
        if (d != std::floor(d)) fail(key(k), "ids must be integers");
        ids.push_back(static_cast<int>(d));
      }
    } else {
      fail(key(k), "expected 'all' or a list of 1-based UAV ids");
    }
    try {
      core::AgentSets::validateIds(key(k), ids, n, allow_empty);
    } catch (const core::ParamError& e) {
      fail(key(k), e.what());
    }
    YAML::Node o(YAML::NodeType::Sequence);
    o.SetStyle(YAML::EmitterStyle::Flow);
    for (int id : ids) o.push_back(id);
    out_[k] = o;
    return ids;
  }

  Section sub(const std::string& k) {
    used_.insert(k);
    return Section(has(k) ? in_[k] : YAML::Node(), key(k), file_);
  }
  void put(const std::string& k, const YAML::Node& resolved) { out_[k] = resolved; }
  /// Checks for unknown keys and returns the resolved map.
  YAML::Node done() const {
    if (in_ && in_.IsMap()) {
      for (const auto& kv : in_) {
        const std::string k = kv.first.as<std::string>();
        if (!used_.count(k)) {
          std::string list;
          for (const auto& u : used_) list += (list.empty() ? "" : ", ") + u;
          fail(key(k), "unknown key (known here: " + list + ")");
        }
      }
    }
    return out_;
  }
  const std::string& file() const { return *file_; }
  const std::string& path() const { return path_; }

 private:
  double scalar(const YAML::Node& n, const std::string& full) const {
    if (!n.IsScalar()) fail(full, "expected a number");
    double v = 0.0;
    try {
      v = n.as<double>();
    } catch (const YAML::Exception&) {
      fail(full, "expected a number, got '" + n.Scalar() + "'");
    }
    if (!std::isfinite(v)) fail(full, "expected a finite number, got '" + n.Scalar() + "'");
    return v;
  }
  Vec3 vector3(const YAML::Node& n, const std::string& full, bool allow_scalar) const {
    if (allow_scalar && n.IsScalar()) return Vec3::Constant(scalar(n, full));
    if (!n.IsSequence() || n.size() != 3)
      fail(full, allow_scalar ? "expected a number or a list of 3 numbers" : "expected a list of 3 numbers [x, y, z]");
    return Vec3(scalar(n[0], full + "[0]"), scalar(n[1], full + "[1]"), scalar(n[2], full + "[2]"));
  }
  void range(const std::string& full, double v, double lo, double hi) const {
    if (!(v >= lo && v <= hi)) fail(full, fmt(v) + " is out of range [" + fmt(lo) + ", " + fmt(hi) + "]");
  }
  void writeVec3(const std::string& k, const Vec3& v) {
    YAML::Node o(YAML::NodeType::Sequence);
    o.SetStyle(YAML::EmitterStyle::Flow);
    for (int i = 0; i < 3; ++i) o.push_back(fmt(v(i)));
    out_[k] = o;
  }

  YAML::Node in_;
  std::string path_;
  const std::string* file_;
  YAML::Node out_;
  std::set<std::string> used_;
};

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
      f = config::loadFormationFile(path);
      // Formation files carry their own altitude; the scenario's start offset adds to it.
    }
  } catch (const config::ConfigError& e) {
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
      k.hold = s.flag("hold", false);
      k.released = s.flag("released", false);
      script.push_back(k);
      YAML::Node r = s.done();
      r.SetStyle(YAML::EmitterStyle::Flow);
      out.push_back(r);
    }
  }
  *resolved = out;
  return script;
}

}  // namespace

std::string resolvedParamsJson(const Scenario& scenario) {
  std::string out;
  toJson(YAML::Load(scenario.resolved_yaml), &out);
  return out;
}

Scenario loadScenario(const std::string& file, const std::vector<std::string>& overrides) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(file);
  } catch (const YAML::BadFile&) {
    throw ScenarioError(file + ": cannot open scenario file");
  } catch (const YAML::Exception& e) {
    throw ScenarioError(file + ": YAML syntax error: " + e.what());
  }
  if (!root.IsMap()) throw ScenarioError(file + ": expected a map at the top level");
  for (const auto& o : overrides) applyOverride(root, o, file);
  const std::string dir = file.find('/') == std::string::npos ? "." : file.substr(0, file.rfind('/'));

  Scenario sc;
  sc.file = file;
  Section top(root, "", &file);
  sc.name = top.str("name", "");
  if (sc.name.empty()) top.fail("name", "missing required key");
  sc.description = top.str("description", "");
  sc.duration_s = top.num("duration_s", 30.0, 1e-3, 1e5);
  sc.seed = static_cast<std::uint64_t>(top.integer("seed", 1, 0, 2000000000));

  {  // ---- rates
    Section s = top.sub("rates");
    sc.rates.physics_hz = s.integer("physics_hz", 1000, 1000, 10000);
    sc.rates.master_hz = s.integer("master_hz", 2500, 100, 10000);
    sc.rates.attitude_hz = s.integer("attitude_hz", 500, 100, 2000);
    sc.rates.vp_hz = s.integer("vp_hz", 150, 10, 1000);
    sc.rates.position_hz = s.integer("position_hz", 120, 10, 1000);
    top.put("rates", s.done());
  }

  // ---- UAVs and formation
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

  core::QuadrotorParams quad;
  {  // ---- vehicle (MK-Quadro, Section III-A)
    Section s = top.sub("vehicle");
    quad.mass_kg = s.num("mass_kg", quad.mass_kg, 0.1, 20.0);
    quad.inertia_diag_kgm2 = s.vec3("inertia_diag_kgm2", quad.inertia_diag_kgm2, 1e-5, 10.0);
    quad.arm_length_m = s.num("arm_length_m", quad.arm_length_m, 0.05, 2.0);
    quad.rotor_force_max_N = s.num("rotor_force_max_N", quad.rotor_force_max_N, 0.5, 100.0);
    quad.motor_time_constant_s = s.num("motor_time_constant_s", quad.motor_time_constant_s, 1e-3, 1.0);
    sc.plant.quadrotor.drag_coeff_Nspm = s.num("drag_coeff_Nspm", 0.05, 0.0, 100.0);
    sc.plant.quadrotor.collision_radius_m = s.num("collision_radius_m", 0.25, 0.05, 5.0);
    top.put("vehicle", s.done());
  }
  sc.plant.quadrotor.vehicle = quad;
  sc.position.quad = quad;
  sc.attitude.quad = quad;

  {  // ---- UAV control layer
    Section s = top.sub("position_control");
    sc.position.kp_p = s.scalarOrVec3("kp", Vec3::Constant(8.0), 0.0, 1e3);
    sc.position.kd_p = s.scalarOrVec3("kd", Vec3::Constant(5.5), 0.0, 1e3);
    sc.position.max_tilt_rad = s.num("max_tilt_deg", 30.0, 1.0, 60.0) * kDeg;
    top.put("position_control", s.done());
  }
  {
    Section s = top.sub("attitude_control");
    sc.attitude.kp_A = s.vec3("kp", sc.attitude.kp_A, 0.0, 1e4);
    sc.attitude.kd_A = s.vec3("kd", sc.attitude.kd_A, 0.0, 1e3);
    top.put("attitude_control", s.done());
  }
  {
    Section s = top.sub("filter");
    sc.filter.gain_k_per_s = s.num("gain_k_per_s", 1.0, 0.0, 100.0);
    sc.filter_aided = s.flag("aided", true);
    sc.mocap_tracker_theta = s.num("mocap_tracker_theta", 0.5, 0.05, 0.99);
    top.put("filter", s.done());
  }
  sc.filter.dt_s = 1.0 / sc.rates.attitude_hz;

  {  // ---- sensors
    Section s = top.sub("sensors");
    Section im = s.sub("imu");
    ImuParams& ip = sc.plant.imu;
    ip.rate_hz = sc.rates.attitude_hz;
    ip.accel_noise_std_mps2 = im.num("accel_noise_std_mps2", ip.accel_noise_std_mps2, 0.0, 10.0);
    ip.accel_bias_std_mps2 = im.num("accel_bias_std_mps2", ip.accel_bias_std_mps2, 0.0, 5.0);
    ip.gyro_noise_std_rps = im.num("gyro_noise_std_rps", ip.gyro_noise_std_rps, 0.0, 1.0);
    ip.gyro_bias_std_rps = im.num("gyro_bias_std_rps", ip.gyro_bias_std_rps, 0.0, 1.0);
    ip.gyro_bias_walk_rps_per_sqrt_s = im.num("gyro_bias_walk_rps_per_sqrt_s", ip.gyro_bias_walk_rps_per_sqrt_s, 0.0, 1.0);
    ip.accel_resolution_mps2 = im.num("accel_resolution_g", 0.0039, 1e-6, 0.1) * core::kGravity_mps2;
    ip.accel_range_mps2 = im.num("accel_range_g", 2.0, 0.5, 100.0) * core::kGravity_mps2;
    ip.gyro_resolution_rps = im.num("gyro_resolution_dps", 0.586, 1e-4, 10.0) * kDeg;
    ip.gyro_range_rps = im.num("gyro_range_dps", 300.0, 10.0, 5000.0) * kDeg;
    s.put("imu", im.done());
    Section mc = s.sub("mocap");
    MocapParams& mp = sc.plant.mocap;
    mp.rate_hz = mc.num("rate_hz", sc.rates.position_hz, 1.0, 1000.0);
    mp.latency_s = mc.num("latency_ms", 5.0, 0.0, 1000.0) * 1e-3;
    mp.position_noise_std_m = mc.num("position_noise_std_m", mp.position_noise_std_m, 0.0, 0.1);
    mp.attitude_noise_std_rad = mc.num("attitude_noise_std_deg", 0.1, 0.0, 5.0) * kDeg;
    mp.dropout = mc.num("dropout", 0.0, 0.0, 0.9);
    s.put("mocap", mc.done());
    top.put("sensors", s.done());
  }
  {  // ---- wind
    Section s = top.sub("wind");
    WindParams& w = sc.plant.wind;
    w.mean_force_ned_N = s.vec3("mean_force_ned_N", Vec3::Zero(), -50.0, 50.0);
    w.turbulence_std_N = s.num("turbulence_std_N", 0.0, 0.0, 20.0);
    w.turbulence_tau_s = s.num("turbulence_tau_s", 1.0, 1e-3, 100.0);
    YAML::Node gl = s.raw("gusts");
    YAML::Node gout(YAML::NodeType::Sequence);
    if (gl && !gl.IsNull()) {
      if (!gl.IsSequence()) s.fail(s.key("gusts"), "expected a list");
      for (std::size_t i = 0; i < gl.size(); ++i) {
        Section g(gl[i], "wind.gusts[" + std::to_string(i) + "]", &file);
        DiscreteGust d;
        d.start_s = g.req("start_s", 0.0, 1e5);
        d.duration_s = g.req("duration_s", 1e-3, 100.0);
        d.amplitude_ned_N = g.vec3("amplitude_ned_N", Vec3::Zero(), -50.0, 50.0);
        w.gusts.push_back(d);
        gout.push_back(g.done());
      }
    }
    s.put("gusts", gout);
    top.put("wind", s.done());
  }

  {  // ---- VP layer, eqs. (10)-(12)
    Section s = top.sub("vp");
    core::VpParams& v = sc.vp;
    v.dt_s = 1.0 / sc.rates.vp_hz;
    v.inter_vp.collision_distance_m = s.num("collision_distance_m", 0.7, 0.05, 100.0);
    v.inter_vp.separation_distance_m = s.num("separation_distance_m", 4.0, 0.1, 1e3);
    v.inter_vp.stiffness_ps = s.num("stiffness_per_s", 0.5, 0.0, 100.0);
    v.inter_vp.max_gradient_mps = s.num("max_inter_vp_action_mps", 10.0, 0.01, 100.0);
    v.obstacle.influence_distance_m = s.num("obstacle_influence_m", 1.0, 0.01, 100.0);
    v.obstacle.collision_margin_m = s.num("obstacle_margin_m", 0.35, 0.0, 10.0);
    v.obstacle.gain_m4ps = s.num("obstacle_gain", 0.02, 0.0, 100.0);
    v.obstacle.max_gradient_mps = s.num("max_obstacle_action_mps", 10.0, 0.01, 100.0);
    v.max_speed_mps = s.num("max_speed_mps", 6.0, 0.01, 100.0);
    v.accel_filter_tau_s = s.num("accel_filter_tau_s", 0.01, 0.0, 1.0);
    top.put("vp", s.done());
  }
  {  // ---- teleoperation layer, eqs. (14)-(16)
    Section s = top.sub("teleop");
    sc.teleop.lambda = s.num("lambda", 20.0, 1e-3, 1e4);
    sc.teleop.filter.time_constant_s = s.num("filter_time_constant_s", 0.05, 1e-4, 100.0);
    sc.teleop.filter.dt_s = 1.0 / sc.rates.vp_hz;
    top.put("teleop", s.done());
  }
  {
    Section s = top.sub("pspm");
    sc.pspm.B_Nspm = s.scalarOrVec3("B", Vec3::Constant(3.0), 0.0, 1e4);
    sc.pspm.K_Npm = s.scalarOrVec3("K", Vec3::Constant(100.0), 0.0, 1e5);
    sc.pspm.Kf_Npm = s.scalarOrVec3("K_f", Vec3::Zero(), 0.0, 1e5);
    sc.pspm.E0_J = s.num("E0", 0.5, 0.0, 1e4);
    sc.pspm.E_max_J = s.num("E_max", 1.0, 0.0, 1e4);
    if (sc.pspm.E0_J > sc.pspm.E_max_J) s.fail(s.key("E0"), "must not exceed pspm.E_max");
    sc.pspm.zoh_compensation = s.flag("zoh_compensation", false);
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
    sc.feedback.leader_id = s.integer("leader", 1, 1, N);
    sc.feedback.obstacle_gain = s.num("obstacle_gain", 1.0, 0.0, 1e3);
    top.put("feedback", s.done());
  }
  {
    Section s = top.sub("network");
    sc.network.delay_s = s.num("delay_ms", 20.0, 0.0, 10000.0) * 1e-3;
    sc.network.jitter_s = s.num("jitter_ms", 0.0, 0.0, 10000.0) * 1e-3;
    sc.network.loss = s.num("loss", 0.0, 0.0, 0.99);
    sc.network.reorder = s.num("reorder", 0.0, 0.0, 1.0);
    sc.network.duplicate = s.num("duplicate", 0.0, 0.0, 1.0);
    top.put("network", s.done());
  }
  {  // ---- haptic device, eq. (3) (Omega.3)
    Section s = top.sub("device");
    sc.plant.device.half_edge_m = s.num("half_edge_m", 0.06, 0.01, 1.0);
    sc.plant.device.force_limit_N = s.num("force_limit_N", 10.0, 0.1, 1e3);
    sc.plant.device.viscous_damping_Nspm = s.num("viscous_damping_Nspm", 0.0, 0.0, 100.0);
    top.put("device", s.done());
  }
  sc.plant.device.dt_s = 1.0 / sc.rates.master_hz;
  {  // ---- the simulated operator
    Section s = top.sub("operator");
    HumanHandParams& h = sc.plant.hand;
    h.stiffness_Npm = s.num("stiffness_Npm", 150.0, 0.0, 5000.0);
    h.damping_Nspm = s.num("damping_Nspm", 4.0, 0.0, 200.0);
    h.max_force_N = s.num("max_force_N", 20.0, 0.1, 100.0);
    YAML::Node sres;
    h.script = buildScript(s.raw("script"), file, &sres);
    s.put("script", sres);
    top.put("operator", s.done());
  }
  {
    YAML::Node ores;
    sc.obstacles = buildObstacles(top.raw("obstacles"), file, &ores);
    top.put("obstacles", ores);
  }
  {
    Section s = top.sub("report");
    sc.report.pass_line_north_m = s.num("pass_line_north_m", std::numeric_limits<double>::quiet_NaN(), -1e4, 1e4);
    sc.report.steady_from_s = s.num("steady_from_s", std::numeric_limits<double>::quiet_NaN(), 0.0, 1e5);
    top.put("report", s.done());
  }
  YAML::Node resolved = top.done();

  // ---- the plant
  sc.plant.obstacles = sc.obstacles;
  sc.plant.physics_dt_s = 1.0 / sc.rates.physics_hz;
  sc.plant.seed = sc.seed;
  sc.plant.initial_states.clear();
  for (const auto& p : sc.formation.nominal_positions_ned_m) {
    core::RigidBodyState s0;
    s0.pos_ned_m = p;
    sc.plant.initial_states.push_back(s0);
  }

  // Backstop: the core's own validation (names the core's keys).
  try {
    sc.position.validate();
    sc.attitude.validate();
    sc.filter.validate();
    sc.vp.validate();
    sc.teleop.validate();
    sc.pspm.validate();
    sc.feedback.validate();
    sc.network.validate();
    sc.plant.validate();
  } catch (const core::ParamError& e) {
    throw ScenarioError(file + ": " + e.what());
  }

  YAML::Emitter em;
  em << resolved;
  sc.resolved_yaml = em.c_str();
  return sc;
}

}  // namespace sim
}  // namespace swarm_teleop
