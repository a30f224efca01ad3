// Absolute-deadline pacing against CLOCK_MONOTONIC (real_time_pacer.hpp).
#include "swarm_teleop/sim/lcm/real_time_pacer.hpp"

#include <cerrno>
#include <cmath>
#include <ctime>

#include "swarm_teleop/core/common.hpp"

namespace swarm_teleop {
namespace sim {

void RealTimePacerParams::validate() const {
  core::requireInRange("pacer.rtf", rtf, 1e-3, 1e3);
  core::requireInRange("pacer.late_threshold_s", late_threshold_s, 0.0, 1.0);
  core::requireAbove("pacer.max_lag_s", max_lag_s, 0.0, 60.0);
}

std::int64_t monotonicNow_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000LL + ts.tv_nsec;
}

RealTimePacer::RealTimePacer(const RealTimePacerParams& params) : p_(params) { p_.validate(); }

void RealTimePacer::start(double sim_t0_s) {
  sim_t0_s_ = sim_t0_s;
  start_wall_ns_ = wall0_ns_ = monotonicNow_ns();
}

std::int64_t RealTimePacer::deadline_ns(double sim_t_s) const {
  // Computed from the anchor each time (never accumulated), so there is no drift; a double
  // holds the ns offset exactly for ~100 days of wall time.
  return wall0_ns_ + static_cast<std::int64_t>(std::llround((sim_t_s - sim_t0_s_) / p_.rtf * 1e9));
}

bool RealTimePacer::waitUntil(double sim_t_s) {
  const std::int64_t deadline = deadline_ns(sim_t_s);
  std::int64_t now = monotonicNow_ns();
  if (now < deadline) {
    timespec ts{};
    ts.tv_sec = static_cast<time_t>(deadline / 1000000000LL);
    ts.tv_nsec = static_cast<long>(deadline % 1000000000LL);
    const int rc = clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
    if (rc == EINTR) return false;
    now = monotonicNow_ns();
  }
  ++waits_;
  const double late_s = static_cast<double>(now - deadline) * 1e-9;
  if (late_s > max_late_s_) max_late_s_ = late_s;
  if (late_s > p_.late_threshold_s) ++late_;
  if (late_s > p_.max_lag_s) {
    // Fell behind (overload or a stopped process): move the anchor so that this event is on
    // time, rather than replaying the lost wall time as a burst of simulation.
    wall0_ns_ += now - deadline;
    ++rebases_;
  }
  return true;
}

double RealTimePacer::wallElapsed_s() const {
  return static_cast<double>(monotonicNow_ns() - start_wall_ns_) * 1e-9;
}

double RealTimePacer::achievedRtf(double sim_t_s) const {
  const double wall = wallElapsed_s();
  return wall > 0.0 ? (sim_t_s - sim_t0_s_) / wall : 0.0;
}

}  // namespace sim
}  // namespace swarm_teleop
