// diagnostic_updater tasks for PeriodicLoop (docs/realtime.md, periodic-loop statistics;
// bad timing is a counted, named diagnostic).
//
// Per loop one DiagnosticStatus "loop <name>" with key/values:
//   nominal rate [Hz], achieved rate [Hz] (iterations per ROS-time second since the previous
//   report; the LoopStats window rate on the first report), wake latency p50/p99/max [us],
//   exec max [us], iterations, overruns, missed deadlines, realtime (FIFO / memory locked),
//   and every process-wide count registered with registerProcessCount (node_support.hpp's
//   "foreign LCM messages"): "<key>" and, when it is not 0, "<key>: last" with its detail. A
//   count that grows is also logged once as a ROS warning, by whichever loop sees it first.
// Levels (thresholds are fractions of the nominal rate, in (0, 1], warn >= error):
//   OK    achieved >= warn_rate_fraction * nominal         (default 0.95)
//   WARN  error_rate_fraction * nominal <= achieved < warn (default 0.80), or no iterations
//         yet, or not running
//   ERROR achieved < error_rate_fraction * nominal, or stats not refreshed for
//         stale_timeout_s of ROS time while the loop claims to run (stalled body).
// Times: ROS time (simulated under use_sim_time), like the loop itself.
//
// Extra latency key/values (LatencyHistogram, e.g. message hops, docs/benchmarks.md):
//   addLatency(label, histogram) appends to the loop's status
//   "<label> p50 [us]", "<label> p99 [us]", "<label> max [us]", "<label> samples".
//
// Threading: the tasks read PeriodicLoop::stats(), a mutex-protected copy that the loop
// only try_locks, so diagnostics never delay the RT loop. Run Updater::update() from a
// NON-RT thread: LoopDiagnosticsPublisher owns a private callback queue + one-thread
// AsyncSpinner + 1 Hz WallTimer, so even a node whose RT body calls
// ros::getGlobalCallbackQueue()->callAvailable() does not execute diagnostics in the loop.
#pragma once

#include <diagnostic_updater/diagnostic_updater.h>
#include <ros/callback_queue.h>
#include <ros/ros.h>

#include <array>
#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <utility>
#include <vector>
#include <string>

#include "swarm_teleop/ros/periodic_loop.hpp"

namespace swarm_teleop {
namespace ros_util {

struct LoopDiagnosticsThresholds {
  double warn_rate_fraction = 0.95;   ///< WARN below this fraction of nominal, (0, 1]
  double error_rate_fraction = 0.80;  ///< ERROR below this fraction, (0, warn]
  double stale_timeout_s = 2.0;       ///< ERROR if the stats copy is older [s], (0, 3600]
  void validate() const;              ///< throws core::ParamError ("loop_diagnostics.*")
};

/// Pure level rule (testable without ROS): diagnostic_msgs::DiagnosticStatus::OK/WARN/ERROR.
unsigned char loopRateLevel(double achieved_rate_hz, double nominal_rate_hz,
                            const LoopDiagnosticsThresholds& th);

/// Latency histogram over a whole run (e.g. stamp -> receipt of a message, wake latency during
/// the flight), for percentiles that cover every sample, not only a recent window.
/// record() is O(1), allocation- and lock-free (relaxed atomics): ONE writer thread (the RT
/// loop or the thread that runs the callbacks); summary() may run on any thread at any time
/// (a summary taken during a record() may miss that one sample).
/// Bins: 1 us wide on [0, 1 ms), 100 us wide on [1 ms, 100 ms), one overflow bin above;
/// percentiles are the upper edge of the bin holding the nearest-rank sample (capped at the
/// exact max), i.e. resolution 1 us below 1 ms and 100 us above (overflow: the max).
/// Inputs [s]: a negative value (clock step, stamp in the future) counts as 0 and is counted
/// in negative(); NaN / Inf are ignored and counted in invalid().
class LatencyHistogram {
 public:
  struct Summary {
    std::uint64_t count = 0;  ///< samples recorded
    double p50_s = 0.0;       ///< median [s] (0 without samples)
    double p99_s = 0.0;       ///< 99th percentile [s]
    double max_s = 0.0;       ///< exact maximum [s]
  };
  LatencyHistogram();
  void record(double latency_s);
  Summary summary() const;
  std::uint64_t negative() const { return negative_.load(std::memory_order_relaxed); }
  std::uint64_t invalid() const { return invalid_.load(std::memory_order_relaxed); }

  static constexpr int kFineBins = 1000;    // 1 us bins up to 1 ms
  static constexpr int kCoarseBins = 990;   // 100 us bins from 1 ms up to 100 ms
  static constexpr int kBins = kFineBins + kCoarseBins + 1;  // + overflow

 private:
  std::array<std::atomic<std::uint64_t>, kBins> bins_;
  std::atomic<std::uint64_t> count_{0};
  std::atomic<std::uint64_t> negative_{0};
  std::atomic<std::uint64_t> invalid_{0};
  std::atomic<double> max_s_{0.0};
};

/// diagnostic_updater task for one loop. The loop must outlive the task.
/// A process-wide count and what to say about its last event (e.g. the channel it came on).
struct ProcessCount {
  std::uint64_t count = 0;
  std::string detail;
};
/// Registers a count that every loop's diagnostics of this process show under `key` (read on
/// the diagnostics thread; `read` must be thread-safe and stay valid for the process's life).
void registerProcessCount(const std::string& key, std::function<ProcessCount()> read);

class LoopDiagnosticTask : public diagnostic_updater::DiagnosticTask {
 public:
  LoopDiagnosticTask(const PeriodicLoop& loop, const LoopDiagnosticsThresholds& th = {});
  void run(diagnostic_updater::DiagnosticStatusWrapper& stat) override;
  /// Appends the four "<label> ..." keys of `h` (which must outlive the task) to the status.
  void addLatency(const std::string& label, const LatencyHistogram& h) { latencies_.emplace_back(label, &h); }

 private:
  const PeriodicLoop& loop_;
  std::vector<std::pair<std::string, const LatencyHistogram*>> latencies_;
  LoopDiagnosticsThresholds th_;
  std::uint64_t last_iterations_ = 0;
  ros::Time last_stamp_;
};

/// Adds a LoopDiagnosticTask for `loop` to `updater` (the updater keeps a reference: the
/// returned task must be kept alive as long as the updater runs).
std::shared_ptr<LoopDiagnosticTask> addLoopDiagnostics(diagnostic_updater::Updater& updater,
                                                       const PeriodicLoop& loop,
                                                       const LoopDiagnosticsThresholds& th = {});

/// Publishes /diagnostics at 1/period_s Hz from its own thread. Usage in a node:
///   LoopDiagnosticsPublisher diag(ros::NodeHandle("~"), "uav1");
///   diag.add(loop); diag.start();
///   loop.run(body);
class LoopDiagnosticsPublisher {
 public:
  /// hardware_id: DiagnosticStatus.hardware_id (non-empty, e.g. "uav1" or "none");
  /// period_s in [0.1, 60].
  LoopDiagnosticsPublisher(const ros::NodeHandle& private_nh, const std::string& hardware_id,
                           double period_s = 1.0);
  ~LoopDiagnosticsPublisher();
  void add(const PeriodicLoop& loop, const LoopDiagnosticsThresholds& th = {});
  /// Extra latency keys on the status of the loop added last (call add() first, before start();
  /// throws std::logic_error otherwise). `h` must outlive this publisher.
  void addLatency(const std::string& label, const LatencyHistogram& h);
  /// Starts the timer and the spinner thread (idempotent).
  void start();
  void stop();
  diagnostic_updater::Updater& updater() { return *updater_; }

 private:
  ros::CallbackQueue queue_;
  ros::NodeHandle nh_;
  ros::NodeHandle pnh_;
  std::unique_ptr<diagnostic_updater::Updater> updater_;
  std::unique_ptr<ros::AsyncSpinner> spinner_;
  ros::WallTimer timer_;
  double period_s_;
  std::vector<std::shared_ptr<LoopDiagnosticTask>> tasks_;
};

}  // namespace ros_util
}  // namespace swarm_teleop
