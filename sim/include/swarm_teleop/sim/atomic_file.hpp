// Writing a file that another process may read while it is being written: the content goes
// to a temporary file beside the target, is flushed to disk, and then renamed over the target
// (rename(2) within one directory is atomic). A reader polling for the file therefore sees
// either no file or the whole of it, never a half-written one. Used for sim_node's ground
// truth (which the flight monitor waits for) and the runner's summary.json (which a campaign
// reads, also after a run that was killed).
#pragma once

#include <string>

namespace swarm_teleop {
namespace sim {

/// Writes `content` to `path` atomically. Returns "" on success, or the reason it failed
/// (the target is then left as it was; the temporary file is removed).
std::string writeFileAtomically(const std::string& path, const std::string& content);

}  // namespace sim
}  // namespace swarm_teleop
