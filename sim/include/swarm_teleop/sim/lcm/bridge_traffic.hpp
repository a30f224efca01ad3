// The simulator bridge's two moves on LCM (sim_bridge.hpp, "Receiving"), shared by its units:
//   takeCommand    a command's payload decoded (links::decodeLcm), validated by `validate`
//                  (links::fromLcm with the stream's limits) and offered to the stream's Inbox
//                  stamped with the simulation time now_s [s]; a payload that does not decode
//                  is counted there as malformed. Returns the verdict;
//   countRejection a verdict other than kNone added to a count and kept as the last one;
//   publishCounted a message published, counted as sent or as a publish error.
#pragma once

#include <lcm/lcm-cpp.hpp>

#include <algorithm>
#include <cstdint>
#include <string>

#include "swarm_teleop/core/common.hpp"
#include "swarm_teleop/links/lcm_conversions.hpp"

namespace swarm_teleop {
namespace sim {

template <typename Msg, typename Cmd, typename Validate>
core::Rejection takeCommand(const lcm::ReceiveBuffer* rbuf, double now_s, links::Inbox<Cmd>* inbox,
                            Validate validate) {
  Msg m;
  if (!links::decodeLcm(rbuf->data, rbuf->data_size, &m)) {
    inbox->countMalformed();
    return core::Rejection::kMalformed;
  }
  Cmd cmd;
  return inbox->offer(validate(m, &cmd), static_cast<std::uint64_t>(std::max<std::int64_t>(m.seq, 0)), cmd, now_s);
}

inline void countRejection(core::Rejection r, std::uint64_t* count, core::Rejection* last) {
  if (r == core::Rejection::kNone) return;
  ++*count;
  *last = r;
}

template <typename Msg>
void publishCounted(lcm::LCM* l, const std::string& channel, const Msg& m, std::uint64_t* sent,
                    std::uint64_t* errors) {
  if (l->publish(channel, &m) == 0) {
    ++*sent;
  } else {
    ++*errors;
  }
}

}  // namespace sim
}  // namespace swarm_teleop
