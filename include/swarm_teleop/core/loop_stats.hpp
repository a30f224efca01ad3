// Periodic-loop statistics (docs/realtime.md): achieved rate, wake
// latency percentiles and overruns of a fixed-rate loop with absolute deadlines.
//
// The real-time loop calls recordWake() once per iteration with the deadline it was
// scheduled for and the time it actually woke, and recordEnd() when the iteration's work is
// done. Both are O(1) and allocation-free (a preallocated ring of the newest latencies).
// snapshot() is meant for the non-real-time side (diagnostics at ~1 Hz): it sorts a copy.
// Times are seconds on one monotonic clock (wall or simulated), not necessarily starting at 0.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace swarm_teleop {
namespace core {

struct LoopStatsSnapshot {
  double nominal_rate_hz = 0.0;   ///< configured rate [Hz]
  double achieved_rate_hz = 0.0;  ///< iterations / elapsed time over the window [Hz]
  double latency_p50_s = 0.0;     ///< wake latency (actual - deadline), median [s]
  double latency_p99_s = 0.0;     ///< 99th percentile [s]
  double latency_max_s = 0.0;     ///< worst since start [s]
  double exec_max_s = 0.0;        ///< worst iteration execution time since start [s]
  std::uint64_t iterations = 0;   ///< iterations since start
  std::uint64_t overruns = 0;     ///< iterations that ended after the next deadline
  std::uint64_t missed_deadlines = 0;  ///< deadlines skipped entirely (loop fell behind)
};

class LoopStats {
 public:
  /// nominal_rate_hz > 0; window = number of newest latencies kept for percentiles (>= 16).
  explicit LoopStats(double nominal_rate_hz, std::size_t window = 4096);

  /// deadline_s: the absolute time this iteration was due; wake_s: when it actually ran.
  void recordWake(double deadline_s, double wake_s);
  /// end_s: when the iteration's work finished. An overrun is end_s > deadline + period.
  void recordEnd(double end_s);
  /// Deadlines the loop skipped when it fell more than a period behind (counted by caller).
  void recordMissed(std::uint64_t n) { missed_ += n; }

  LoopStatsSnapshot snapshot() const;
  /// snapshot().achieved_rate_hz without the copy and the sort: O(1), for a caller at a
  /// high rate (a heartbeat); 0 before two wakes.
  double achievedRate_hz() const;
  double period_s() const { return period_s_; }

 private:
  double nominal_rate_hz_;
  double period_s_;
  std::vector<double> latencies_;  // ring buffer, fixed capacity
  std::vector<double> wakes_;      // ring of wake times, same indexing (rate over window)
  std::size_t head_ = 0;
  std::size_t count_ = 0;
  std::uint64_t iterations_ = 0;
  std::uint64_t overruns_ = 0;
  std::uint64_t missed_ = 0;
  double latency_max_s_ = 0.0;
  double exec_max_s_ = 0.0;
  double last_deadline_s_ = 0.0;
  double last_wake_s_ = 0.0;
};

}  // namespace core
}  // namespace swarm_teleop
