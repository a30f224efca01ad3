#include "swarm_teleop/core/common.hpp"

namespace swarm_teleop {
namespace core {

const char* toString(Rejection r) {
  switch (r) {
    case Rejection::kNone: return "none";
    case Rejection::kNonFinite: return "non_finite";
    case Rejection::kOutOfRange: return "out_of_range";
    case Rejection::kStale: return "stale";
    case Rejection::kMalformed: return "malformed";
  }
  return "unknown";
}

}  // namespace core
}  // namespace swarm_teleop
