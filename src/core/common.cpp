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

void InputHealth::count(Rejection r) {
  last = r;
  switch (r) {
    case Rejection::kNone: ++accepted; break;
    case Rejection::kNonFinite: ++non_finite; break;
    case Rejection::kOutOfRange: ++out_of_range; break;
    case Rejection::kStale: ++stale; break;
    case Rejection::kMalformed: ++malformed; break;
  }
}

}  // namespace core
}  // namespace swarm_teleop
