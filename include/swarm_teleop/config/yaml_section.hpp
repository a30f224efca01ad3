// The strict, self-documenting YAML reader of system configurations and scenarios
// (`Section`: read a key with type and range checks, record the resolved value, and report
// every key that was never read as unknown) and the YAML -> JSON writer for summary.json.
// Used by the system configuration loader (system_config.hpp) and the simulator's scenario
// loader, which reads the plant sections into the same resolved tree. Errors are ScenarioError
// ("FILE: dotted.key: reason").
#pragma once

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <initializer_list>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "swarm_teleop/core/agent_sets.hpp"
#include "swarm_teleop/core/common.hpp"
#include "swarm_teleop/config/yaml_node.hpp"

namespace swarm_teleop {
namespace config {

/// A configuration or scenario error; the message is "FILE: dotted.key: reason".
class ScenarioError : public ConfigError {
 public:
  explicit ScenarioError(const std::string& what) : ConfigError(what) {}
};

namespace detail {

using core::Vec3;

inline std::string fmt(double v) {  // shortest form that round-trips to 12 significant digits
  std::ostringstream os;
  os.precision(12);
  os << v;
  return os.str();
}

inline void appendJsonString(std::string* out, const std::string& s) {
  *out += '"';
  for (char c : s) {
    if (c == '"' || c == '\\') { *out += '\\'; *out += c; }
    else if (c == '\n') *out += "\\n";
    else if (static_cast<unsigned char>(c) < 0x20) *out += ' ';
    else *out += c;
  }
  *out += '"';
}

inline bool looksNumeric(const std::string& s) {
  if (s.empty()) return false;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size() && std::isfinite(v) && s.find_first_of("xXnN") == std::string::npos;
}

inline void toJson(const YAML::Node& n, std::string* out) {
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
  /// Marks key `k` as known without reading it: a section that another loader reads (the
  /// system configuration loader skips the simulator's sections this way).
  void skip(const std::string& k) { used_.insert(k); }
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
  /// A number the file gives in its own unit (the key's suffix: _deg, _ms, _g, ...), stored in
  /// SI as *si = value * to_si. The default is the field's own value, i.e. the struct's default,
  /// kept exactly when the key is absent (and echoed in the file's unit, range-checked).
  void numInUnit(const std::string& k, double* si, double to_si, double lo, double hi) {
    if (has(k)) {
      *si = num(k, 0.0, lo, hi) * to_si;
    } else {
      num(k, *si / to_si, lo, hi);
    }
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
    return str(k, def, std::vector<std::string>(allowed.begin(), allowed.end()));
  }
  /// A string, one of `allowed` (when not empty).
  std::string str(const std::string& k, const std::string& def, const std::vector<std::string>& allowed) {
    std::string v = def;
    if (has(k)) {
      YAML::Node n = raw(k);
      if (!n.IsScalar()) fail(key(k), "expected a string");
      v = n.Scalar();
    } else {
      used_.insert(k);
    }
    if (!allowed.empty() && std::find(allowed.begin(), allowed.end(), v) == allowed.end()) {
      std::string list;
      for (const std::string& a : allowed) list += (list.empty() ? "" : ", ") + a;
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

}  // namespace detail
}  // namespace config
}  // namespace swarm_teleop
