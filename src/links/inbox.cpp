// The receiving end of one stream of the links (inbox.hpp).
#include "swarm_teleop/links/inbox.hpp"

namespace swarm_teleop {
namespace links {

using core::Rejection;

Rejection SeqFilter::check(std::uint64_t seq) {
  if (!has_ || seq > last_) {
    has_ = true;
    last_ = seq;
    return Rejection::kNone;
  }
  if (last_ - seq <= kReorderWindow) return Rejection::kStale;  // duplicate or reordered
  ++restarts_;  // far behind: the sender restarted its counter
  last_ = seq;
  return Rejection::kNone;
}

}  // namespace links
}  // namespace swarm_teleop
