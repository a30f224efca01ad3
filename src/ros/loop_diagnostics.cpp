#include "swarm_teleop/ros/loop_diagnostics.hpp"

#include <diagnostic_msgs/DiagnosticStatus.h>

#include <algorithm>
#include <mutex>
#include <utility>
#include <cmath>
#include <stdexcept>

#include "swarm_teleop/core/common.hpp"

namespace swarm_teleop {
namespace ros_util {

using diagnostic_msgs::DiagnosticStatus;

void LoopDiagnosticsThresholds::validate() const {
  core::requireAbove("loop_diagnostics.warn_rate_fraction", warn_rate_fraction, 0.0, 1.0);
  core::requireAbove("loop_diagnostics.error_rate_fraction", error_rate_fraction, 0.0,
                     warn_rate_fraction);
  core::requireAbove("loop_diagnostics.stale_timeout_s", stale_timeout_s, 0.0, 3600.0);
}

unsigned char loopRateLevel(double achieved_rate_hz, double nominal_rate_hz,
                            const LoopDiagnosticsThresholds& th) {
  if (!std::isfinite(achieved_rate_hz) || !(nominal_rate_hz > 0.0)) return DiagnosticStatus::ERROR;
  if (achieved_rate_hz < th.error_rate_fraction * nominal_rate_hz) return DiagnosticStatus::ERROR;
  if (achieved_rate_hz < th.warn_rate_fraction * nominal_rate_hz) return DiagnosticStatus::WARN;
  return DiagnosticStatus::OK;
}

LatencyHistogram::LatencyHistogram() {
  for (auto& b : bins_) b.store(0, std::memory_order_relaxed);
}

void LatencyHistogram::record(double latency_s) {
  if (!std::isfinite(latency_s)) {
    invalid_.store(invalid_.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
    return;
  }
  if (latency_s < 0.0) {
    negative_.store(negative_.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
    latency_s = 0.0;
  }
  const double us = latency_s * 1e6;
  int bin;
  if (us < kFineBins) {
    bin = static_cast<int>(us);
  } else if (us < kFineBins + 100.0 * kCoarseBins) {
    bin = kFineBins + static_cast<int>((us - kFineBins) / 100.0);
  } else {
    bin = kBins - 1;
  }
  // One writer: load + store instead of fetch_add (no locked instruction in the RT path).
  auto& b = bins_[static_cast<std::size_t>(bin)];
  b.store(b.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
  if (latency_s > max_s_.load(std::memory_order_relaxed)) max_s_.store(latency_s, std::memory_order_relaxed);
  count_.store(count_.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
}

LatencyHistogram::Summary LatencyHistogram::summary() const {
  Summary s;
  std::array<std::uint64_t, kBins> c;
  std::uint64_t n = 0;
  for (std::size_t k = 0; k < c.size(); ++k) n += (c[k] = bins_[k].load(std::memory_order_relaxed));
  s.count = n;
  s.max_s = max_s_.load(std::memory_order_relaxed);
  if (n == 0) return s;
  // Nearest rank: the ceil(q * n)-th smallest sample; reported as its bin's upper edge.
  auto percentile = [&](double q) {
    const std::uint64_t rank = std::max<std::uint64_t>(1, static_cast<std::uint64_t>(std::ceil(q * n)));
    std::uint64_t cum = 0;
    for (int k = 0; k < kBins; ++k) {
      cum += c[static_cast<std::size_t>(k)];
      if (cum >= rank) {
        if (k == kBins - 1) return s.max_s;
        const double upper_us = k < kFineBins ? k + 1.0 : kFineBins + 100.0 * (k - kFineBins + 1);
        return std::min(upper_us * 1e-6, s.max_s);
      }
    }
    return s.max_s;
  };
  s.p50_s = percentile(0.50);
  s.p99_s = percentile(0.99);
  return s;
}

LoopDiagnosticTask::LoopDiagnosticTask(const PeriodicLoop& loop, const LoopDiagnosticsThresholds& th)
    : diagnostic_updater::DiagnosticTask("loop " + loop.params().name), loop_(loop), th_(th) {
  th_.validate();
}

namespace {

struct ProcessCountEntry {
  std::string key;
  std::function<ProcessCount()> read;
  std::uint64_t warned = 0;  // the count last logged
};
struct ProcessCounts {
  std::mutex mutex;
  std::vector<ProcessCountEntry> entries;
};
ProcessCounts& processCounts() {
  static ProcessCounts* c = new ProcessCounts;  // never destroyed: diagnostics threads may outlive statics
  return *c;
}

void addProcessCounts(diagnostic_updater::DiagnosticStatusWrapper& stat) {
  ProcessCounts& c = processCounts();
  std::lock_guard<std::mutex> lk(c.mutex);
  for (ProcessCountEntry& e : c.entries) {
    const ProcessCount n = e.read();
    stat.add(e.key, n.count);
    if (n.count == 0) continue;
    stat.add(e.key + ": last", n.detail);
    if (n.count > e.warned) {
      e.warned = n.count;
      ROS_WARN("%s: %s: %llu (last: %s)", ros::this_node::getName().c_str(), e.key.c_str(),
               static_cast<unsigned long long>(n.count), n.detail.c_str());
    }
  }
}

}  // namespace

void registerProcessCount(const std::string& key, std::function<ProcessCount()> read) {
  ProcessCounts& c = processCounts();
  std::lock_guard<std::mutex> lk(c.mutex);
  for (const ProcessCountEntry& e : c.entries)
    if (e.key == key) return;  // once per process
  c.entries.push_back(ProcessCountEntry{key, std::move(read), 0});
}

void LoopDiagnosticTask::run(diagnostic_updater::DiagnosticStatusWrapper& stat) {
  // Copy under the loop's mutex, then sort outside it (snapshot() of a copy).
  const core::LoopStats copy = loop_.stats();
  const ros::Time stamp = loop_.statsStamp();
  const core::LoopStatsSnapshot s = copy.snapshot();
  const RealtimeStatus rt = loop_.realtimeStatus();

  // Rate since the previous report, on the stats copy's own timestamps: both numbers come
  // from the loop, so the ~100 ms refresh phase does not bias it.
  double rate = s.achieved_rate_hz;
  bool windowed = true;
  if (!last_stamp_.isZero() && stamp > last_stamp_ && s.iterations >= last_iterations_) {
    rate = static_cast<double>(s.iterations - last_iterations_) / (stamp - last_stamp_).toSec();
    windowed = false;
  }
  const bool stale = loop_.running() && !stamp.isZero() &&
                     (ros::Time::now() - stamp).toSec() > th_.stale_timeout_s;
  last_iterations_ = s.iterations;
  last_stamp_ = stamp;

  if (s.iterations < 2) {
    stat.summary(DiagnosticStatus::WARN, loop_.running() ? "no iterations yet" : "not started");
  } else if (stale) {
    stat.summaryf(DiagnosticStatus::ERROR, "stalled: no progress for %.1f s",
                  (ros::Time::now() - stamp).toSec());
  } else if (!loop_.running()) {
    stat.summary(DiagnosticStatus::WARN, "stopped");
  } else {
    const unsigned char level = loopRateLevel(rate, s.nominal_rate_hz, th_);
    stat.summaryf(level, "%.1f of %.1f Hz (%.1f %%)%s", rate, s.nominal_rate_hz,
                  100.0 * rate / s.nominal_rate_hz,
                  level == DiagnosticStatus::OK ? "" : " below threshold");
  }
  stat.add("nominal rate [Hz]", s.nominal_rate_hz);
  stat.add("achieved rate [Hz]", rate);
  stat.add("achieved rate source", windowed ? "stats window" : "since last report");
  stat.add("wake latency p50 [us]", s.latency_p50_s * 1e6);
  stat.add("wake latency p99 [us]", s.latency_p99_s * 1e6);
  stat.add("wake latency max [us]", s.latency_max_s * 1e6);
  stat.add("exec max [us]", s.exec_max_s * 1e6);
  stat.add("iterations", s.iterations);
  stat.add("overruns", s.overruns);
  stat.add("missed deadlines", s.missed_deadlines);
  stat.add("SCHED_FIFO", rt.fifo ? "yes (priority " + std::to_string(rt.priority) + ")" : std::string("no"));
  stat.add("memory locked", rt.memory_locked ? "yes" : "no");
  addProcessCounts(stat);
  for (const auto& l : latencies_) {
    const LatencyHistogram::Summary h = l.second->summary();
    stat.add(l.first + " p50 [us]", h.p50_s * 1e6);
    stat.add(l.first + " p99 [us]", h.p99_s * 1e6);
    stat.add(l.first + " max [us]", h.max_s * 1e6);
    stat.add(l.first + " samples", h.count);
  }
}

std::shared_ptr<LoopDiagnosticTask> addLoopDiagnostics(diagnostic_updater::Updater& updater,
                                                       const PeriodicLoop& loop,
                                                       const LoopDiagnosticsThresholds& th) {
  auto task = std::make_shared<LoopDiagnosticTask>(loop, th);
  updater.add(*task);
  return task;
}

LoopDiagnosticsPublisher::LoopDiagnosticsPublisher(const ros::NodeHandle& private_nh,
                                                   const std::string& hardware_id, double period_s)
    : period_s_(period_s) {
  core::requireInRange("loop_diagnostics.period_s", period_s, 0.1, 60.0);
  if (hardware_id.empty()) throw core::ParamError("loop_diagnostics.hardware_id is empty (use \"none\")");
  // Same namespaces as the caller's handles but our own queue: the timer callback (which
  // sorts latency rings and publishes) can never be executed by the RT body's callAvailable().
  nh_ = ros::NodeHandle();
  nh_.setCallbackQueue(&queue_);
  pnh_ = ros::NodeHandle(private_nh);
  pnh_.setCallbackQueue(&queue_);
  updater_ = std::make_unique<diagnostic_updater::Updater>(nh_, pnh_);
  updater_->setHardwareID(hardware_id);
}

LoopDiagnosticsPublisher::~LoopDiagnosticsPublisher() { stop(); }

void LoopDiagnosticsPublisher::add(const PeriodicLoop& loop, const LoopDiagnosticsThresholds& th) {
  tasks_.push_back(addLoopDiagnostics(*updater_, loop, th));
}

void LoopDiagnosticsPublisher::addLatency(const std::string& label, const LatencyHistogram& h) {
  if (tasks_.empty() || spinner_)
    throw std::logic_error("LoopDiagnosticsPublisher::addLatency('" + label +
                           "'): call add(loop) first, before start()");
  tasks_.back()->addLatency(label, h);
}

void LoopDiagnosticsPublisher::start() {
  if (spinner_) return;
  timer_ = nh_.createWallTimer(ros::WallDuration(period_s_),
                               [this](const ros::WallTimerEvent&) { updater_->force_update(); });
  spinner_ = std::make_unique<ros::AsyncSpinner>(1, &queue_);
  spinner_->start();
}

void LoopDiagnosticsPublisher::stop() {
  timer_.stop();
  if (spinner_) {
    spinner_->stop();
    spinner_.reset();
  }
}

}  // namespace ros_util
}  // namespace swarm_teleop
