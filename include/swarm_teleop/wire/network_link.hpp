// The master <-> UAV "Internet" link of Section II-D, one direction, for messages of type T:
// constant delay plus jitter, random or bursty loss, an outage, reordering and duplication, all
// from a seed.
//
// Per sent message (in this order of random draws, so runs are reproducible):
//   outage     sent in [outage_at_s, outage_at_s + outage_s)   -> never delivered (no draw)
//   lost       burst_len = 1: with probability loss (independent)  -> never delivered
//              burst_len > 1: Gilbert's two-state chain, one step per message: in the bad state
//              every message is lost; good -> bad with p = loss / (burst_len (1 - loss)), bad ->
//              good with p = 1 / burst_len, so the long-run loss is `loss` and the mean burst
//              is burst_len messages
//   latency    = delay_s + jitter_s * u,  u ~ U[0, 1)
//   reordered  with probability reorder: latency += reorder_extra_s * (1 + u'), so it arrives
//              after messages sent up to ~reorder_extra_s later
//   otherwise  FIFO: the delivery time is raised to the previous in-order delivery time, so
//              jitter alone never reorders (like a TCP-ish stream; reordering is explicit)
//   duplicate  with probability duplicate a copy is delivered again dup_lag_s * (1 + u'') later
// Messages due at the same time are delivered in send order (ties broken by a sequence number),
// so delivery is a total order and deterministic.
//
// Use: send(t, msg) when the sender emits; poll(t, f) calls f(msg) for each message with
// delivery time <= t, in delivery order (poll(+inf, f) drains the link). Header-only template.
// Bad input: a non-finite send time is refused (not sent, not counted in counts(), counted in
// health() as kNonFinite): a NaN would break the queue's ordering and an Inf would hold every
// later in-order message for ever. A NaN poll time delivers nothing (counted likewise).
// Counts: delivered includes duplicates; once drained, delivered = sent - lost + duplicated.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <queue>
#include <random>
#include <vector>

#include "swarm_teleop/core/common.hpp"

namespace swarm_teleop {
namespace wire {

struct NetworkLinkParams {
  double delay_s = 0.0;          ///< constant one-way delay [s], [0, 10]
  double jitter_s = 0.0;         ///< uniform extra delay [s], [0, 10]
  double loss = 0.0;             ///< loss probability, [0, 1)
  double reorder = 0.0;          ///< probability a message is held back and overtaken, [0, 1]
  double reorder_extra_s = 0.02; ///< extra hold-back of a reordered message [s], (0, 10]
  double duplicate = 0.0;        ///< probability a message is delivered twice, [0, 1]
  double dup_lag_s = 0.005;      ///< lag of a duplicate after the original [s], (0, 10]
  double burst_len = 1.0;        ///< mean length of a loss burst [messages], [1, 1e4]; 1: independent
  double outage_at_s = 0.0;      ///< start of an outage (sender's time) [s], [0, 1e6]
  double outage_s = 0.0;         ///< its length [s], [0, 1e6]; 0: none

  /// Throws core::ParamError naming the key ("network.<field>").
  void validate() const {
    core::requireInRange("network.delay_s", delay_s, 0.0, 10.0);
    core::requireInRange("network.jitter_s", jitter_s, 0.0, 10.0);
    core::requireInRange("network.loss", loss, 0.0, 0.999999);
    core::requireInRange("network.reorder", reorder, 0.0, 1.0);
    core::requireAbove("network.reorder_extra_s", reorder_extra_s, 0.0, 10.0);
    core::requireInRange("network.duplicate", duplicate, 0.0, 1.0);
    core::requireAbove("network.dup_lag_s", dup_lag_s, 0.0, 10.0);
    core::requireInRange("network.burst_len", burst_len, 1.0, 1e4);
    if (burst_len > 1.0) core::requireInRange("network.loss (with burst_len > 1)", loss, 0.0, 0.5);
    core::requireInRange("network.outage_at_s", outage_at_s, 0.0, 1e6);
    core::requireInRange("network.outage_s", outage_s, 0.0, 1e6);
  }
};

struct NetworkLinkCounts {
  std::uint64_t sent = 0, lost = 0, reordered = 0, duplicated = 0, delivered = 0;
  std::uint64_t outage_lost = 0;  ///< of `lost`: sent during the outage
};

template <typename T>
class NetworkLink {
 public:
  NetworkLink(const NetworkLinkParams& params, std::uint64_t seed) : p_(params), rng_(seed) {
    p_.validate();
  }

  void send(double t_s, const T& msg) {
    if (!std::isfinite(t_s)) {
      health_.count(core::Rejection::kNonFinite);
      return;
    }
    health_.count(core::Rejection::kNone);
    ++counts_.sent;
    if (p_.outage_s > 0.0 && t_s >= p_.outage_at_s && t_s < p_.outage_at_s + p_.outage_s) {
      ++counts_.lost;
      ++counts_.outage_lost;
      return;
    }
    if (dropped()) {
      ++counts_.lost;
      return;
    }
    double deliver = t_s + p_.delay_s + p_.jitter_s * uniform_(rng_);
    if (p_.reorder > 0.0 && uniform_(rng_) < p_.reorder) {
      deliver += p_.reorder_extra_s * (1.0 + uniform_(rng_));
      ++counts_.reordered;
    } else {
      if (deliver < last_in_order_s_) deliver = last_in_order_s_;
      last_in_order_s_ = deliver;
    }
    queue_.push(Item{deliver, next_seq_++, msg});
    if (p_.duplicate > 0.0 && uniform_(rng_) < p_.duplicate) {
      queue_.push(Item{deliver + p_.dup_lag_s * (1.0 + uniform_(rng_)), next_seq_++, msg});
      ++counts_.duplicated;
    }
  }

  /// Calls f(const T&) for every message due at t_s, in delivery order. Returns how many.
  template <typename F>
  int poll(double t_s, F&& f) {
    if (std::isnan(t_s)) {
      health_.count(core::Rejection::kNonFinite);
      return 0;
    }
    int n = 0;
    while (!queue_.empty() && queue_.top().deliver_s <= t_s) {
      const Item item = queue_.top();
      queue_.pop();
      ++counts_.delivered;
      ++n;
      f(item.msg);
    }
    return n;
  }

  std::size_t inFlight() const { return queue_.size(); }
  bool inBurst() const { return bad_; }
  const NetworkLinkCounts& counts() const { return counts_; }
  const NetworkLinkParams& params() const { return p_; }
  const core::InputHealth& health() const { return health_; }

 private:
  /// One draw: independent loss, or one step of Gilbert's chain (burst_len > 1).
  bool dropped() {
    const double u = uniform_(rng_);
    if (p_.burst_len <= 1.0) return u < p_.loss;
    const double p_bad_to_good = 1.0 / p_.burst_len;
    const double p_good_to_bad = std::min(1.0, p_.loss / (p_.burst_len * (1.0 - p_.loss)));
    bad_ = bad_ ? !(u < p_bad_to_good) : (u < p_good_to_bad);
    return bad_;
  }
  struct Item {
    double deliver_s;
    std::uint64_t seq;
    T msg;
  };
  struct Later {
    bool operator()(const Item& a, const Item& b) const {
      return a.deliver_s != b.deliver_s ? a.deliver_s > b.deliver_s : a.seq > b.seq;
    }
  };
  NetworkLinkParams p_;
  std::mt19937_64 rng_;
  std::uniform_real_distribution<double> uniform_{0.0, 1.0};
  std::priority_queue<Item, std::vector<Item>, Later> queue_;
  std::uint64_t next_seq_ = 0;
  double last_in_order_s_ = -1e300;
  bool bad_ = false;  ///< Gilbert's chain: in a loss burst
  NetworkLinkCounts counts_;
  core::InputHealth health_;
};

}  // namespace wire
}  // namespace swarm_teleop
