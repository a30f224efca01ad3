// Paces a simulation against the wall clock at a real-time factor (rtf): simulation time t is
// due at the wall instant  wall0 + (t - t0) / rtf  (CLOCK_MONOTONIC), reached with
// clock_nanosleep(TIMER_ABSTIME). Deadlines are absolute, so sleep overshoot and the work of
// each step never accumulate into drift: a late event only makes the following sleeps shorter.
//
// rtf = 1 runs in real time, 0.5 at half speed, 2 twice as fast. An event processed more than
// late_threshold_s (wall) after its deadline is counted as late. When the simulation falls behind
// by more than max_lag_s (wall) (an overloaded machine, a stopped process), the schedule is
// re-based at the current instant instead of racing to catch up (counted in rebases()), so the
// controllers on the other side of LCM never see a burst of simulated time; the achieved rtf then
// drops below the requested one.
//
// Not deterministic by nature (it reads the clock); the simulation it paces is.
#pragma once

#include <cstdint>

namespace swarm_teleop {
namespace sim {

struct RealTimePacerParams {
  /// Real-time factor, [1e-3, 1e3]. Default 1.
  double rtf = 1.0;
  /// An event later than this after its deadline is "late" [s wall], [0, 1]. Default 1 ms.
  double late_threshold_s = 1e-3;
  /// Lateness beyond which the schedule is re-based [s wall], (0, 60]. Default 0.25 s.
  double max_lag_s = 0.25;
  /// Throws core::ParamError naming the key ("pacer.<field>").
  void validate() const;
};

class RealTimePacer {
 public:
  explicit RealTimePacer(const RealTimePacerParams& params);  ///< validates

  /// Anchors simulation time sim_t0_s [s] to the current wall instant.
  void start(double sim_t0_s = 0.0);

  /// Sleeps until the wall deadline of simulation time sim_t_s [s]. Returns true at (or after)
  /// the deadline; false when a signal interrupted the sleep first (the caller checks its stop
  /// flag and calls again). Updates the lateness statistics.
  bool waitUntil(double sim_t_s);

  /// Wall time since start() [s].
  double wallElapsed_s() const;
  /// (sim_t_s - sim_t0) / wall time since start(); 0 before any wall time has passed.
  double achievedRtf(double sim_t_s) const;

  std::uint64_t waits() const { return waits_; }
  std::uint64_t lateEvents() const { return late_; }
  std::uint64_t rebases() const { return rebases_; }
  /// Largest lateness seen [s wall] (before re-basing).
  double maxLate_s() const { return max_late_s_; }
  const RealTimePacerParams& params() const { return p_; }

 private:
  std::int64_t deadline_ns(double sim_t_s) const;
  RealTimePacerParams p_;
  std::int64_t start_wall_ns_ = 0;  // for the achieved rtf
  std::int64_t wall0_ns_ = 0;       // schedule anchor (moves on re-base)
  double sim_t0_s_ = 0.0;
  std::uint64_t waits_ = 0, late_ = 0, rebases_ = 0;
  double max_late_s_ = 0.0;
};

/// CLOCK_MONOTONIC now [ns].
std::int64_t monotonicNow_ns();

}  // namespace sim
}  // namespace swarm_teleop
