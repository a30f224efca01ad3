// Fuzz harness: the scenario / system-configuration loader (config::loadSystemConfig) and its
// --set parser. The input is split at its first NUL byte: before it, the YAML file's text;
// after it, --set specs, one per line ("dotted.key=VALUE"). Invariants: every input either
// loads or fails with config::ScenarioError (a message naming the file and the key); nothing
// else escapes, nothing crashes or leaks; a loaded configuration reloads from its own resolved
// YAML to the same result (emitYaml round trip).
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "fuzz_common.hpp"
#include "swarm_teleop/config/system_config.hpp"

namespace cfg = swarm_teleop::config;
using swarm_teleop::fuzz::require;

namespace {

std::string tempPath() {
  static const std::string p = "/tmp/swarm_teleop_fuzz_config_" + std::to_string(::getpid()) + ".yaml";
  return p;
}

bool load(const std::string& text, const std::vector<std::string>& sets, cfg::SystemConfig* out) {
  {
    std::ofstream f(tempPath(), std::ios::binary | std::ios::trunc);
    f << text;
  }
  try {
    *out = cfg::loadSystemConfig(tempPath(), sets);
    return true;
  } catch (const cfg::ScenarioError&) {
    return false;  // the documented failure: a message that names the key
  }
}

}  // namespace

extern "C" int fuzz_system_config(const std::uint8_t* data, std::size_t size) {
  if (size > 16384) return 0;  // a scenario is small; bigger inputs only slow the fuzzer
  const std::string all(reinterpret_cast<const char*>(data), size);
  const std::size_t nul = all.find('\0');
  const std::string text = all.substr(0, nul);
  std::vector<std::string> sets;
  if (nul != std::string::npos) {
    std::string rest = all.substr(nul + 1), line;
    for (char c : rest) {
      if (c == '\n') {
        sets.push_back(line), line.clear();
      } else {
        line += c;
      }
    }
    if (!line.empty()) sets.push_back(line);
  }
  cfg::SystemConfig sc;
  if (!load(text, sets, &sc)) return 0;
  require(sc.formation.num_agents >= 0);
  // The resolved configuration must load again, without overrides, to the same resolved text.
  cfg::SystemConfig again;
  require(load(sc.resolved_yaml, {}, &again));
  require(again.resolved_yaml == sc.resolved_yaml);
  return 0;
}

#ifdef SWARM_FUZZ_ENTRY
extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) { return fuzz_system_config(data, size); }
#endif
