// Plant <-> LCM on an exact multi-rate schedule (sim_bridge.hpp).
#include "swarm_teleop/sim/lcm/sim_bridge.hpp"


#include <lcm/lcm-cpp.hpp>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <sstream>
#include <stdexcept>

#include "swarm_teleop/sim/lcm/real_time_pacer.hpp"

#include "swarm_teleop/links/lcm_link.hpp"
#include "swarm_teleop/sim/stack_faults.hpp"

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

const char* toString(HandMode mode) {
  switch (mode) {
    case HandMode::kScript: return "script";
    case HandMode::kLive: return "live";
    case HandMode::kHold: return "hold";
  }
  return "?";
}

namespace {

void requireRate(const std::string& key, double period_s, int rate_hz, const std::string& rate_key) {
  // 1 / period must be the integer rate (relative 1e-9: 1e-3 and 4e-4 are not exact doubles).
  if (!(std::fabs(period_s * rate_hz - 1.0) <= 1e-9)) {
    std::ostringstream os;
    os << key << " = " << period_s << " s does not match " << rate_key << " = " << rate_hz
       << " Hz (needs " << key << " = 1 / " << rate_key << ")";
    throw core::ParamError(os.str());
  }
}

}  // namespace

SimBridge::SimBridge(Plant& plant, links::LcmLinks& links, const SimBridgeParams& params)
    : plant_(plant), links_(links), p_(params),
      faults_(params.faults, plant.numUavs(), params.gyro_range_rps) {
  p_.validate();
  const PlantParams& pp = plant_.params();
  requireRate("plant.physics_dt_s", pp.physics_dt_s, p_.physics_hz, "rates.physics_hz");
  requireRate("device.dt_s", pp.device.dt_s, p_.master_hz, "rates.master_hz");
  const double imu_hz = pp.imu.rate_hz;
  const long imu_hz_int = std::lround(imu_hz);
  if (std::fabs(imu_hz - static_cast<double>(imu_hz_int)) > 1e-9 || imu_hz_int < 1 ||
      p_.physics_hz % imu_hz_int != 0) {
    std::ostringstream os;
    os << "imu.rate_hz = " << imu_hz << " must be an integer dividing rates.physics_hz = "
       << p_.physics_hz << " (the IMU samples the physics state)";
    throw core::ParamError(os.str());
  }
  imu_div_ = static_cast<int>(p_.physics_hz / imu_hz_int);
  base_hz_ = std::lcm(static_cast<std::int64_t>(p_.physics_hz), static_cast<std::int64_t>(p_.master_hz));
  physics_period_ = base_hz_ / p_.physics_hz;
  device_period_ = base_hz_ / p_.master_hz;

  num_uavs_ = plant_.numUavs();
  for (std::size_t i = 0; i < p_.faults.size(); ++i)
    if (p_.faults[i].uav < 1 || p_.faults[i].uav > num_uavs_)
      throw core::ParamError("faults[" + std::to_string(i) + "].uav: " + std::to_string(p_.faults[i].uav) +
                             " is not a UAV of this flight (1.." + std::to_string(num_uavs_) + ")");
  for (const FaultSpec& f : p_.faults) clock_jumps_ = clock_jumps_ || f.kind == FaultKind::kClockJump;
  if (clock_jumps_ && links_.shared())
    throw core::ParamError("faults: clock_jump needs one LCM port per UAV (a udpm:// URL): on " +
                           links_.portUrl(links::Port::kDeviceDown) + " every group hears one clock");
  rotor_.resize(static_cast<std::size_t>(num_uavs_));
  rotor_timed_out_.assign(static_cast<std::size_t>(num_uavs_), 0);
  for (int i = 0; i < num_uavs_; ++i) {
    imu_channel_.push_back(links::channelName(links::Link::kImu, i + 1));
    mocap_channel_.push_back(links::channelName(links::Link::kMocap, i + 1));
    imu_lcm_.push_back(&links_.port(links::Port::kUavImu, i + 1));  // throws when links_ serves fewer UAVs
    mocap_lcm_.push_back(&links_.port(links::Port::kUavMocap, i + 1));
    up_rx_.push_back(&links_.reader(links::Port::kUavUp, i + 1));
  }
  device_down_lcm_ = &links_.port(links::Port::kDeviceDown);
  device_up_rx_ = &links_.reader(links::Port::kDeviceUp);
  haptic_state_channel_ = links::channelName(links::Link::kHapticState);
  clock_channel_ = links::channelName(links::Link::kSimClock);
  clock_div_ = p_.clock_hz > 0 ? p_.physics_hz / p_.clock_hz : 0;
  // The device workspace, within the hand model's own target range.
  hand_limits_.max_abs_m = std::min(pp.device.half_edge_m, 0.2);
  rotor_limits_ = links::RotorLimits::from(pp.quadrotor.vehicle);

  if (links_.shared()) {
    // One instance for everything: one regex subscription for all UAVs (LCM matches every
    // message against every subscription: N exact ones would cost O(N) per message), which also
    // sees, and counts, a command on the channel of a UAV that does not exist.
    lcm::LCM* l = device_up_rx_->lcmInstance();
    lcm_rotor_sub_ = l->subscribe(links::channelRegex(links::Link::kRotorCommand), &SimBridge::onRotorCommand, this);
  } else {
    // One uplink port per UAV: each carries only its UAV's commands, by their exact channel.
    for (int i = 0; i < num_uavs_; ++i) {
      const std::string ch = links::channelName(links::Link::kRotorCommand, i + 1);
      subscribe(up_rx_[static_cast<std::size_t>(i)], ch, [this, ch](const lcm::ReceiveBuffer* rb) { onRotorCommand(rb, ch); });
    }
  }
  const std::string force_ch = links::channelName(links::Link::kHapticForce);
  const std::string hand_ch = links::channelName(links::Link::kHandTarget);
  subscribe(device_up_rx_, force_ch, [this, force_ch](const lcm::ReceiveBuffer* rb) { onHapticForce(rb, force_ch); });
  subscribe(device_up_rx_, hand_ch, [this, hand_ch](const lcm::ReceiveBuffer* rb) { onHandTarget(rb, hand_ch); });
  // Whatever else arrives on a port the simulator reads is counted and dropped.
  const auto countForeign = [this](links::LcmReader* r, std::unique_ptr<links::ForeignChannels> f) {
    r->setForeignCounter(f.get());
    foreign_.push_back(std::move(f));
  };
  if (links_.shared()) {
    countForeign(device_up_rx_, std::make_unique<links::ForeignChannels>(std::vector<std::string>{}, true));
  } else {
    countForeign(device_up_rx_, std::make_unique<links::ForeignChannels>(links::channelsOnPort(links::Port::kDeviceUp)));
    for (int i = 0; i < num_uavs_; ++i)
      countForeign(up_rx_[static_cast<std::size_t>(i)],
                   std::make_unique<links::ForeignChannels>(links::channelsOnPort(links::Port::kUavUp, i + 1)));
  }
  lockstep_clock_channel_ = links::channelName(links::Link::kLockstepClock);
  if (p_.lockstep) {
    lockstep_ = std::make_unique<LockstepCoordinator>(p_.lockstep_params);
    // Each link group's acks on its uplink port, beside its commands.
    const std::string ack_ch = links::channelName(links::Link::kLockstepAck);
    auto subscribeAcks = [this, &ack_ch](links::LcmReader* r, int group) {
      subscribe(r, ack_ch, [this, group](const lcm::ReceiveBuffer* rb) { onLockstepAck(rb, group); });
    };
    if (links_.shared()) {
      subscribeAcks(device_up_rx_, LockstepCoordinator::kSharedGroup);
    } else {
      subscribeAcks(device_up_rx_, 0);
      for (int i = 0; i < num_uavs_; ++i) subscribeAcks(up_rx_[static_cast<std::size_t>(i)], i + 1);
    }
  }
}

void SimBridge::subscribe(links::LcmReader* reader, const std::string& channel, links::LcmReader::Handler handler) {
  handlers_.push_back(std::move(handler));
  reader->subscribe(channel, &handlers_.back());
  rx_subs_.emplace_back(reader, channel);
}

SimBridge::~SimBridge() {
  if (lcm_rotor_sub_ != nullptr) device_up_rx_->lcmInstance()->unsubscribe(lcm_rotor_sub_);
  for (const auto& s : rx_subs_) s.first->unsubscribe(s.second);
  // The readers belong to links_, which outlives this: they must not count into foreign_ after it.
  for (links::LcmReader* r : up_rx_) r->setForeignCounter(nullptr);
  if (device_up_rx_ != nullptr) device_up_rx_->setForeignCounter(nullptr);
}

int SimBridge::service(int max_messages) {
  // An EINTR ends the drain early (the caller decides what a signal means).
  return links_.handleAllNonBlocking(max_messages);
}

void SimBridge::onRotorCommand(const lcm::ReceiveBuffer* rbuf, const std::string& channel) {
  ++stats_.messages_in;
  const int id = links::uavIdFromChannel(channel, links::Link::kRotorCommand);
  if (id < 1 || id > num_uavs_) {
    ++stats_.unknown_channel;
    return;
  }
  links::Inbox<links::RotorCommand>& inbox = rotor_[static_cast<std::size_t>(id - 1)];
  msg::rotor_command_t m;
  if (!links::decodeLcm(rbuf->data, rbuf->data_size, &m)) {
    inbox.countMalformed();
    ++stats_.rotor_rejected;
    stats_.last_rotor_rejection = Rejection::kMalformed;
    return;
  }
  links::RotorCommand cmd;
  const Rejection r = inbox.offer(links::fromLcm(m, id, rotor_limits_, &cmd),
                                  static_cast<std::uint64_t>(std::max<std::int64_t>(m.seq, 0)), cmd, time_s());
  if (r != Rejection::kNone) {
    ++stats_.rotor_rejected;
    stats_.last_rotor_rejection = r;
  }
}

void SimBridge::onHapticForce(const lcm::ReceiveBuffer* rbuf, const std::string& /*channel*/) {
  ++stats_.messages_in;
  msg::haptic_force_t m;
  if (!links::decodeLcm(rbuf->data, rbuf->data_size, &m)) {
    haptic_.countMalformed();
    ++stats_.force_rejected;
    stats_.last_force_rejection = Rejection::kMalformed;
    return;
  }
  links::HapticForceCommand cmd;
  const Rejection r = haptic_.offer(links::fromLcm(m, force_limits_, &cmd),
                                    static_cast<std::uint64_t>(std::max<std::int64_t>(m.seq, 0)), cmd, time_s());
  if (r != Rejection::kNone) {
    ++stats_.force_rejected;
    stats_.last_force_rejection = r;
  }
}

void SimBridge::onHandTarget(const lcm::ReceiveBuffer* rbuf, const std::string& /*channel*/) {
  ++stats_.messages_in;
  msg::hand_target_t m;
  if (!links::decodeLcm(rbuf->data, rbuf->data_size, &m)) {
    hand_.countMalformed();
    ++stats_.hand_rejected;
    stats_.last_hand_rejection = Rejection::kMalformed;
    return;
  }
  links::HandTarget t;
  const Rejection r = hand_.offer(links::fromLcm(m, hand_limits_, &t),
                                  static_cast<std::uint64_t>(std::max<std::int64_t>(m.seq, 0)), t, time_s());
  if (r != Rejection::kNone) {
    ++stats_.hand_rejected;
    stats_.last_hand_rejection = r;
  }
}

void SimBridge::updateHand(double now_s) {
  HandMode mode = HandMode::kScript;
  if (hand_.has() && hand_.value().active) {
    mode = hand_.fresh(now_s, p_.hand_timeout_s) ? HandMode::kLive : HandMode::kHold;
  }
  if (mode != hand_mode_) {
    if (mode == HandMode::kLive) ++stats_.hand_overrides;
    if (mode == HandMode::kHold) ++stats_.hand_timeouts;
    if (mode == HandMode::kScript) ++stats_.hand_releases;
    hand_mode_ = mode;
  }
  switch (mode) {
    case HandMode::kScript:
      plant_.hand().clearTargetOverride();
      break;
    case HandMode::kLive:
      // Validated on receipt (within the workspace, finite): cannot be refused here.
      plant_.hand().setTargetOverride(hand_.value().target_m);
      ++stats_.hand_live_steps;
      break;
    case HandMode::kHold:
      plant_.hand().setTargetOverride(core::Vec3::Zero());
      ++stats_.hand_hold_steps;
      break;
  }
}

double SimBridge::nextEventTime_s() const {
  return static_cast<double>(std::min(next_physics_, next_device_)) / static_cast<double>(base_hz_);
}

void SimBridge::runNextEvents() {
  beginEvents();
  finishEvents();
}

void SimBridge::beginEvents() {
  tick_ = std::min(next_physics_, next_device_);
  begun_ = true;
  begun_physics_ = next_physics_ == tick_;
  begun_device_ = next_device_ == tick_;
  if (begun_physics_) {
    if (physics_index_ % static_cast<std::uint64_t>(imu_div_) == 0) {
      for (int i = 0; i < num_uavs_; ++i) {
        wire::ImuSample smp = plant_.sampleImu(i);  // always sampled: the noise streams stay the same
        if (!faults_.imu(i, time_s(), &smp)) continue;
        if (clock_jumps_) smp.stamp_s -= 1e-9 * static_cast<double>(clockLag_ns(i));  // on the UAV's clock
        const msg::imu_t m = links::toLcm(smp, i + 1);
        if (imu_lcm_[static_cast<std::size_t>(i)]->publish(imu_channel_[static_cast<std::size_t>(i)], &m) == 0) {
          ++stats_.imu_out;
        } else {
          ++stats_.publish_errors;
        }
      }
    }
    // The clock after the samples stamped with it: a receiver that sees the clock has them.
    if (clock_div_ > 0 && physics_index_ % static_cast<std::uint64_t>(clock_div_) == 0) {
      links::SimClockSample c;
      c.sim_time_ns = links::tickTime_ns(tick_, base_hz_);
      c.seq = ++clock_seq_;
      const msg::sim_clock_t m = links::toLcm(c);
      if (device_down_lcm_->publish(clock_channel_, &m) == 0) {
        ++stats_.clock_out;
      } else {
        ++stats_.publish_errors;
      }
    }
  }
  if (lockstep_) {
    lockstep_->beginWait(eventTime_ns(), monotonicNow_ns() * 1e-9);
    publishLockstepClock(begun_device_, begun_physics_);
  }
}

void SimBridge::finishEvents() {
  if (begun_physics_) {
    physicsTick();
    next_physics_ += physics_period_;
  }
  if (begun_device_) {
    deviceTick();
    next_device_ += device_period_;
  }
}

bool SimBridge::lockstepReady() const {
  if (!lockstep_) return true;
  return lockstep_->ready(eventTime_ns(), begun_device_, begun_physics_);
}

LockstepCoordinator& SimBridge::lockstep() {
  if (!lockstep_) throw std::logic_error("SimBridge::lockstep(): lockstep is off");
  return *lockstep_;
}

const LockstepCoordinator& SimBridge::lockstep() const {
  if (!lockstep_) throw std::logic_error("SimBridge::lockstep(): lockstep is off");
  return *lockstep_;
}

void SimBridge::republishLockstepClock() {
  if (!lockstep_) return;
  if (!begun_) {
    publishLockstepClock(true, true);  // time -1: "sim_node is here", before the first event
  } else {
    publishLockstepClock(begun_device_, begun_physics_);
  }
}

void SimBridge::publishLockstepClock(bool device, bool uavs) {
  links::SimClockSample c;
  c.sim_time_ns = begun_ ? eventTime_ns() : -1;
  const auto send = [&](lcm::LCM* l, std::int64_t lag_ns = 0) {
    msg::sim_clock_t m{};
    m.sim_time_ns = c.sim_time_ns >= 0 ? c.sim_time_ns - lag_ns : c.sim_time_ns;
    m.seq = static_cast<std::int64_t>(++lockstep_seq_);
    if (l->publish(lockstep_clock_channel_, &m) == 0) {
      ++stats_.lockstep_clock_out;
    } else {
      ++stats_.publish_errors;
    }
  };
  if (links_.shared()) {
    send(device_down_lcm_);  // one instance: every participant hears every clock
    return;
  }
  // On every downlink port of the group: each participant hears it where it reads its sensors.
  if (device) send(device_down_lcm_);
  if (uavs) {
    for (int i = 0; i < num_uavs_; ++i) {
      const std::int64_t lag_ns = clock_jumps_ ? clockLag_ns(i) : 0;
      send(imu_lcm_[static_cast<std::size_t>(i)], lag_ns);
      send(mocap_lcm_[static_cast<std::size_t>(i)], lag_ns);
    }
  }
}

std::int64_t SimBridge::clockLag_ns(int uav_index) const {
  return std::llround(1e9 * sim::clockLag_s(p_.faults, uav_index + 1, 1e-9 * static_cast<double>(eventTime_ns())));
}

void SimBridge::onLockstepAck(const lcm::ReceiveBuffer* rbuf, int group) {
  ++stats_.messages_in;
  msg::lockstep_ack_t m;
  links::LockstepReport r;
  if (!links::decodeLcm(rbuf->data, rbuf->data_size, &m) || links::fromLcm(m, &r) != Rejection::kNone) {
    ++stats_.lockstep_rejected;
    return;
  }
  ++stats_.lockstep_reports;
  if (!lockstep_) return;
  if (clock_jumps_ && group >= 1 && group <= num_uavs_) {  // the group's clock -> simulated time
    const std::int64_t lag_ns = clockLag_ns(group - 1);
    if (r.clock_ns >= 0) r.clock_ns += lag_ns;
    if (r.next_due_ns >= 0) r.next_due_ns += lag_ns;
  }
  const LockstepChange change = lockstep_->onReport(r, group, monotonicNow_ns() * 1e-9);
  switch (change) {
    case LockstepChange::kJoined:
      lockstep_log_.push_back(r.name + ": joined");
      break;
    case LockstepChange::kRestarted:
      lockstep_log_.push_back(r.name + ": restarted (a new instance)");
      break;
    case LockstepChange::kLeft:
      lockstep_log_.push_back(r.name + ": left");
      break;
    case LockstepChange::kNone:
      break;
  }
  // A participant that joins while the simulation runs needs the current clock at once.
  if (begun_ && (change == LockstepChange::kJoined || change == LockstepChange::kRestarted)) republishLockstepClock();
}

std::vector<std::string> SimBridge::takeLockstepLog() {
  std::vector<std::string> out;
  out.swap(lockstep_log_);
  return out;
}

std::vector<int> SimBridge::fileDescriptors() const { return links_.receiveFileDescriptors(); }

std::uint64_t SimBridge::foreignMessages() const {
  std::uint64_t n = 0;
  for (const auto& f : foreign_) n += f->count();
  return n;
}

std::string SimBridge::lastForeignChannel() const {
  for (const auto& f : foreign_)
    if (f->count() > 0) return f->last();
  return "";
}

void SimBridge::physicsTick() {
  const double now = time_s();
  const core::Vec4 zero = core::Vec4::Zero();
  for (int i = 0; i < num_uavs_; ++i) {
    const std::size_t k = static_cast<std::size_t>(i);
    const links::Inbox<links::RotorCommand>& inbox = rotor_[k];
    if (!inbox.has()) {
      ++stats_.startup_hold_steps;  // keep the initial (hover) rotor forces
    } else if (inbox.fresh(now, p_.rotor_timeout_s)) {
      rotor_timed_out_[k] = 0;
      core::Vec4 f = inbox.value().rotor_force_N;
      faults_.rotors(i, now, &f);  // fault injection
      plant_.setRotorCommands(i, f);
    } else {
      if (!rotor_timed_out_[k]) {
        rotor_timed_out_[k] = 1;
        ++stats_.rotor_timeouts;
      }
      ++stats_.rotor_timeout_steps;
      plant_.setRotorCommands(i, zero);  // ESC watchdog: motors off
    }
  }
  plant_.stepPhysics();
  ++physics_index_;
  ++stats_.physics_steps;
  MocapSample s;
  for (int i = 0; i < num_uavs_; ++i) {
    if (!plant_.pollMocap(i, &s)) continue;
    if (!faults_.mocap(i, time_s(), &s)) continue;  // fault injection
    if (clock_jumps_) s.stamp_s -= 1e-9 * static_cast<double>(clockLag_ns(i));  // on the UAV's clock
    const msg::mocap_t m = links::toLcm(s, i + 1);
    if (mocap_lcm_[static_cast<std::size_t>(i)]->publish(mocap_channel_[static_cast<std::size_t>(i)], &m) == 0) {
      ++stats_.mocap_out;
    } else {
      ++stats_.publish_errors;
    }
  }
}

void SimBridge::deviceTick() {
  const double now = time_s();
  core::Vec3 tau = core::Vec3::Zero();
  if (haptic_.fresh(now, p_.haptic_timeout_s)) {
    haptic_timed_out_ = false;
    tau = haptic_.value().force_N;
  } else if (haptic_.has()) {
    if (!haptic_timed_out_) {
      haptic_timed_out_ = true;
      ++stats_.haptic_timeouts;
    }
    ++stats_.haptic_stale_steps;
  }
  updateHand(now);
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
  const msg::haptic_state_t m = links::toLcm(st);
  if (device_down_lcm_->publish(haptic_state_channel_, &m) == 0) {
    ++stats_.haptic_state_out;
  } else {
    ++stats_.publish_errors;
  }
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
