// Plant <-> LCM on an exact multi-rate schedule (sim_bridge.hpp).
#include "swarm_teleop/sim/lcm/sim_bridge.hpp"

#include <lcm/lcm-cpp.hpp>

#include <sstream>
#include <stdexcept>

#include "swarm_teleop/core/uav_id.hpp"
#include "swarm_teleop/links/foreign_channels.hpp"
#include "swarm_teleop/links/lcm_link.hpp"
#include "swarm_teleop/sim/lcm/bridge_traffic.hpp"

namespace swarm_teleop {
namespace sim {

namespace msg = swarm_teleop_lcm;
using core::Rejection;

void SimBridgeParams::validate() const {
  core::requireInRange("sim_node.physics_hz", physics_hz, 1000, 10000);
  core::requireInRange("sim_node.master_hz", master_hz, 100, 10000);
  core::requireAbove("sim_node.rotor_timeout_s", rotor_timeout_s, 0.0, 10.0);
  core::requireAbove("sim_node.haptic_timeout_s", haptic_timeout_s, 0.0, 10.0);
  for (std::size_t i = 0; i < faults.size(); ++i) {
    if (faults[i].kind == FaultKind::kClockJump) {
      if (!lockstep)
        throw core::ParamError("faults[" + std::to_string(i) + "].kind: clock_jump needs lockstep (--lockstep N): "
                               "on wall time the simulator does not own the nodes' clocks");
      continue;
    }
    if (!isPlantFault(faults[i].kind))
      throw core::ParamError("faults[" + std::to_string(i) + "].kind: " + toString(faults[i].kind) +
                             " is a fault of the flight software, which the simulator cannot inject; in the ROS "
                             "flight a test injects it (flight_monitor ~faults), the scenario runner injects it itself");
  }
  core::requireInRange("sim_node.clock_hz", clock_hz, 0, physics_hz);
  if (clock_hz > 0 && physics_hz % clock_hz != 0) {
    std::ostringstream os;
    os << "sim_node.clock_hz = " << clock_hz << " must divide rates.physics_hz = " << physics_hz
       << " (SIM_CLOCK is sent every physics_hz / clock_hz physics steps; 0 = off)";
    throw core::ParamError(os.str());
  }
  core::requireAbove("sim_node.hand_timeout_s", hand_timeout_s, 0.0, 10.0);
  if (lockstep) lockstep_params.validate();
}

namespace {

/// The schedule of validated params against the plant (core::ParamError naming the key).
MultiRateScheduler scheduleOf(const SimBridgeParams& p, const PlantParams& pp) {
  p.validate();
  return MultiRateScheduler(p.physics_hz, p.master_hz, p.clock_hz, pp.physics_dt_s, pp.device.dt_s, pp.imu.rate_hz);
}

}  // namespace

SimBridge::SimBridge(Plant& plant, links::LcmLinks& links, const SimBridgeParams& params)
    : plant_(plant),
      links_(links),
      p_(params),
      faults_(params.faults, plant.numUavs(), params.gyro_range_rps),
      sched_(scheduleOf(p_, plant.params())),
      num_uavs_(plant.numUavs()),
      clock_jumps_(p_.faults),
      rotor_(static_cast<std::size_t>(num_uavs_)),
      rotor_watchdog_(num_uavs_, p_.rotor_timeout_s),
      haptic_watchdog_(1, p_.haptic_timeout_s),
      rotor_limits_(links::RotorLimits::from(plant.params().quadrotor.vehicle)),
      hand_(p_.hand_timeout_s, plant.params().device.half_edge_m) {
  checkFaults();
  openPorts();
  subscribeCommands();
  if (p_.lockstep) {
    lockstep_ = std::make_unique<LockstepPublisher>(links_, num_uavs_, sched_, clock_jumps_, p_.lockstep_params);
    subscribeAcks();
  }
}

SimBridge::~SimBridge() = default;  // subs_ unsubscribes

void SimBridge::checkFaults() const {
  for (std::size_t i = 0; i < p_.faults.size(); ++i)
    if (!p_.faults[i].uav.inTeam(num_uavs_))
      throw core::ParamError("faults[" + std::to_string(i) + "].uav: " + core::to_string(p_.faults[i].uav) +
                             " is not a UAV of this flight (1.." + std::to_string(num_uavs_) + ")");
  if (clock_jumps_.any() && links_.shared())
    throw core::ParamError("faults: clock_jump needs one LCM port per UAV (a udpm:// URL): on " +
                           links_.portUrl(links::Port::kDeviceDown) + " every group hears one clock");
}

void SimBridge::openPorts() {
  for (int i = 0; i < num_uavs_; ++i) {
    const core::UavId uav = core::UavId::ofIndex(i);
    imu_channel_.push_back(links::channelName(links::Link::kImu, uav));
    mocap_channel_.push_back(links::channelName(links::Link::kMocap, uav));
    imu_lcm_.push_back(&links_.port(links::Port::kUavImu, uav));  // throws when links_ serves fewer UAVs
    mocap_lcm_.push_back(&links_.port(links::Port::kUavMocap, uav));
    up_rx_.push_back(&links_.reader(links::Port::kUavUp, uav));
  }
  device_down_lcm_ = &links_.port(links::Port::kDeviceDown);
  device_up_rx_ = &links_.reader(links::Port::kDeviceUp);
  haptic_state_channel_ = links::channelName(links::Link::kHapticState);
  clock_channel_ = links::channelName(links::Link::kSimClock);
}

void SimBridge::subscribeCommands() {
  if (links_.shared()) {
    // One instance for everything: one regex subscription for all UAVs (LCM matches every
    // message against every subscription: N exact ones would cost O(N) per message), which also
    // sees, and counts, a command on the channel of a UAV that does not exist.
    subs_.subscribeRegex(device_up_rx_->lcmInstance(), links::channelRegex(links::Link::kRotorCommand),
                         [this](const lcm::ReceiveBuffer* rb, const std::string& ch) { onRotorCommand(rb, ch); });
  } else {
    // One uplink port per UAV: each carries only its UAV's commands, by their exact channel.
    for (int i = 0; i < num_uavs_; ++i) {
      const std::string ch = links::channelName(links::Link::kRotorCommand, core::UavId::ofIndex(i));
      subs_.subscribe(up_rx_[static_cast<std::size_t>(i)], ch,
                      [this, ch](const lcm::ReceiveBuffer* rb) { onRotorCommand(rb, ch); });
    }
  }
  subs_.subscribe(device_up_rx_, links::channelName(links::Link::kHapticForce),
                  [this](const lcm::ReceiveBuffer* rb) { onHapticForce(rb); });
  subs_.subscribe(device_up_rx_, links::channelName(links::Link::kHandTarget), [this](const lcm::ReceiveBuffer* rb) {
    ++stats_.messages_in;
    hand_.receive(rb, time_s());
  });
  // Whatever else arrives on a port the simulator reads is counted and dropped.
  if (links_.shared()) {
    subs_.countForeign(device_up_rx_, std::make_unique<links::ForeignChannels>(std::vector<std::string>{}, true));
  } else {
    subs_.countForeign(device_up_rx_, std::make_unique<links::ForeignChannels>(links::channelsOnPort(links::Port::kDeviceUp)));
    for (int i = 0; i < num_uavs_; ++i)
      subs_.countForeign(up_rx_[static_cast<std::size_t>(i)],
                         std::make_unique<links::ForeignChannels>(links::channelsOnPort(links::Port::kUavUp, core::UavId::ofIndex(i))));
  }
}

void SimBridge::subscribeAcks() {
  // Each link group's acks on its uplink port, beside its commands.
  const std::string ack_ch = links::channelName(links::Link::kLockstepAck);
  auto subscribeGroup = [this, &ack_ch](links::LcmReader* r, int group) {
    subs_.subscribe(r, ack_ch, [this, group](const lcm::ReceiveBuffer* rb) {
      ++stats_.messages_in;
      lockstep_->receiveAck(rb, group);
    });
  };
  if (links_.shared()) {
    subscribeGroup(device_up_rx_, LockstepCoordinator::kSharedGroup);
  } else {
    subscribeGroup(device_up_rx_, 0);  // the device's group; a UAV's is its id
    for (int i = 0; i < num_uavs_; ++i) subscribeGroup(up_rx_[static_cast<std::size_t>(i)], core::UavId::ofIndex(i).value());
  }
}

int SimBridge::service(int max_messages) {
  // An EINTR ends the drain early (the caller decides what a signal means).
  return links_.handleAllNonBlocking(max_messages);
}

void SimBridge::onRotorCommand(const lcm::ReceiveBuffer* rbuf, const std::string& channel) {
  ++stats_.messages_in;
  const core::UavId id = links::uavIdFromChannel(channel, links::Link::kRotorCommand);
  if (!id.inTeam(num_uavs_)) {
    ++stats_.unknown_channel;
    return;
  }
  const Rejection r = takeCommand<msg::rotor_command_t>(
      rbuf, time_s(), &rotor_[id.index()],
      [&](const msg::rotor_command_t& m, links::RotorCommand* c) { return links::fromLcm(m, id, rotor_limits_, c); });
  countRejection(r, &stats_.rotor_rejected, &stats_.last_rotor_rejection);
}

void SimBridge::onHapticForce(const lcm::ReceiveBuffer* rbuf) {
  ++stats_.messages_in;
  const Rejection r = takeCommand<msg::haptic_force_t>(
      rbuf, time_s(), &haptic_,
      [&](const msg::haptic_force_t& m, links::HapticForceCommand* c) { return links::fromLcm(m, force_limits_, c); });
  countRejection(r, &stats_.force_rejected, &stats_.last_force_rejection);
}

double SimBridge::nextEventTime_s() const { return sched_.nextEventTime_s(); }

void SimBridge::runNextEvents() {
  beginEvents();
  finishEvents();
}

void SimBridge::beginEvents() {
  sched_.begin();
  if (sched_.physicsClocked()) {
    if (sched_.imuDue()) publishImu();
    // The clock after the samples stamped with it: a receiver that sees the clock has them.
    if (sched_.clockDue()) publishSimClock();
  }
  if (lockstep_) lockstep_->beginEvent();
}

void SimBridge::finishEvents() {
  if (sched_.physicsClocked()) physicsTick();
  if (sched_.deviceClocked()) deviceTick();
  sched_.finish();
}

bool SimBridge::lockstepReady() const { return !lockstep_ || lockstep_->ready(); }

LockstepCoordinator& SimBridge::lockstep() {
  if (!lockstep_) throw std::logic_error("SimBridge::lockstep(): lockstep is off");
  return lockstep_->coordinator();
}

const LockstepCoordinator& SimBridge::lockstep() const {
  if (!lockstep_) throw std::logic_error("SimBridge::lockstep(): lockstep is off");
  return lockstep_->coordinator();
}

void SimBridge::republishLockstepClock() {
  if (lockstep_) lockstep_->republish();
}

std::vector<std::string> SimBridge::takeLockstepLog() {
  return lockstep_ ? lockstep_->takeLog() : std::vector<std::string>{};
}

std::vector<int> SimBridge::fileDescriptors() const { return links_.receiveFileDescriptors(); }

std::uint64_t SimBridge::foreignMessages() const { return subs_.foreignMessages(); }

std::string SimBridge::lastForeignChannel() const { return subs_.lastForeignChannel(); }

void SimBridge::publishImu() {
  for (int i = 0; i < num_uavs_; ++i) {
    wire::ImuSample smp = plant_.sampleImu(i);  // always sampled: the noise streams stay the same
    if (!faults_.imu(i, time_s(), &smp)) continue;
    const core::UavId uav = core::UavId::ofIndex(i);
    if (clock_jumps_.any()) smp.stamp_s = clock_jumps_.onUavClock_s(uav, smp.stamp_s, eventTime_ns());
    const msg::imu_t m = links::toLcm(smp, uav);
    publishCounted(imu_lcm_[static_cast<std::size_t>(i)], imu_channel_[static_cast<std::size_t>(i)], m,
                   &stats_.imu_out, &stats_.publish_errors);
  }
}

void SimBridge::publishSimClock() {
  links::SimClockSample c;
  c.sim_time_ns = sched_.tickTime_ns();
  c.seq = ++clock_seq_;
  publishCounted(device_down_lcm_, clock_channel_, links::toLcm(c), &stats_.clock_out, &stats_.publish_errors);
}

void SimBridge::physicsTick() {
  const double now = time_s();
  const core::Vec4 zero = core::Vec4::Zero();
  for (int i = 0; i < num_uavs_; ++i) {
    const links::Inbox<links::RotorCommand>& inbox = rotor_[static_cast<std::size_t>(i)];
    switch (rotor_watchdog_.check(i, inbox, now)) {
      case WatchdogVerdict::kNoCommand:
        break;  // keep the initial (hover) rotor forces
      case WatchdogVerdict::kFresh: {
        core::Vec4 f = inbox.value().rotor_force_N;
        faults_.rotors(i, now, &f);  // fault injection
        plant_.setRotorCommands(i, f);
        break;
      }
      case WatchdogVerdict::kStale:
        plant_.setRotorCommands(i, zero);  // ESC watchdog: motors off
        break;
    }
  }
  plant_.stepPhysics();
  ++stats_.physics_steps;
  publishMocap();
}

void SimBridge::publishMocap() {
  MocapSample s;
  for (int i = 0; i < num_uavs_; ++i) {
    if (!plant_.pollMocap(i, &s)) continue;
    if (!faults_.mocap(i, time_s(), &s)) continue;  // fault injection
    const core::UavId uav = core::UavId::ofIndex(i);
    if (clock_jumps_.any()) s.stamp_s = clock_jumps_.onUavClock_s(uav, s.stamp_s, eventTime_ns());
    const msg::mocap_t m = links::toLcm(s, uav);
    publishCounted(mocap_lcm_[static_cast<std::size_t>(i)], mocap_channel_[static_cast<std::size_t>(i)], m,
                   &stats_.mocap_out, &stats_.publish_errors);
  }
}

void SimBridge::deviceTick() {
  const double now = time_s();
  core::Vec3 tau = core::Vec3::Zero();
  if (haptic_watchdog_.check(0, haptic_, now) == WatchdogVerdict::kFresh) tau = haptic_.value().force_N;
  hand_.update(now, plant_.hand());
  plant_.stepDevice(tau);
  ++stats_.device_steps;
  publishHapticState();
}

void SimBridge::publishHapticState() {
  const core::HapticDeviceModel& dev = plant_.device();
  links::HapticDeviceState st;
  st.stamp_s = dev.time_s();
  st.q_m = dev.q_m();
  st.qdot_mps = dev.qdot_mps();
  st.human_force_N = plant_.handForce_N();
  st.applied_force_N = dev.appliedTau_N();
  st.hand_on = !plant_.hand().released(dev.time_s());  // the presence input (a live target holds the handle)
  st.seq = ++haptic_seq_;
  publishCounted(device_down_lcm_, haptic_state_channel_, links::toLcm(st), &stats_.haptic_state_out,
                 &stats_.publish_errors);
}

const SimBridgeStats& SimBridge::stats() const {
  SimBridgeStats& s = stats_view_;
  s = stats_;
  const WatchdogCounts& rotor = rotor_watchdog_.counts();
  s.startup_hold_steps = rotor.no_command_steps;
  s.rotor_timeouts = rotor.trips;
  s.rotor_timeout_steps = rotor.stale_steps;
  s.haptic_timeouts = haptic_watchdog_.counts().trips;
  s.haptic_stale_steps = haptic_watchdog_.counts().stale_steps;
  const HandArbiterCounts& hand = hand_.counts();
  s.hand_rejected = hand.rejected;
  s.last_hand_rejection = hand.last_rejection;
  s.hand_overrides = hand.overrides;
  s.hand_timeouts = hand.timeouts;
  s.hand_releases = hand.releases;
  s.hand_live_steps = hand.live_steps;
  s.hand_hold_steps = hand.hold_steps;
  if (lockstep_) {
    const LockstepPublisherCounts& ls = lockstep_->counts();
    s.lockstep_clock_out = ls.clock_out;
    s.lockstep_reports = ls.reports;
    s.lockstep_rejected = ls.rejected;
    s.publish_errors += ls.publish_errors;
  }
  return s;
}

core::InputHealth SimBridge::rotorHealth() const {
  core::InputHealth h;
  for (const auto& in : rotor_) {
    const core::InputHealth& x = in.health();
    h.accepted += x.accepted;
    h.non_finite += x.non_finite;
    h.out_of_range += x.out_of_range;
    h.stale += x.stale;
    h.malformed += x.malformed;
    if (x.last != Rejection::kNone) h.last = x.last;
  }
  return h;
}

}  // namespace sim
}  // namespace swarm_teleop
