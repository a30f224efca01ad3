// The simulator's side of the hardware links: runs a sim::Plant on an exact multi-rate schedule
// and speaks only LCM (what sim_node does, minus the command line and the wall clock).
//
// Schedule: one integer base tick of lcm(physics_hz, master_hz) Hz (5 kHz for 1000 / 2500), so
// that every loop is exact. An event (the physics and/or device ticks due at one base tick) has
// two halves: beginEvents() publishes what is sensed at its time t (the IMU samples, SIM_CLOCK,
// and with lockstep LOCKSTEP_CLOCK(t)), finishEvents() applies the newest commands and steps the
// world to the next event. Without lockstep, runNextEvents() runs both at once. With lockstep
// (SimBridgeParams::lockstep, docs/realtime.md) the caller waits in between until
// lockstepReady(): every participant clocked at t has done its work for t (lockstep_coordinator.hpp).
// Each physics tick (time t = plant.time_s()):
//   0. (begin) every physics_hz / imu_hz ticks: plant.sampleImu(i) -> UAV{i}_IMU (stamp t); then
//      SIM_CLOCK and LOCKSTEP_CLOCK(t) on every UAV link;
//   1. (finish) rotors: per UAV, the newest valid UAV{i}_ROTOR_CMD is applied (setRotorCommands);
//      - before the UAV's first command: the plant's initial rotor forces are kept (the vehicle
//        is handed over hovering, so that controllers may start after the simulator);
//      - a command older than rotor_timeout_s (simulation time since its receipt; default 0.1 s):
//        the rotors are commanded to ZERO, which is what a real ESC watchdog does on a lost
//        command link (the motors stop; with no ground in the world the UAV falls). Counted per
//        trip (rotorTimeouts) and per UAV-step (rotorTimeoutSteps). Commands resume the rotors.
//   2. plant.stepPhysics() (t -> t + dt);
//   3. per UAV, a mocap sample due by t + dt -> UAV{i}_MOCAP (utime = its sampling time), i.e.
//      before the next event's clock.
// Each device tick (rates.master_hz): (begin) LOCKSTEP_CLOCK(t) on the device link (the device
// state of time t was published by the previous tick; there is none of time 0);
// (finish) the newest valid HAPTIC_FORCE is applied when it is at most
// haptic_timeout_s old (default 0.05 s), else zero force (counted in hapticStaleSteps once a
// command has been seen); the hand's target is chosen (below); plant.stepDevice(tau); then
// HAPTIC_STATE (after the step).
//
// Clock: every clock_div = physics_hz / clock_hz physics ticks (clock_hz 0 = never), in the
// tick's begin half (after its IMU samples, which carry the same time), SIM_CLOCK on
// links.device() with sim_time_ns = tickTime_ns(tick, base_hz) = the tick's exact simulation
// time and seq 1, 2, ... So over the ticks t = 0, dt, ..., (n-1) dt there are ceil(n / clock_div)
// messages with times 0, clock_div dt, 2 clock_div dt, ...
//
// The hand (HAND_TARGET on links.device(), hand_target_t): HandMode kScript / kLive / kHold,
// decided each device tick by the hand arbiter (hand_arbiter.hpp), with hand_timeout_s (default
// 0.5 s of simulation time); rejected targets are counted (hand_rejected,
// handInbox().health()), never applied.
//
// Links (lcm_link.hpp, LcmLinks): UAV i's IMU and mocap are published on its two downlink ports
// and its rotor commands received on its uplink port (the exact channel UAV{i}_ROTOR_CMD); the
// device's HAPTIC_STATE and SIM_CLOCK go out on the device downlink, HAPTIC_FORCE and HAND_TARGET
// come in on the device uplink. sim_node reads only the uplinks, each through its port's
// links::LcmReader (on udpm://, the socket read directly, no LCM receive thread). When one
// instance serves every link (memq://, LcmLinks(lcm)) one regex subscription covers all UAVs, as
// every message is matched against every subscription of an instance (N exact ones would cost
// O(N) per message).
//
// Receiving: service() drains every link without blocking; the handlers only decode,
// validate (lcm_conversions.hpp) and store the newest value in an Inbox stamped with the current
// simulation time. Messages with a wrong uav_id, NaN/Inf, out-of-range values, a bad encoding or
// an old seq are rejected and counted, never applied. A rotor command on the channel of a UAV
// that does not exist is counted in unknown_channel (only seen on a shared instance: with one
// port per UAV such a command never reaches the bridge, as on the real wires).
//
// Consistency with the plant is checked at construction (core::ParamError naming the key):
// physics_hz == 1 / plant.physics_dt_s, imu.rate_hz an integer dividing physics_hz,
// master_hz == 1 / device.dt_s.
//
// SimBridge composes its units: the schedule (multi_rate_scheduler.hpp), the rotor and haptic
// watchdogs (command_watchdogs.hpp), the hand arbiter (hand_arbiter.hpp), the lockstep side
// (lockstep_publisher.hpp, with the clock_jump faults of clock_jumps.hpp) and the LCM
// subscriptions (bridge_subscriptions.hpp); it publishes the sensors and counts.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "swarm_teleop/core/common.hpp"
#include "swarm_teleop/links/lcm_link.hpp"
#include "swarm_teleop/links/lcm_conversions.hpp"
#include "swarm_teleop/links/lcm_reader.hpp"
#include "swarm_teleop/sim/clock_jumps.hpp"
#include "swarm_teleop/sim/lcm/bridge_subscriptions.hpp"
#include "swarm_teleop/sim/lcm/command_watchdogs.hpp"
#include "swarm_teleop/sim/lcm/hand_arbiter.hpp"
#include "swarm_teleop/sim/lcm/lockstep_coordinator.hpp"
#include "swarm_teleop/sim/lcm/lockstep_publisher.hpp"
#include "swarm_teleop/sim/lcm/multi_rate_scheduler.hpp"
#include "swarm_teleop/sim/plant.hpp"
#include "swarm_teleop/sim/plant_faults.hpp"

namespace swarm_teleop {
namespace sim {

struct SimBridgeParams {
  /// Physics rate [Hz], [1000, 10000]; must equal 1 / plant.physics_dt_s (rates.physics_hz).
  int physics_hz = 1000;
  /// Device servo rate [Hz], [100, 10000]; must equal 1 / device.dt_s (rates.master_hz).
  int master_hz = 2500;
  /// Rotor command watchdog [s, simulation time], (0, 10]. Default 0.1.
  double rotor_timeout_s = 0.1;
  /// Haptic force staleness [s, simulation time], (0, 10]. Default 0.05.
  double haptic_timeout_s = 0.05;
  /// Fault injection: the hardware's faults (PlantFaults: the mocap, IMU and rotor kinds of the
  /// scenario key `faults`), on simulation time. A frozen mocap keeps its new seq and stamps.
  /// With lockstep and one port per UAV, also clock_jump: from at_s on, UAV uav's group is sent
  /// a lockstep clock magnitude [s] behind simulated time (its on-board clock stepped back), and
  /// its sensor stamps are on that clock; its acks are mapped back (clockLag_ns).
  std::vector<FaultSpec> faults;
  /// The gyro's full scale [rad/s], for imu_saturation (the system's sensors.imu range).
  double gyro_range_rps = 300.0 * core::kPi / 180.0;
  /// SIM_CLOCK rate [Hz], [0, physics_hz]: 0 = off, else an integer dividing physics_hz.
  /// Default 1000 (every physics step at the default 1 kHz).
  int clock_hz = 1000;
  /// HAND_TARGET staleness [s, simulation time], (0, 10]. Default 0.5.
  double hand_timeout_s = 0.5;
  /// Lockstep simulated time (lockstep_coordinator.hpp): subscribe LOCKSTEP_ACK on every link,
  /// publish LOCKSTEP_CLOCK in beginEvents(). Off: the wall-clock (or paced) simulator.
  bool lockstep = false;
  LockstepParams lockstep_params;
  /// Throws core::ParamError naming the key ("sim_node.<field>").
  void validate() const;
};

struct SimBridgeStats {
  std::uint64_t physics_steps = 0;
  std::uint64_t device_steps = 0;
  std::uint64_t imu_out = 0;
  std::uint64_t mocap_out = 0;
  std::uint64_t haptic_state_out = 0;
  std::uint64_t publish_errors = 0;
  std::uint64_t messages_in = 0;          ///< every message handled on a subscribed channel
  std::uint64_t unknown_channel = 0;      ///< rotor command for a UAV id outside 1..N
  std::uint64_t rotor_rejected = 0;       ///< rotor commands rejected (all UAVs, all reasons)
  std::uint64_t force_rejected = 0;       ///< HAPTIC_FORCE commands rejected
  core::Rejection last_rotor_rejection = core::Rejection::kNone;
  core::Rejection last_force_rejection = core::Rejection::kNone;
  std::uint64_t startup_hold_steps = 0;   ///< UAV-steps before the UAV's first command
  std::uint64_t rotor_timeouts = 0;       ///< watchdog trips (fresh -> stale), all UAVs
  std::uint64_t rotor_timeout_steps = 0;  ///< UAV-steps with rotors at zero by the watchdog
  std::uint64_t haptic_timeouts = 0;      ///< HAPTIC_FORCE trips (fresh -> stale)
  std::uint64_t haptic_stale_steps = 0;   ///< device steps at zero force after a command was seen
  std::uint64_t clock_out = 0;            ///< SIM_CLOCK messages published
  std::uint64_t hand_rejected = 0;        ///< HAND_TARGET messages rejected (all reasons)
  core::Rejection last_hand_rejection = core::Rejection::kNone;
  std::uint64_t hand_overrides = 0;       ///< entries into HandMode::kLive (the script overridden)
  std::uint64_t hand_timeouts = 0;        ///< kLive -> kHold (HAND_TARGET went stale)
  std::uint64_t hand_releases = 0;        ///< kLive / kHold -> kScript (active = 0 received)
  std::uint64_t hand_live_steps = 0;      ///< device steps in kLive
  std::uint64_t hand_hold_steps = 0;      ///< device steps in kHold
  std::uint64_t lockstep_clock_out = 0;   ///< LOCKSTEP_CLOCK messages published (all links)
  std::uint64_t lockstep_reports = 0;     ///< LOCKSTEP_ACK messages accepted
  std::uint64_t lockstep_rejected = 0;    ///< LOCKSTEP_ACK messages rejected (bad encoding / values)
};

class SimBridge {
 public:
  /// Subscribes UAV{i}_ROTOR_CMD on links.uav(i) for i = 1..plant.numUavs(), HAPTIC_FORCE and
  /// HAND_TARGET on links.device() (instances must be good). `plant` and `links` must outlive the bridge.
  /// Throws core::ParamError on an inconsistent schedule, std::out_of_range when `links` serves
  /// fewer UAVs than the plant has.
  SimBridge(Plant& plant, links::LcmLinks& links, const SimBridgeParams& params);
  ~SimBridge();  ///< unsubscribes
  SimBridge(const SimBridge&) = delete;
  SimBridge& operator=(const SimBridge&) = delete;

  /// Dispatches every message already received on every link, without blocking (at most
  /// max_messages; an EINTR ends it early with the count so far).
  /// Returns the number handled, or -1 on an LCM error.
  int service(int max_messages = 100000);

  /// Simulation time of the next event [s] (the wall deadline of runNextEvents()).
  double nextEventTime_s() const;
  /// Runs every event (physics and/or device tick) due at nextEventTime_s(): beginEvents() then
  /// finishEvents().
  void runNextEvents();
  /// The first half of the next event: time_s() becomes its time t; the sensors of t and the
  /// clocks are published (header comment). Call finishEvents() before the next beginEvents().
  void beginEvents();
  /// The second half: the newest commands applied, the world stepped past t.
  void finishEvents();
  /// With lockstep: true when every participant clocked at the begun event is done with it.
  /// Always true without lockstep.
  bool lockstepReady() const;
  /// Publishes the begun event's LOCKSTEP_CLOCK again (a participant that joined since, or a
  /// lost datagram; participants that are done re-ack it). Also before the first event: the
  /// participants then see a clock -1 that does nothing but tells them that sim_node is there.
  void republishLockstepClock();
  /// The lockstep bookkeeping (lockstep only; throws std::logic_error otherwise).
  LockstepCoordinator& lockstep();
  const LockstepCoordinator& lockstep() const;
  /// Whether the begun event clocks the device group / the UAV groups.
  bool deviceClocked() const { return sched_.deviceClocked(); }
  bool uavsClocked() const { return sched_.physicsClocked(); }
  /// The begun event's time [ns] (-1 before the first).
  std::int64_t eventTime_ns() const { return sched_.eventTime_ns(); }
  /// The lockstep changes since the last call (joins, restarts, leaves), as "name: what" lines,
  /// for the caller's log.
  std::vector<std::string> takeLockstepLog();
  /// getFileno() of every distinct LCM instance, for poll() while waiting.
  std::vector<int> fileDescriptors() const;
  /// Simulation time reached [s] (the last event's time; 0 at start).
  double time_s() const { return sched_.time_s(); }

  /// Base tick rate [Hz] = lcm(physics_hz, master_hz).
  std::int64_t baseHz() const { return sched_.baseHz(); }
  int imuDivider() const { return sched_.imuDivider(); }
  /// Physics ticks per SIM_CLOCK message (0 = off).
  int clockDivider() const { return sched_.clockDivider(); }

  /// The counters of the bridge and of its units (the reference is valid until the next call).
  const SimBridgeStats& stats() const;
  /// Messages received on a channel that is not one of its port's (links/foreign_channels.hpp),
  /// dropped, and the last such channel ("" before the first).
  std::uint64_t foreignMessages() const;
  std::string lastForeignChannel() const;
  const links::Inbox<links::RotorCommand>& rotorInbox(int i) const { return rotor_[static_cast<std::size_t>(i)]; }
  const links::Inbox<links::HapticForceCommand>& hapticInbox() const { return haptic_; }
  const links::Inbox<links::HandTarget>& handInbox() const { return hand_.inbox(); }
  /// The hand's mode in the last device tick.
  HandMode handMode() const { return hand_.mode(); }
  /// True while UAV i's rotors are stopped by the watchdog (0-based i).
  bool rotorTimedOut(int i) const { return rotor_watchdog_.timedOut(i); }
  /// Sum of the rotor inboxes' health over all UAVs.
  core::InputHealth rotorHealth() const;
  const SimBridgeParams& params() const { return p_; }

 private:
  /// The constructor's parts: the fault specs against the flight, the ports, the subscriptions.
  void checkFaults() const;
  void openPorts();
  void subscribeCommands();
  void subscribeAcks();
  void physicsTick();
  void deviceTick();
  void publishImu();
  void publishSimClock();
  void publishMocap();
  void publishHapticState();
  void onRotorCommand(const lcm::ReceiveBuffer* rbuf, const std::string& channel);
  void onHapticForce(const lcm::ReceiveBuffer* rbuf);

  Plant& plant_;
  links::LcmLinks& links_;
  SimBridgeParams p_;
  PlantFaults faults_;  // fault injection
  MultiRateScheduler sched_;
  int num_uavs_ = 0;
  ClockJumps clock_jumps_;  // clock_jump faults (lockstep only)
  // links_.port(...), cached for the publishing hot path, and links_.reader(...) of the ports
  // read; by UavId::index().
  std::vector<lcm::LCM*> imu_lcm_, mocap_lcm_;
  std::vector<links::LcmReader*> up_rx_;
  lcm::LCM* device_down_lcm_ = nullptr;
  links::LcmReader* device_up_rx_ = nullptr;
  std::uint64_t clock_seq_ = 0, haptic_seq_ = 0;
  std::string clock_channel_;
  std::vector<std::string> imu_channel_, mocap_channel_;
  std::string haptic_state_channel_;

  std::vector<links::Inbox<links::RotorCommand>> rotor_;
  CommandWatchdogs rotor_watchdog_;   // one stream per UAV
  links::Inbox<links::HapticForceCommand> haptic_;
  CommandWatchdogs haptic_watchdog_;  // one stream
  links::RotorLimits rotor_limits_;
  links::HapticForceLimits force_limits_;
  HandArbiter hand_;
  std::unique_ptr<LockstepPublisher> lockstep_;  // with lockstep only
  BridgeSubscriptions subs_;
  SimBridgeStats stats_;               // the bridge's own counters
  mutable SimBridgeStats stats_view_;  // stats_ and the units' counters (stats())
};

}  // namespace sim
}  // namespace swarm_teleop
