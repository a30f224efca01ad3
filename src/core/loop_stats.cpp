#include "swarm_teleop/core/loop_stats.hpp"

#include <algorithm>
#include <cmath>

#include "swarm_teleop/core/common.hpp"

namespace swarm_teleop {
namespace core {

LoopStats::LoopStats(double nominal_rate_hz, std::size_t window)
    : nominal_rate_hz_(nominal_rate_hz), period_s_(0.0) {
  requireAbove("loop.rate_hz", nominal_rate_hz, 0.0, 1e6);
  if (window < 16) throw ParamError("loop.stats_window = " + std::to_string(window) +
                                    " is out of range [16, inf)");
  period_s_ = 1.0 / nominal_rate_hz;
  latencies_.assign(window, 0.0);
  wakes_.assign(window, 0.0);
}

void LoopStats::recordWake(double deadline_s, double wake_s) {
  if (!std::isfinite(deadline_s) || !std::isfinite(wake_s)) return;
  // A wake before its deadline (clock granularity) counts as zero latency.
  const double lat = std::max(0.0, wake_s - deadline_s);
  latencies_[head_] = lat;
  wakes_[head_] = wake_s;
  head_ = (head_ + 1) % latencies_.size();
  count_ = std::min(count_ + 1, latencies_.size());
  ++iterations_;
  latency_max_s_ = std::max(latency_max_s_, lat);
  last_deadline_s_ = deadline_s;
  last_wake_s_ = wake_s;
}

void LoopStats::recordEnd(double end_s) {
  if (!std::isfinite(end_s) || iterations_ == 0) return;
  exec_max_s_ = std::max(exec_max_s_, end_s - last_wake_s_);
  if (end_s > last_deadline_s_ + period_s_) ++overruns_;
}

LoopStatsSnapshot LoopStats::snapshot() const {
  LoopStatsSnapshot s;
  s.nominal_rate_hz = nominal_rate_hz_;
  s.iterations = iterations_;
  s.overruns = overruns_;
  s.missed_deadlines = missed_;
  s.latency_max_s = latency_max_s_;
  s.exec_max_s = exec_max_s_;
  if (count_ == 0) return s;
  std::vector<double> lat(latencies_.begin(), latencies_.begin() + static_cast<long>(count_));
  if (count_ == latencies_.size()) lat = latencies_;
  std::sort(lat.begin(), lat.end());
  auto pct = [&](double p) {
    const std::size_t idx = static_cast<std::size_t>(std::ceil(p * static_cast<double>(lat.size()))) - 1;
    return lat[std::min(idx, lat.size() - 1)];
  };
  s.latency_p50_s = pct(0.50);
  s.latency_p99_s = pct(0.99);
  s.achieved_rate_hz = achievedRate_hz();
  return s;
}

double LoopStats::achievedRate_hz() const {
  if (count_ < 2) return 0.0;
  // Oldest and newest wake in the ring: (count-1) periods between them.
  const std::size_t n = latencies_.size();
  const std::size_t newest = (head_ + n - 1) % n;
  const std::size_t oldest = (count_ == n) ? head_ : 0;
  const double span = wakes_[newest] - wakes_[oldest];
  return span > 0.0 ? static_cast<double>(count_ - 1) / span : 0.0;
}

}  // namespace core
}  // namespace swarm_teleop
