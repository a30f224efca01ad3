#include "swarm_teleop/config/yaml_node.hpp"

#include <cmath>
#include <sstream>

namespace swarm_teleop {
namespace config {

std::string yamlShapeError(const YAML::Node& node, const std::string& path, int depth) {
  const std::string where = path.empty() ? std::string("<root>") : path;
  if (depth > kMaxYamlDepth) return where + ": nested more than " + std::to_string(kMaxYamlDepth) + " levels deep";
  if (node.IsMap()) {
    for (const auto& kv : node) {
      if (!kv.first.IsScalar()) return where + ": a key must be a plain name, not a map or a list";
      const std::string k = kv.first.Scalar();
      const std::string e = yamlShapeError(kv.second, path.empty() ? k : path + "." + k, depth + 1);
      if (!e.empty()) return e;
    }
  } else if (node.IsSequence()) {
    for (std::size_t i = 0; i < node.size(); ++i) {
      const std::string e = yamlShapeError(node[i], where + "[" + std::to_string(i) + "]", depth + 1);
      if (!e.empty()) return e;
    }
  }
  return "";
}

Node Node::loadFile(const std::string& file) {
  YAML::Node n;
  try {
    n = YAML::LoadFile(file);
  } catch (const YAML::BadFile&) {
    throw ConfigError(file + ": cannot open file");
  } catch (const YAML::Exception& e) {
    throw ConfigError(file + ": YAML syntax error: " + e.what());
  }
  const std::string shape = yamlShapeError(n);
  if (!shape.empty()) throw ConfigError(file + ": " + shape);
  return Node(n, "", file);
}

void Node::fail(const std::string& msg) const {
  throw ConfigError(file_ + ": " + (path_.empty() ? std::string("<root>") : path_) + ": " + msg);
}

Node Node::child(const std::string& key) const {
  const std::string p = path_.empty() ? key : path_ + "." + key;
  if (!node_.IsMap()) fail("expected a map containing '" + key + "'");
  YAML::Node c = node_[key];
  if (!c) throw ConfigError(file_ + ": " + p + ": missing required key");
  return Node(c, p, file_);
}

Node Node::at(std::size_t i) const {
  if (!node_.IsSequence()) fail("expected a list");
  if (i >= node_.size()) fail("index " + std::to_string(i) + " out of range");
  return Node(node_[i], path_ + "[" + std::to_string(i) + "]", file_);
}

double Node::asDouble() const {
  if (!node_.IsScalar()) fail("expected a number");
  double v = 0.0;
  try {
    v = node_.as<double>();
  } catch (const YAML::Exception&) {
    fail("expected a number, got '" + node_.Scalar() + "'");
  }
  if (!std::isfinite(v)) fail("expected a finite number, got '" + node_.Scalar() + "'");
  return v;
}

int Node::asInt() const {
  if (!node_.IsScalar()) fail("expected an integer");
  try {
    return node_.as<int>();
  } catch (const YAML::Exception&) {
    fail("expected an integer, got '" + node_.Scalar() + "'");
  }
}

std::string Node::asString() const {
  if (!node_.IsScalar()) fail("expected a string");
  return node_.Scalar();
}

core::Vec3 Node::asVec3() const {
  if (!node_.IsSequence() || node_.size() != 3) fail("expected a list of 3 numbers [x, y, z]");
  return core::Vec3(at(0).asDouble(), at(1).asDouble(), at(2).asDouble());
}

void Node::allowOnlyKeys(std::initializer_list<const char*> allowed) const {
  if (!node_.IsMap()) fail("expected a map");
  for (const auto& kv : node_) {
    const std::string k = kv.first.as<std::string>();
    bool ok = false;
    for (const char* a : allowed) ok = ok || k == a;
    if (!ok) {
      std::ostringstream os;
      os << "unknown key '" << k << "' (allowed:";
      for (const char* a : allowed) os << " " << a;
      os << ")";
      fail(os.str());
    }
  }
}

}  // namespace config
}  // namespace swarm_teleop
