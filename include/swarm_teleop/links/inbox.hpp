// The receiving end of one stream of the links: its sequence-number check (SeqFilter) and the
// newest accepted value with its verdicts counted (Inbox). LCM-free: the values are the links'
// plain structs, already decoded and validated (lcm_conversions.hpp's fromLcm gives the verdict
// of validation; the Inbox adds the seq check's).
#pragma once

#include <cstdint>

#include "swarm_teleop/core/common.hpp"

namespace swarm_teleop {
namespace links {

/// Sequence-number check of one stream: accepts seq > last accepted; a duplicate or a seq
/// behind the last one by at most kReorderWindow is stale (a late, reordered or repeated
/// datagram); a jump back by more is a restarted sender and accepted (counted in restarts()).
class SeqFilter {
 public:
  static constexpr std::uint64_t kReorderWindow = 1000;
  core::Rejection check(std::uint64_t seq);
  std::uint64_t last() const { return last_; }
  std::uint64_t restarts() const { return restarts_; }

 private:
  bool has_ = false;
  std::uint64_t last_ = 0;
  std::uint64_t restarts_ = 0;
};

/// The receiving end of one stream (single threaded, polled by the loop that owns it): keeps
/// only the newest accepted value and the time it was received, counts every verdict in
/// health(). The loop reads it without waiting.
template <typename T>
class Inbox {
 public:
  /// Offers a candidate with the verdict of its validation. When accepted by validation and by
  /// the seq filter, it becomes the newest value, received at now_s [s]. Returns the final
  /// verdict (also counted).
  core::Rejection offer(core::Rejection validation, std::uint64_t seq, const T& value,
                        double now_s) {
    core::Rejection r = validation;
    if (r == core::Rejection::kNone) r = seq_.check(seq);
    health_.count(r);
    if (r == core::Rejection::kNone) {
      value_ = value;
      received_s_ = now_s;
      has_ = true;
    }
    return r;
  }
  /// Counts a payload that did not decode.
  void countMalformed() { health_.count(core::Rejection::kMalformed); }

  bool has() const { return has_; }
  /// True when a value was received and now_s - received time <= timeout_s.
  bool fresh(double now_s, double timeout_s) const {
    return has_ && now_s - received_s_ <= timeout_s;
  }
  const T& value() const { return value_; }
  double receivedAt_s() const { return received_s_; }
  const core::InputHealth& health() const { return health_; }
  const SeqFilter& seqFilter() const { return seq_; }

 private:
  T value_{};
  bool has_ = false;
  double received_s_ = 0.0;
  SeqFilter seq_;
  core::InputHealth health_;
};

}  // namespace links
}  // namespace swarm_teleop
