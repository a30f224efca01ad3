#include "swarm_teleop/ros/node_support.hpp"

#include <ros/callback_queue.h>

#include <lcm/lcm-cpp.hpp>

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <deque>
#include <mutex>
#include <cerrno>
#include <random>
#include <thread>
#include <utility>
#include <cstdlib>

#include <sched.h>
#include <stdexcept>

#include "swarm_teleop/ros/loop_diagnostics.hpp"
#include "swarm_teleop/ros/params.hpp"
#include "swarm_teleop/links/foreign_channels.hpp"
#include "swarm_teleop/links/lcm_conversions.hpp"
#include "swarm_teleop/links/lcm_link.hpp"
#include "swarm_teleop_lcm/lockstep_ack_t.hpp"
#include "swarm_teleop_lcm/sim_clock_t.hpp"

namespace swarm_teleop {
namespace ros_util {

config::SystemConfig loadNodeSystem(const ros::NodeHandle& pnh) {
  const std::string file = requireStringParam(pnh, "scenario");
  std::vector<std::string> sets;
  if (pnh.hasParam("set") && !pnh.getParam("set", sets))
    throw ParamLoadError(pnh.resolveName("set") + ": expected a list of \"key=value\" strings");
  return config::loadSystemConfig(file, sets);
}

int loadUavId(const ros::NodeHandle& pnh, int num_uavs) { return requireIntParam(pnh, "id", 1, num_uavs); }

UavNodeContext::UavNodeContext(const ros::NodeHandle& nh_in, const ros::NodeHandle& pnh_in, RtLoop loop,
                               const std::vector<std::string>& extra_params)
    : nh(nh_in), pnh(pnh_in), sc(loadNodeSystem(pnh_in)), id(loadUavId(pnh_in, sc.formation.num_agents)),
      realtime(optionalBoolParam(pnh_in, "realtime", true)), priority(loopPriority(pnh_in, loop)) {
  rejectUnknownParams(pnh, commonParams(extra_params));
}

namespace {

// ~lcm_url; absent or empty means $LCM_DEFAULT_URL, else the ttl=0 default.
std::string baseLcmUrl(const ros::NodeHandle& pnh) {
  std::string cli;
  if (pnh.hasParam("lcm_url") && !pnh.getParam("lcm_url", cli))
    throw ParamLoadError(pnh.resolveName("lcm_url") + ": expected a string (an LCM URL)");
  return links::resolveLcmUrl(cli);
}

// Every ForeignChannels that openLcm attached, for the process's lifetime: never destroyed, so
// that a handler never outlives its counter whatever the order in which instances close.
struct ForeignRegistry {
  std::mutex mutex;
  std::deque<std::pair<std::string, std::unique_ptr<links::ForeignChannels>>> entries;  // (url, counter)
};
ForeignRegistry& foreignRegistry() {
  static ForeignRegistry* r = new ForeignRegistry;
  return *r;
}

void countForeignTraffic(links::LcmReader& reader, const std::string& url, links::Link link, int uav_id) {
  if (link == links::Link::kLockstepClock || link == links::Link::kLockstepAck) return;  // on every port of a group
  std::unique_ptr<links::ForeignChannels> f =
      links::isMemqUrl(url) ? std::make_unique<links::ForeignChannels>(std::vector<std::string>{}, true)
                            : std::make_unique<links::ForeignChannels>(links::channelsOnPort(links::portOf(link), uav_id));
  reader.setForeignCounter(f.get());
  ForeignRegistry& r = foreignRegistry();
  {
    std::lock_guard<std::mutex> lk(r.mutex);
    r.entries.emplace_back(url, std::move(f));
  }
  registerProcessCount("foreign LCM messages", [] {
    const ForeignLcmTraffic t = foreignLcmTraffic();
    return ProcessCount{t.count, "'" + t.last_channel + "' on " + t.last_url + ", dropped"};
  });
}

}  // namespace

ForeignLcmTraffic foreignLcmTraffic() {
  ForeignRegistry& r = foreignRegistry();
  std::lock_guard<std::mutex> lk(r.mutex);
  ForeignLcmTraffic t;
  for (const auto& e : r.entries) {
    const std::uint64_t n = e.second->count();
    if (n == 0) continue;
    t.count += n;
    t.last_channel = e.second->last();
    t.last_url = e.first;
  }
  return t;
}

std::unique_ptr<links::LcmReader> openLcm(const ros::NodeHandle& pnh, links::Link link, int uav_id) {
  // The port of the link's direction: the node never sees the other UAVs', the device's or its
  // own outgoing traffic.
  const std::string url = links::linkUrl(baseLcmUrl(pnh), link, uav_id);
  auto reader = std::make_unique<links::LcmReader>(url, links::udpmModeFromEnvironment());  // throws naming the URL
  std::string err;
  const bool ok = reader->direct() ? links::lcmReaderPreflight(*reader, 1.0, &err)
                                   : links::lcmMulticastPreflight(*reader->lcmInstance(), url, 1.0, &err);
  if (!ok) throw std::runtime_error(err);
  countForeignTraffic(*reader, url, link, uav_id);
  registerProcessCount("malformed LCM datagrams", [] {
    return ProcessCount{links::lcmReaderDroppedInProcess(), "not LCM's format, or fragments of large messages: dropped"};
  });
  return reader;
}

std::unique_ptr<lcm::LCM> openLcmTx(const ros::NodeHandle& pnh, links::Port port, int uav_id) {
  const std::string url = links::portUrl(baseLcmUrl(pnh), port, uav_id);
  auto lcm = std::make_unique<lcm::LCM>(url);
  if (!lcm->good()) throw std::runtime_error("cannot open LCM on " + url);
  return lcm;
}

namespace {
double wallNow_s() { return ros::WallTime::now().toSec(); }
}  // namespace

LockstepClock::LockstepClock(links::LcmReader& rx, std::unique_ptr<lcm::LCM> tx, std::string name, double warn_after_s)
    : LockstepClock(rx, *tx, std::move(name), warn_after_s) {
  owned_tx_ = std::move(tx);
}

LockstepClock::LockstepClock(links::LcmReader& rx, lcm::LCM& tx, std::string name, double warn_after_s)
    : rx_(rx), tx_(tx), name_(std::move(name)), warn_after_s_(warn_after_s) {
  namespace ll = links;
  std::random_device rd;
  instance_ = (static_cast<std::int64_t>(rd()) << 31) ^ static_cast<std::int64_t>(rd()) ^ static_cast<std::int64_t>(getpid());
  ack_channel_ = ll::channelName(ll::Link::kLockstepAck);
  handler_ = [this](const lcm::ReceiveBuffer* rb) { onClock(rb); };
  rx_.subscribe(ll::channelName(ll::Link::kLockstepClock), &handler_);
}

LockstepClock::~LockstepClock() {
  send(links::LockstepKind::kBye);
  rx_.unsubscribe(links::channelName(links::Link::kLockstepClock));
}

void LockstepClock::send(links::LockstepKind kind) {
  namespace ll = links;
  ll::LockstepReport r;
  r.name = name_;
  r.instance = instance_;
  r.kind = kind;
  r.clock_ns = now_ns_;
  r.next_due_ns = kind == ll::LockstepKind::kAck ? next_due_ns_ : -1;
  r.seq = ++seq_;
  const swarm_teleop_lcm::lockstep_ack_t m = ll::toLcm(r);
  tx_.publish(ack_channel_, &m);
  if (kind == ll::LockstepKind::kAck) ++acks_;
}

void LockstepClock::onClock(const lcm::ReceiveBuffer* rb) {
  namespace ll = links;
  swarm_teleop_lcm::sim_clock_t m{};
  if (!ll::decodeLcm(rb->data, rb->data_size, &m) || m.seq < 1 || m.sim_time_ns < -1) {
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
    ROS_WARN("lockstep %s: simulated time stepped back by %.3f ms (%.6f s -> %.6f s)", name_.c_str(),
             1e-6 * static_cast<double>(now_ns_ - m.sim_time_ns), 1e-9 * static_cast<double>(now_ns_),
             1e-9 * static_cast<double>(m.sim_time_ns));
  } else if (m.sim_time_ns == now_ns_) {
    ++repeats_;
    if (next_due_ns_ > now_ns_) send(ll::LockstepKind::kAck);  // sim_node still waits: our ack was lost
    return;
  }
  now_ns_ = m.sim_time_ns;
  ++clocks_;
  ros::Time::setNow(ros::Time().fromNSec(static_cast<std::uint64_t>(now_ns_)));
}

bool LockstepClock::waitUntil(std::int64_t deadline_ns, const std::function<bool()>& stop) {
  double last_hello = -1e9, last_clock = wallNow_s(), last_warn = last_clock;
  const std::int64_t start_ns = now_ns_;
  const std::uint64_t jumps_before = jumps_back_;
  while (now_ns_ < deadline_ns && jumps_back_ == jumps_before) {  // a step back ends the wait: the caller re-anchors
    if (stop()) return false;
    const double now = wallNow_s();
    if (now_ns_ < 0 && now - last_hello >= 0.2) {  // not counted in yet (or sim_node not up)
      send(links::LockstepKind::kHello);
      last_hello = now;
    }
    const std::int64_t before = now_ns_;
    const int r = rx_.handleTimeout(100);
    if (r < 0 && errno != EINTR) {
      ROS_ERROR_THROTTLE(1.0, "lockstep %s: LCM receive error", name_.c_str());
      ros::WallDuration(0.01).sleep();
    }
    const double after = wallNow_s();
    if (now_ns_ != before) {
      if (before >= 0 && start_ns >= 0) longest_wait_s_ = std::max(longest_wait_s_, after - last_clock);
      last_clock = after;
    } else if (after - last_clock > warn_after_s_ && after - last_warn > warn_after_s_) {
      last_warn = after;
      ROS_WARN("lockstep %s: no LOCKSTEP_CLOCK for %.0f s (wall)%s", name_.c_str(), after - last_clock,
               !sim_seen_ ? ": is sim_node running?"
               : now_ns_ < 0 ? ": sim_node is there and waits for the other participants"
                             : ": sim_node waits for a participant, or is stopped");
    }
  }
  return !stop();
}

void LockstepClock::reportDone(std::int64_t next_due_ns) {
  if (next_due_ns <= now_ns_) return;  // not done: nothing to vouch for
  next_due_ns_ = next_due_ns;
  send(links::LockstepKind::kAck);
}

int loopPriority(const ros::NodeHandle& pnh, RtLoop loop) {
  return optionalBoolParam(pnh, "lockstep", false) ? kLockstepLoopPriority : wallClockPriority(loop);
}

std::unique_ptr<LockstepClock> makeLockstepClock(const ros::NodeHandle& pnh, links::LcmReader& rx, int uav_id,
                                                 const std::string& loop_name) {
  if (!optionalBoolParam(pnh, "lockstep", false)) return nullptr;
  bool use_sim_time = false;
  ros::param::get("/use_sim_time", use_sim_time);
  if (use_sim_time && ros::names::resolve("/clock") == "/clock") {
    throw ParamLoadError(pnh.resolveName("lockstep") +
                         " = true, but this node also subscribes /clock (use_sim_time): remap it away "
                         "(<remap from=\"/clock\" to=\"/lockstep/unused_clock\"/>, as launch/sim_flight.launch "
                         "does); the lockstep clock comes from LCM");
  }
  return std::make_unique<LockstepClock>(rx, openLcmTx(pnh, links::uplinkOf(uav_id), uav_id),
                                         pnh.getNamespace() + ":" + loop_name);
}

void subscribeLcm(links::LcmReader& lcm, const std::string& channel, LcmHandler* handler) { lcm.subscribe(channel, handler); }

int drainLcm(links::LcmReader& lcm) { return lcm.drain(); }

void drainRos(const ros::NodeHandle& nh) {
  auto* q = dynamic_cast<ros::CallbackQueue*>(nh.getCallbackQueue());
  if (q == nullptr) q = ros::getGlobalCallbackQueue();
  q->callAvailable(ros::WallDuration(0));
}

std::vector<std::string> commonParams(std::vector<std::string> extra) {
  for (const char* k : {"scenario", "set", "id", "lcm_url", "realtime", "lockstep"}) extra.emplace_back(k);
  return extra;
}

namespace {

// roscpp's own threads (TCPROS I/O, XML-RPC) are created by ros::init and the first
// NodeHandle and inherit the creating thread's policy. As SCHED_OTHER they were starved for
// > 50 ms by the SCHED_FIFO loops of the other nodes on 2 cores, delaying setpoints past the
// Safe Module's timeout. So the whole process starts at SCHED_FIFO kProcessPriority (50) when permitted (each loop
// thread then raises itself to its own priority); SWARM_TELEOP_NO_RT=1 disables it.
void processPriority() {
  if (std::getenv("SWARM_TELEOP_NO_RT") != nullptr) return;
  sched_param sp{};
  sp.sched_priority = kProcessPriority;
  (void)sched_setscheduler(0, SCHED_FIFO, &sp);  // refused: PeriodicLoop warns once, runs on
}

// At exit, on stderr beside the nodes' own summaries: the foreign LCM traffic, if any.
void printForeignTraffic(const char* name) {
  const ForeignLcmTraffic t = foreignLcmTraffic();
  if (t.count == 0) return;
  std::fprintf(stderr, "%s: %llu LCM message(s) on channels foreign to their port were dropped (last: '%s' on %s)\n",
               name, static_cast<unsigned long long>(t.count), t.last_channel.c_str(), t.last_url.c_str());
}

// One body on its own queue; exceptions become a ROS_FATAL naming `who` and exit code 2.
int runBody(const std::string& who, NodeBody body, ros::NodeHandle nh, ros::NodeHandle pnh) {
  ros::CallbackQueue queue;
  nh.setCallbackQueue(&queue);
  pnh.setCallbackQueue(&queue);
  try {
    return body(nh, pnh);
  } catch (const std::exception& e) {
    ROS_FATAL("%s: %s", who.c_str(), e.what());
    return 2;
  }
}

}  // namespace

int runNode(const char* name, NodeBody main_body, int argc, char** argv) {
  processPriority();
  ros::init(argc, argv, name);
  const int rc = runBody(ros::this_node::getName(), main_body, ros::NodeHandle(), ros::NodeHandle("~"));
  printForeignTraffic(name);
  return rc;
}

int runStack(const char* name, const std::vector<StackLayer>& layers, int argc, char** argv) {
  processPriority();
  ros::init(argc, argv, name);
  ros::NodeHandle root;  // keeps the node up while the layers start
  std::vector<int> rc(layers.size(), 0);
  std::vector<std::thread> threads;
  for (std::size_t k = 0; k < layers.size(); ++k) {
    const std::string pns = ros::names::append(ros::this_node::getNamespace(), layers[k].name);
    threads.emplace_back([&, k, pns] {
      rc[k] = runBody(pns, layers[k].body, ros::NodeHandle(), ros::NodeHandle(pns));
      if (ros::ok()) {  // a layer ended on its own: the stack is one unit, stop the others
        ROS_FATAL("%s: layer %s ended (exit %d): shutting the stack down", ros::this_node::getName().c_str(),
                  layers[k].name, rc[k]);
        ros::requestShutdown();
      }
    });
  }
  for (std::thread& t : threads) t.join();
  printForeignTraffic(name);
  for (int r : rc) {
    if (r != 0) return r;
  }
  return 0;
}

}  // namespace ros_util
}  // namespace swarm_teleop
