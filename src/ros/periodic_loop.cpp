#include "swarm_teleop/ros/periodic_loop.hpp"

#include <errno.h>
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <time.h>

#include <ros/ros.h>

#include <algorithm>
#include <cstring>
#include <fstream>
#include <sstream>

#include "swarm_teleop/core/common.hpp"

namespace swarm_teleop {
namespace ros_util {

namespace {

constexpr std::int64_t kNsPerS = 1000000000LL;
// Longest single sleep: bounds the reaction time to requestStop()/shutdown for slow loops.
constexpr std::int64_t kMaxSleepChunkNs = 100000000LL;  // 100 ms
// On simulated time the loop runs every grid point up to the present /clock value as long as it
// is at most this far behind (see the header: a coarse /clock step covers several periods).
constexpr std::int64_t kSimMaxBacklogNs = 50000000LL;  // 50 ms of simulated time
// The shared stats copy is refreshed this often (ROS time), i.e. ~10 Hz.
constexpr std::int64_t kPublishIntervalNs = 100000000LL;

std::int64_t realtimeNowNs() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * kNsPerS + ts.tv_nsec;
}

std::int64_t rosNowNs() { return static_cast<std::int64_t>(ros::Time::now().toNSec()); }

// CAP_IPC_LOCK (bit 14) lifts RLIMIT_MEMLOCK. Read from /proc because libcap may be absent.
bool haveCapIpcLock() {
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line)) {
    if (line.rfind("CapEff:", 0) == 0) {
      std::istringstream is(line.substr(7));
      unsigned long long caps = 0;
      is >> std::hex >> caps;
      return (caps >> 14) & 1ULL;
    }
  }
  return false;
}

void prefaultStack() {
  // Touch the stack the RT thread will use so its pages are resident (and locked) before
  // the first iteration instead of page-faulting inside it.
  volatile unsigned char buf[64 * 1024];
  std::memset(const_cast<unsigned char*>(buf), 0, sizeof(buf));
}

std::atomic<bool> g_warned_fifo{false};
std::atomic<bool> g_warned_mlock{false};

}  // namespace

void PeriodicLoopParams::validate() const {
  if (name.empty()) throw core::ParamError("loop.name is empty (a loop needs a name for diagnostics)");
  core::requireAbove("loop.rate_hz", rate_hz, 0.0, 10000.0);
  core::requireInRange("loop.fifo_priority", fifo_priority, 1, 99);
}

RealtimeStatus enableRealtime(int priority) {
  RealtimeStatus st;
  std::ostringstream msg;

  // mlockall(MCL_FUTURE) under a finite RLIMIT_MEMLOCK without CAP_IPC_LOCK makes every
  // later mmap beyond the limit fail, i.e. std::bad_alloc somewhere in roscpp at run time.
  // Only lock when the limit cannot bite.
  rlimit lim{};
  getrlimit(RLIMIT_MEMLOCK, &lim);
  const bool unlimited = lim.rlim_cur == RLIM_INFINITY || haveCapIpcLock();
  if (!unlimited) {
    msg << "mlockall skipped (RLIMIT_MEMLOCK = " << (lim.rlim_cur / 1024)
        << " KiB and no CAP_IPC_LOCK); ";
    if (!g_warned_mlock.exchange(true)) {
      ROS_WARN("mlockall skipped: RLIMIT_MEMLOCK = %llu KiB and no CAP_IPC_LOCK, memory may be "
               "paged; see docs/realtime.md", static_cast<unsigned long long>(lim.rlim_cur / 1024));
    }
  } else if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
    st.memory_locked = true;
    prefaultStack();
    msg << "memory locked; ";
  } else {
    const int err = errno;
    msg << "mlockall failed (" << std::strerror(err) << "); ";
    if (!g_warned_mlock.exchange(true)) {
      ROS_WARN("mlockall failed (%s): memory may be paged; see docs/realtime.md", std::strerror(err));
    }
  }

  const int lo = sched_get_priority_min(SCHED_FIFO);
  const int hi = sched_get_priority_max(SCHED_FIFO);
  sched_param sp{};
  sp.sched_priority = std::min(std::max(priority, lo), hi);
  // pthread_setschedparam: the policy of the calling THREAD only; roscpp's own threads
  // (network, internal queue) stay SCHED_OTHER, which is what we want.
  const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
  if (rc == 0) {
    st.fifo = true;
    st.priority = sp.sched_priority;
    msg << "SCHED_FIFO priority " << sp.sched_priority;
  } else if (rc == EPERM) {
    msg << "SCHED_FIFO not permitted (EPERM): running SCHED_OTHER";
    if (!g_warned_fifo.exchange(true)) {
      ROS_WARN("SCHED_FIFO not permitted (EPERM): running SCHED_OTHER; see docs/realtime.md");
    }
  } else {
    msg << "SCHED_FIFO failed (" << std::strerror(rc) << "): running SCHED_OTHER";
    if (!g_warned_fifo.exchange(true)) {
      ROS_WARN("SCHED_FIFO failed (%s): running SCHED_OTHER; see docs/realtime.md", std::strerror(rc));
    }
  }
  st.message = msg.str();
  return st;
}

PeriodicLoop::PeriodicLoop(const PeriodicLoopParams& params)
    : params_((params.validate(), params)),
      period_ns_(static_cast<std::int64_t>(std::llround(1e9 / params.rate_hz))),
      stats_(params.rate_hz),
      shared_stats_(params.rate_hz) {
  if (period_ns_ < 1) period_ns_ = 1;
}

core::LoopStats PeriodicLoop::stats() const {
  std::lock_guard<std::mutex> lk(shared_mutex_);
  return shared_stats_;
}

core::LoopStatsSnapshot PeriodicLoop::snapshot() const {
  // Copy under the lock, sort outside it: the loop's try_lock is held off only for a copy.
  const core::LoopStats copy = stats();
  return copy.snapshot();
}

double PeriodicLoop::achievedRate_hz() const {
  std::lock_guard<std::mutex> lk(shared_mutex_);
  return shared_stats_.achievedRate_hz();
}

ros::Time PeriodicLoop::statsStamp() const {
  std::lock_guard<std::mutex> lk(shared_mutex_);
  return shared_stamp_;
}

RealtimeStatus PeriodicLoop::realtimeStatus() const {
  std::lock_guard<std::mutex> lk(shared_mutex_);
  return rt_status_;
}

void PeriodicLoop::publishStats(const ros::Time& now, bool force) {
  const std::int64_t now_ns = static_cast<std::int64_t>(now.toNSec());
  if (!force && now_ns - last_publish_ns_ < kPublishIntervalNs && now_ns >= last_publish_ns_) return;
  if (force) {
    shared_mutex_.lock();  // end of run(): blocking is fine here
  } else if (!shared_mutex_.try_lock()) {
    return;  // a reader holds it: retry next iteration, never wait in the loop
  }
  // Same-size vectors: copy-assignment reuses the storage, no allocation in the loop.
  shared_stats_ = stats_;
  shared_stamp_ = now;
  shared_mutex_.unlock();
  last_publish_ns_ = now_ns;
}

// Returns false when the loop must stop (requestStop, ROS shutdown). Sets *jumped_back when
// the clock of record went backwards by more than two periods while waiting.
bool PeriodicLoop::sleepUntilDeadline(std::int64_t deadline_ns) {
  jumped_back_ = false;
  if (clock_ != nullptr) {
    // The external clock waits for this loop. It may step back (a lockstep clock_jump), during
    // the body (the body's LCM drain took the clock) or during the wait (which then returns):
    // either way the deadline grid lies in the future, and run() re-anchors it.
    const auto wentBack = [this] {
      const std::int64_t now_ns = clock_->now_ns();
      const bool back = last_clock_ns_ >= 0 && now_ns < last_clock_ns_;
      last_clock_ns_ = now_ns;
      return back;
    };
    if (wentBack()) {
      jumped_back_ = true;
      return ros::ok() && !stop_requested_.load();
    }
    if (clock_->now_ns() >= deadline_ns) return ros::ok() && !stop_requested_.load();
    clock_->reportDone(deadline_ns);
    if (!clock_->waitUntil(deadline_ns, [this] { return !ros::ok() || stop_requested_.load(); })) return false;
    jumped_back_ = wentBack();
    return true;
  }
  std::int64_t prev_ns = rosNowNs();
  if (ros::Time::isSimTime()) {
    // Equivalent of ros::Time::sleepUntil() (poll /clock-driven time every 1 ms wall, which is
    // its granularity too) but also honouring requestStop(): a paused simulator would
    // otherwise block stop until ROS shutdown.
    while (true) {
      if (!ros::ok() || stop_requested_.load()) return false;
      const std::int64_t now_ns = rosNowNs();
      if (now_ns >= deadline_ns) return true;
      if (now_ns < prev_ns) {  // simulator reset / rosbag loop
        jumped_back_ = true;
        return true;
      }
      prev_ns = now_ns;
      ros::WallDuration(0.001).sleep();
    }
  }
  // Wall time: ros::Time::now() is CLOCK_REALTIME, so an absolute CLOCK_REALTIME sleep waits
  // for exactly the deadline on the clock of record, immune to the time spent computing.
  while (true) {
    if (!ros::ok() || stop_requested_.load()) return false;
    const std::int64_t now_ns = realtimeNowNs();
    if (now_ns >= deadline_ns) return true;
    if (now_ns < prev_ns - 2 * period_ns_) {
      jumped_back_ = true;
      return true;
    }
    prev_ns = now_ns;
    const std::int64_t target_ns = std::min(deadline_ns, now_ns + kMaxSleepChunkNs);
    timespec ts{};
    ts.tv_sec = static_cast<time_t>(target_ns / kNsPerS);
    ts.tv_nsec = static_cast<long>(target_ns % kNsPerS);
    // EINTR (signal) or an early chunk: loop re-checks the clock and the stop flags.
    clock_nanosleep(CLOCK_REALTIME, TIMER_ABSTIME, &ts, nullptr);
  }
}

void PeriodicLoop::run(const Body& body) {
  if (params_.realtime) {
    RealtimeStatus st = enableRealtime(params_.fifo_priority);
    ROS_INFO("loop '%s' at %.1f Hz: %s", params_.name.c_str(), params_.rate_hz, st.message.c_str());
    std::lock_guard<std::mutex> lk(shared_mutex_);
    rt_status_ = st;
  }
  if (clock_ != nullptr) {
    // The grid starts at the clock's first time (0 for a loop that was there at the start).
    if (!clock_->waitUntil(0, [this] { return !ros::ok() || stop_requested_.load(); })) return;
  } else if (ros::Time::isSimTime()) {
    // Until the first /clock message ros::Time::now() is 0: anchoring the grid there would
    // count the whole simulated start time as missed deadlines.
    while (!ros::Time::isValid()) {
      if (!ros::ok() || stop_requested_.load()) return;
      ros::WallDuration(0.001).sleep();
    }
  }
  running_.store(true);

  std::int64_t start_ns = clock_ != nullptr ? clock_->now_ns() : rosNowNs();
  start_ns_.store(start_ns);
  // LoopStats takes double seconds: feed it times relative to a per-loop epoch so the
  // latencies keep sub-ns resolution (absolute UNIX seconds as double resolve ~0.2 us).
  if (stats_epoch_ns_ == 0) stats_epoch_ns_ = start_ns;
  auto statsTime = [this](std::int64_t t_ns) {
    return static_cast<double>(t_ns - stats_epoch_ns_) * 1e-9;
  };

  const bool sim_time = ros::Time::isSimTime();
  std::int64_t k = 0;
  while (ros::ok() && !stop_requested_.load()) {
    std::int64_t deadline_ns = start_ns + k * period_ns_;
    if (!sleepUntilDeadline(deadline_ns)) break;
    if (jumped_back_) {
      // The clock of record went backwards: the old grid lies in the future. Re-anchor at
      // the new present and shift the stats epoch so stats times stay monotonic.
      const std::int64_t now_ns = clock_ != nullptr ? clock_->now_ns() : rosNowNs();
      stats_epoch_ns_ -= deadline_ns - now_ns;
      start_ns = now_ns;
      start_ns_.store(start_ns);
      k = 0;
      deadline_ns = start_ns;
      ROS_WARN("loop '%s': clock jumped backwards, deadline grid re-anchored", params_.name.c_str());
    }
    const ros::Time now = ros::Time::now();
    const ros::Time deadline = ros::Time().fromNSec(static_cast<std::uint64_t>(deadline_ns));
    stats_.recordWake(statsTime(deadline_ns), statsTime(static_cast<std::int64_t>(now.toNSec())));

    body(deadline, now);

    const ros::Time end = ros::Time::now();
    const std::int64_t end_ns = static_cast<std::int64_t>(end.toNSec());
    stats_.recordEnd(statsTime(end_ns));
    publishStats(end, false);

    // Next grid index. Wall time: more than one period behind (deadline k+2 already passed)?
    // Then skip to the first future grid point instead of bursting through the backlog: a burst
    // would feed the controller stale inputs at several times its design rate. Simulated time
    // advances in /clock steps (sim_node: 1 ms) that can be longer than the period (2.5 kHz:
    // 0.4 ms), so there the loop runs every grid point the clock has passed, back to back, up to
    // kSimMaxBacklogNs behind; only a longer gap (paused simulator, /clock outage) is skipped.
    std::int64_t next = k + 1;
    const std::int64_t backlog_ns = sim_time ? std::max(period_ns_, kSimMaxBacklogNs) : period_ns_;
    if (clock_ == nullptr && end_ns >= start_ns + next * period_ns_ + backlog_ns) {
      const std::int64_t realigned = (end_ns - start_ns) / period_ns_ + 1;
      stats_.recordMissed(static_cast<std::uint64_t>(realigned - next));
      next = realigned;
    }
    k = next;
  }
  publishStats(ros::Time::now(), true);
  running_.store(false);
}

}  // namespace ros_util
}  // namespace swarm_teleop
