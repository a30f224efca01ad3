// Strict YAML reading helpers for swarm_teleop's configuration files (not part of the
// ROS-free core: this layer depends on yaml-cpp). Every error names the file and the dotted
// key path, e.g. "config/formations/x.yaml: formation.edges[2].desired_m: expected a number".
// Unknown keys are errors, so a typo never silently falls back to a default.
#pragma once

#include <yaml-cpp/yaml.h>

#include <initializer_list>
#include <stdexcept>
#include <string>

#include "swarm_teleop/core/common.hpp"

namespace swarm_teleop {
namespace config {

class ConfigError : public std::runtime_error {
 public:
  explicit ConfigError(const std::string& what) : std::runtime_error(what) {}
};

/// Checks the shape every configuration tree must have before it is read: each map key is a
/// scalar (YAML also allows a map or a list as a key, which no key of this schema is) and the
/// nesting is at most kMaxYamlDepth deep. Returns "" when it holds, else "PATH: what is wrong"
/// (for the caller's error, with the file).
constexpr int kMaxYamlDepth = 32;
std::string yamlShapeError(const YAML::Node& node, const std::string& path = "", int depth = 0);

/// A YAML node together with its dotted path and the file it came from.
class Node {
 public:
  Node(YAML::Node node, std::string path, std::string file)
      : node_(std::move(node)), path_(std::move(path)), file_(std::move(file)) {}

  /// Loads a file; throws ConfigError naming the file on I/O or syntax errors.
  static Node loadFile(const std::string& file);

  const std::string& path() const { return path_; }
  const std::string& file() const { return file_; }
  bool has(const std::string& key) const { return node_.IsMap() && node_[key]; }
  bool isSequence() const { return node_.IsSequence(); }
  std::size_t size() const { return node_.size(); }

  Node child(const std::string& key) const;            ///< required map key
  Node at(std::size_t i) const;                        ///< sequence element
  double asDouble() const;
  int asInt() const;
  std::string asString() const;
  core::Vec3 asVec3() const;                           ///< [a, b, c]

  double getDouble(const std::string& key) const { return child(key).asDouble(); }
  double getDouble(const std::string& key, double def) const {
    return has(key) ? child(key).asDouble() : def;
  }
  int getInt(const std::string& key) const { return child(key).asInt(); }
  std::string getString(const std::string& key) const { return child(key).asString(); }

  /// Throws if the map has a key outside `allowed`, naming it and the allowed set.
  void allowOnlyKeys(std::initializer_list<const char*> allowed) const;

  [[noreturn]] void fail(const std::string& msg) const;

 private:
  YAML::Node node_;
  std::string path_;
  std::string file_;
};

}  // namespace config
}  // namespace swarm_teleop
