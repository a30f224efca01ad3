// Lockstep simulated time, the participant's side (lockstep_participant.hpp).
#include "swarm_teleop/links/lockstep_participant.hpp"

#include <lcm/lcm-cpp.hpp>

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdarg>
#include <cstdio>
#include <random>
#include <thread>
#include <utility>

#include "swarm_teleop/links/channels.hpp"
#include "swarm_teleop/links/lcm_reader.hpp"
#include "swarm_teleop_lcm/lockstep_ack_t.hpp"
#include "swarm_teleop_lcm/sim_clock_t.hpp"

namespace swarm_teleop {
namespace links {

namespace {

// Wall time [s], for the HELLO cadence, the silence warnings and the longest wait.
double wallNow_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

std::string format(const char* fmt, ...) __attribute__((format(printf, 1, 2)));
std::string format(const char* fmt, ...) {
  char buf[512];
  va_list ap;
  va_start(ap, fmt);
  std::vsnprintf(buf, sizeof buf, fmt, ap);
  va_end(ap);
  return buf;
}

void toStderr(const std::string& line) { std::fprintf(stderr, "%s\n", line.c_str()); }

}  // namespace

LockstepParticipant::LockstepParticipant(LcmReader& rx, std::unique_ptr<lcm::LCM> tx, std::string name,
                                         double warn_after_s, LockstepHooks hooks)
    : LockstepParticipant(rx, *tx, std::move(name), warn_after_s, std::move(hooks)) {
  owned_tx_ = std::move(tx);
}

LockstepParticipant::LockstepParticipant(LcmReader& rx, lcm::LCM& tx, std::string name, double warn_after_s,
                                         LockstepHooks hooks)
    : rx_(rx), tx_(tx), name_(std::move(name)), warn_after_s_(warn_after_s), hooks_(std::move(hooks)) {
  if (!hooks_.warn) hooks_.warn = toStderr;
  if (!hooks_.error) hooks_.error = toStderr;
  std::random_device rd;
  instance_ = (static_cast<std::int64_t>(rd()) << 31) ^ static_cast<std::int64_t>(rd()) ^ static_cast<std::int64_t>(getpid());
  ack_channel_ = channelName(Link::kLockstepAck);
  handler_ = [this](const lcm::ReceiveBuffer* rb) { onClock(rb); };
  rx_.subscribe(channelName(Link::kLockstepClock), &handler_);
}

LockstepParticipant::~LockstepParticipant() {
  send(LockstepKind::kBye);
  rx_.unsubscribe(channelName(Link::kLockstepClock));
}

void LockstepParticipant::send(LockstepKind kind) {
  LockstepReport r;
  r.name = name_;
  r.instance = instance_;
  r.kind = kind;
  r.clock_ns = now_ns_;
  r.next_due_ns = kind == LockstepKind::kAck ? next_due_ns_ : -1;
  r.seq = ++seq_;
  const swarm_teleop_lcm::lockstep_ack_t m = toLcm(r);
  tx_.publish(ack_channel_, &m);
  if (kind == LockstepKind::kAck) ++acks_;
}

void LockstepParticipant::onClock(const lcm::ReceiveBuffer* rb) {
  swarm_teleop_lcm::sim_clock_t m{};
  if (!decodeLcm(rb->data, rb->data_size, &m) || m.seq < 1 || m.sim_time_ns < -1) {
    ++rejected_;
    return;
  }
  // sim_node numbers every clock it sends (repeats included), so the order of the datagrams is
  // the order of their seq: an older seq is a reordered or duplicated datagram (or an earlier
  // sim_node's). A newer seq with an older time is simulated time stepping back (a clock_jump
  // fault: this group's clock steps back, as a host clock that is stepped): taken, counted, and
  // the last ack is void (it vouched for a deadline of the old timeline).
  if (static_cast<std::uint64_t>(m.seq) <= last_clock_seq_) {
    ++rejected_;
    return;
  }
  last_clock_seq_ = static_cast<std::uint64_t>(m.seq);
  sim_seen_ = true;
  if (m.sim_time_ns < 0) return;  // sim_node is there, the simulation has not started
  if (now_ns_ >= 0 && m.sim_time_ns < now_ns_) {
    ++jumps_back_;
    next_due_ns_ = -1;
    hooks_.warn(format("lockstep %s: simulated time stepped back by %.3f ms (%.6f s -> %.6f s)", name_.c_str(),
                1e-6 * static_cast<double>(now_ns_ - m.sim_time_ns), 1e-9 * static_cast<double>(now_ns_),
                1e-9 * static_cast<double>(m.sim_time_ns)));
  } else if (m.sim_time_ns == now_ns_) {
    ++repeats_;
    if (next_due_ns_ > now_ns_) send(LockstepKind::kAck);  // sim_node still waits: our ack was lost
    return;
  }
  now_ns_ = m.sim_time_ns;
  ++clocks_;
  if (hooks_.on_time) hooks_.on_time(now_ns_);
}

bool LockstepParticipant::waitUntil(std::int64_t deadline_ns, const std::function<bool()>& stop) {
  double last_hello = -1e9, last_clock = wallNow_s(), last_warn = last_clock;
  const std::int64_t start_ns = now_ns_;
  const std::uint64_t jumps_before = jumps_back_;
  while (now_ns_ < deadline_ns && jumps_back_ == jumps_before) {  // a step back ends the wait: the caller re-anchors
    if (stop()) return false;
    const double now = wallNow_s();
    if (now_ns_ < 0 && now - last_hello >= 0.2) {  // not counted in yet (or sim_node not up)
      send(LockstepKind::kHello);
      last_hello = now;
    }
    const std::int64_t before = now_ns_;
    const int r = rx_.handleTimeout(100);
    if (r < 0 && errno != EINTR) {
      hooks_.error(format("lockstep %s: LCM receive error", name_.c_str()));
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    const double after = wallNow_s();
    if (now_ns_ != before) {
      if (before >= 0 && start_ns >= 0) longest_wait_s_ = std::max(longest_wait_s_, after - last_clock);
      last_clock = after;
    } else if (after - last_clock > warn_after_s_ && after - last_warn > warn_after_s_) {
      last_warn = after;
      hooks_.warn(format("lockstep %s: no LOCKSTEP_CLOCK for %.0f s (wall)%s", name_.c_str(), after - last_clock,
                  !sim_seen_ ? ": is sim_node running?"
                  : now_ns_ < 0 ? ": sim_node is there and waits for the other participants"
                                : ": sim_node waits for a participant, or is stopped"));
    }
  }
  return !stop();
}

void LockstepParticipant::reportDone(std::int64_t next_due_ns) {
  if (next_due_ns <= now_ns_) return;  // not done: nothing to vouch for
  next_due_ns_ = next_due_ns;
  send(LockstepKind::kAck);
}

}  // namespace links
}  // namespace swarm_teleop
