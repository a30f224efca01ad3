// Fixed-rate loop with ABSOLUTE deadlines on ROS time (docs/architecture.md: "read latest
// inputs (never block), compute, write outputs"; one loop per concern).
//
// Timing model
//   deadline_k = start + k * period, computed in integer nanoseconds from the grid index k
//   (never by accumulating "deadline += period"), so there is no drift: iteration k's
//   deadline is start + k*period exactly. period_ns = round(1e9 / rate_hz); for rates that do
//   not divide 1e9 the rounding error is < 0.5 ns per period (< 5e-7 relative at 1 kHz).
//   If after an iteration the loop is MORE than one period behind (the next deadline and the
//   one after it have both passed) it skips the missed deadlines, counts them with
//   core::LoopStats::recordMissed and re-aligns to the first grid point in the future. A
//   loop that is less than one period late runs the next deadline immediately (catch-up of
//   one), which keeps the iteration count exact after short hiccups. Invariant:
//   (last grid index + 1) == iterations + missed_deadlines.
//
// Clocks
//   ros::Time::now() is the clock of record (the same one stamps messages):
//   - use_sim_time (ros::Time::isSimTime()): waits for the first /clock, then sleeps with
//     ros::Time::sleepUntil(), which polls /clock (1 ms wall granularity) and returns when
//     ROS shuts down. If simulated time jumps backwards (simulator reset) the grid is
//     re-anchored at the new time. Simulated time moves in /clock steps (sim_node publishes
//     one per physics step, 1 ms), which can be longer than the period (the 2.5 kHz master:
//     0.4 ms); so on simulated time the loop runs every grid point the clock has passed, back to
//     back, while it is at most 50 ms (simulated) behind, and only skips (and counts) beyond
//     that. Its rate in simulated time is then exact, and each body sees now >= deadline.
//   - wall time: ros::Time::now() is CLOCK_REALTIME, so the loop sleeps with
//     clock_nanosleep(CLOCK_REALTIME, TIMER_ABSTIME): an absolute sleep on the same clock,
//     no conversion error. A backwards step of the wall clock (NTP) larger than 2 periods
//     re-anchors the grid; a forward step is counted as missed deadlines.
//
//   - an external LoopClock (setClock; lockstep simulated time, docs/realtime.md "Lockstep"):
//     the loop waits on that clock instead of sleeping, anchors its grid at the first time it
//     reads (0 when it joined before the simulation started, so every loop's grid is aligned),
//     runs every grid point the clock has passed, back to back, and never skips one (the clock
//     waits for it instead); before each wait it reports its next deadline (reportDone), which
//     is what lets the clock go on. If that clock steps back (a clock_jump fault of sim_node),
//     the grid is re-anchored at the new time, as on a backward step of the wall clock.
//
// Callback queues: run() does NOT spin. The caller owns the callback queues: the body must
//   service its queue without blocking (e.g. ros::getGlobalCallbackQueue()->callAvailable()
//   with no timeout) or the node uses a ros::AsyncSpinner for its subscriptions. Keep slow
//   work (diagnostics, logging to disk) out of the body; see loop_diagnostics.hpp, which
//   publishes from its own non-RT spinner thread.
//
// Real time: with params.realtime the thread calling run() first calls enableRealtime()
//   (mlockall + SCHED_FIFO). Both may be refused in containers/unprivileged users; the loop
//   then warns once and runs SCHED_OTHER (docs/realtime.md).
//
// Parameter ranges: rate_hz in (0, 10000]; fifo_priority in [1, 99]; name non-empty.
#pragma once

#include <ros/time.h>

#include <atomic>
#include <cstdint>
#include <functional>
#include <mutex>
#include <string>

#include "swarm_teleop/core/common.hpp"  // core::ParamError thrown by validate()
#include "swarm_teleop/core/loop_stats.hpp"

namespace swarm_teleop {
namespace ros_util {

struct PeriodicLoopParams {
  std::string name;          ///< loop name for logs and diagnostics, non-empty
  double rate_hz = 0.0;      ///< nominal rate [Hz], (0, 10000]
  bool realtime = true;      ///< try SCHED_FIFO + mlockall in run()
  int fifo_priority = 80;    ///< SCHED_FIFO priority, [1, 99]
  /// Throws core::ParamError naming the key ("loop.rate_hz = ...").
  void validate() const;
};

/// A clock that drives a PeriodicLoop instead of ROS time's sleeps: lockstep simulated time
/// (ros_util::LockstepClock in node_support.hpp). Called from the loop's thread only.
class LoopClock {
 public:
  virtual ~LoopClock() = default;
  /// Blocks until the clock has reached deadline_ns [ns]. Returns false when stop() turned true
  /// first (checked at least every 100 ms of wall time).
  virtual bool waitUntil(std::int64_t deadline_ns, const std::function<bool()>& stop) = 0;
  /// All work due so far is done; the loop's next deadline is next_due_ns [ns].
  virtual void reportDone(std::int64_t next_due_ns) = 0;
  /// The clock's time [ns]; -1 before its first reading.
  virtual std::int64_t now_ns() const = 0;
};

/// What enableRealtime() achieved. Nothing here is fatal: an unprivileged process keeps
/// running SCHED_OTHER with unlocked memory.
struct RealtimeStatus {
  bool memory_locked = false;  ///< mlockall(MCL_CURRENT | MCL_FUTURE) succeeded
  bool fifo = false;           ///< calling thread now SCHED_FIFO at `priority`
  int priority = 0;            ///< priority actually set (0 if not FIFO)
  std::string message;         ///< human-readable summary, e.g. for a startup log line
};

/// mlockall(MCL_CURRENT|MCL_FUTURE) for the process and SCHED_FIFO(priority) for the CALLING
/// thread (priority in [1, 99], clamped to the system's range). On EPERM it logs one
/// ROS_WARN per process ("SCHED_FIFO not permitted (EPERM): running SCHED_OTHER; see
/// docs/realtime.md") and continues. Also pre-faults 64 KiB of stack after locking.
RealtimeStatus enableRealtime(int priority);

class PeriodicLoop {
 public:
  /// deadline: the absolute grid time this iteration was due; now: ros::Time::now() at wake.
  using Body = std::function<void(const ros::Time& deadline, const ros::Time& now)>;

  /// Validates params (throws core::ParamError).
  explicit PeriodicLoop(const PeriodicLoopParams& params);

  /// Drives the loop by `clock` (not owned, outlives the loop; nullptr = ROS time). Set before run().
  void setClock(LoopClock* clock) { clock_ = clock; }
  LoopClock* clock() const { return clock_; }

  /// Runs body at the grid deadlines until ros::ok() is false or requestStop() was called.
  /// Blocks the calling thread (that thread becomes the RT thread). May be called again
  /// after it returned; statistics continue, the grid is re-anchored.
  void run(const Body& body);

  /// Thread-safe, callable from the body or from any thread: run() returns after the
  /// current iteration (or within one period / sim-clock poll while sleeping).
  void requestStop() { stop_requested_.store(true); }
  /// Clears a previous requestStop() so run() can be called again.
  void clearStop() { stop_requested_.store(false); }
  bool running() const { return running_.load(); }

  /// Copy of the loop's statistics, refreshed by the loop about every 100 ms and at the
  /// end of run(). Thread-safe; the loop only try_locks to refresh it, so a reader can
  /// never delay an iteration (a busy reader only delays the refresh by one iteration).
  core::LoopStats stats() const;
  /// Snapshot of stats() (sorts the latency ring: non-RT side only).
  core::LoopStatsSnapshot snapshot() const;
  /// snapshot().achieved_rate_hz in O(1), without copying the statistics (for a body that
  /// reports its rate at a high rate, e.g. a heartbeat). Thread-safe.
  double achievedRate_hz() const;
  /// ROS time at which stats() was last refreshed (zero before the first refresh).
  ros::Time statsStamp() const;

  const PeriodicLoopParams& params() const { return params_; }
  /// Grid period [ns] (integer, exact).
  std::int64_t periodNs() const { return period_ns_; }
  /// Grid anchor of the current / last run() (deadline of grid index 0).
  ros::Time start() const { return ros::Time().fromNSec(static_cast<std::uint64_t>(start_ns_.load())); }
  /// Result of enableRealtime() in the last run() (default-constructed if realtime=false).
  RealtimeStatus realtimeStatus() const;

 private:
  void publishStats(const ros::Time& now, bool force);
  bool sleepUntilDeadline(std::int64_t deadline_ns);  // false: stop / shutdown; sets jumped_back_

  PeriodicLoopParams params_;
  LoopClock* clock_ = nullptr;
  std::int64_t period_ns_;
  std::atomic<std::int64_t> start_ns_{0};
  std::atomic<bool> stop_requested_{false};
  std::atomic<bool> running_{false};

  core::LoopStats stats_;           // owned by the loop thread
  mutable std::mutex shared_mutex_;  // protects the three members below
  core::LoopStats shared_stats_;
  ros::Time shared_stamp_;
  RealtimeStatus rt_status_;
  std::int64_t last_publish_ns_ = 0;
  std::int64_t stats_epoch_ns_ = 0;  // origin of the seconds fed to stats_
  bool jumped_back_ = false;         // set by sleepUntilDeadline
  std::int64_t last_clock_ns_ = -1;  // external clock: its time at the last look (a step back re-anchors)
};

}  // namespace ros_util
}  // namespace swarm_teleop
