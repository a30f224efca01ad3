// Loading a formation (graph G, desired distances, nominal shape) from YAML.
// Format: config/formations/*.yaml, documented in docs/config.md. Ids in YAML are 1-based
// like the paper's; core::Formation is 0-based.
#pragma once

#include <string>

#include "swarm_teleop/config/yaml_node.hpp"
#include "swarm_teleop/core/formation.hpp"

namespace swarm_teleop {
namespace config {

/// Parses the map under key `formation`. Throws ConfigError naming file and key.
core::Formation parseFormation(const Node& formation);
/// Loads FILE and parses its top-level `formation:` map.
core::Formation loadFormationFile(const std::string& file);

}  // namespace config
}  // namespace swarm_teleop
