#include "swarm_teleop/sim/scenario_run.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

#include "swarm_teleop/core/rotation.hpp"
#include "swarm_teleop/sim/plant.hpp"
#include "swarm_teleop/sim/plant_faults.hpp"
#include "swarm_teleop/sim/run_log_writer.hpp"
#include "swarm_teleop/sim/run_schedule.hpp"
#include "swarm_teleop/sim/run_summary_accumulator.hpp"
#include "swarm_teleop/sim/stack_faults.hpp"
#include "swarm_teleop/stack/master_side.hpp"
#include "swarm_teleop/stack/team.hpp"

namespace swarm_teleop {
namespace sim {

namespace {

using core::Vec3;
using core::Vec4;
using Clock = std::chrono::steady_clock;

struct DownMsg {  // q(k) of the master, as sent
  double t_k_s;
  Vec3 q_m;
};
struct UpMsg {  // y_i(k) of one UAV
  core::UavId id;
  std::uint64_t seq;
  Vec3 xdot_ned_mps;
  Vec3 uo_ned_mps;
};

/// One UAV in the runner besides its stack (the team's, stack/team.hpp: the per-UAV stack that
/// the nodes fly, Safe Module included): its two network links to the master, and what its
/// faults need.
struct UavRun {
  UavRun(stack::UavStack& s, NetworkLink<DownMsg> down, NetworkLink<UpMsg> up, StackFaults f)
      : stack(s), downlink(std::move(down)), uplink(std::move(up)), faults(std::move(f)) {}
  stack::UavStack& stack;              // team_.uav(i)
  NetworkLink<DownMsg> downlink;
  NetworkLink<UpMsg> uplink;
  wire::ImuSample imu;                // the newest IMU sample the attitude layer received
  double imu_rx_s = -std::numeric_limits<double>::infinity();
  wire::MocapSample last_mocap;       // the newest sample delivered (where a restart begins)
  StackFaults faults;                  // this UAV's faults of the flight software's side
  double first_fault_s = std::numeric_limits<double>::infinity();  // of any kind
  bool taken_over = false;
  double takeover_s = 0.0;
  core::SafeReason takeover_reason = core::SafeReason::kNone;

  bool faulty(FaultKind k, double t) const { return faults.active(k, t); }
  /// The stack's time for simulated time t, and for a sensor stamp taken at stamp_s.
  double now(double t) { return stack.clockNow(t - faults.clockLag_s(t)); }
  double stamp(double stamp_s) const { return stack.clockStamp(stamp_s - faults.clockLag_s(stamp_s)); }
};

double seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

/// One run: the plant, the master, N UAV stacks and their links, stepped on the schedule.
class Runner {
 public:
  Runner(const Scenario& sc, const RunOptions& opt)
      : sc_(sc),
        opt_(opt),
        sched_(RunSchedule::of(sc)),
        N_(sc.numUavs()),
        plant_(sc.plant),
        stack_params_{config::vpLayerParams(sc), config::positionLayerParams(sc), config::safeLayerParams(sc),
                      config::attitudeLayerParams(sc)},
        team_(stack_params_, sc.formation, sc.formation.nominal_positions_ned_m),
        master_(sc.pspm, sc.feedback, sc.control_set, sc.sensing_set, sc.presence),
        plant_faults_(sc.faults, N_, sc.imu_limits.gyro_range_rps),
        acc_(sc, sc.pspm.E0_J),
        log_(opt.log, opt.log_rate_hz, N_) {
    if (!(opt.log_rate_hz >= 0.0 && opt.log_rate_hz <= sc.rates.physics_hz))
      throw ScenarioError("--log-rate must be in [0, " + std::to_string(sc.rates.physics_hz) + "] Hz");
    buildUavs();
    master_.start(0.0, plant_.device().q_m());
    acc_.S.min_energy_reservoir_J = master_.pspm().E_J();
    {  // the right side of (17): kappa(0) + P(0) + E(0); ybar(0) = q(0) after reset()
      const Vec3 q0 = plant_.device().q_m();
      const double P0 = 0.5 * q0.dot(sc.pspm.Kf_Npm.cwiseProduct(q0));
      acc_.S.master_bound_J = -(plant_.device().kineticEnergy_J() + P0 + master_.pspm().E_J());
    }
  }

  bool done() const { return tick_ > sched_.ticks; }
  long long ticks() const { return tick_; }
  const RunSchedule& schedule() const { return sched_; }
  Plant& plant() { return plant_; }

  /// n physics steps of base ticks (the last tick, which has no physics step, included when
  /// reached). Returns the physics steps taken.
  long long step(long long n) {
    const auto w0 = Clock::now();
    step_w0_ = w0;
    if (tick_ == 0) next_progress_ = w0 + period(opt_.progress_period_wall_s);
    const long long div = sched_.div_physics;
    long long end = std::min(tick_ + n * div, sched_.ticks + 1);
    if (end == sched_.ticks) end = sched_.ticks + 1;  // the duration reached: its tick too
    const long long physics0 = acc_.S.ticks_physics;
    while (tick_ < end) tickOnce(tick_++);
    step_wall_s_ += seconds(w0, Clock::now());
    return static_cast<long long>(acc_.S.ticks_physics - physics0);
  }

  RunSummary finishRun() {
    const RunSchedule& c = sched_;
    RunSummary S = finish();
    S.proximity_active_vp_steps = team_.proximityActiveSteps();
    S.wall_time_s = step_wall_s_;
    S.ticks_physics_shortcut = plant_.shortcutStepCount();
    S.sim_time_s = static_cast<double>(std::min(tick_, c.ticks)) / static_cast<double>(c.base_hz);
    S.uav_seconds_per_wall_second = S.wall_time_s > 0 ? N_ * S.sim_time_s / S.wall_time_s : 0.0;
    return S;
  }

  RunState state() const;
  double t_s() const { return static_cast<double>(acc_.S.ticks_physics) / sc_.rates.physics_hz; }

 private:
  /// One base tick: the loops due at it, in the header's order.
  void tickOnce(long long tick) {
    const RunSchedule& c = sched_;
    const double t = static_cast<double>(tick) / static_cast<double>(c.base_hz);
    const bool do_master = tick % c.div_master == 0, do_vp = tick % c.div_vp == 0;
    if (do_master || do_vp) timed(&acc_.S.wall_master_s, [&] { stepLinksAndMaster(t, do_master); });
    if (do_vp) timed(&acc_.S.wall_vp_s, [&] { stepVp(t); });
    if (tick % c.div_position == 0) timed(&acc_.S.wall_position_s, [&] { stepPosition(t); });
    if (tick % c.div_safe == 0) timed(&acc_.S.wall_safe_s, [&] { stepSafe(t); });
    if (tick % c.div_attitude == 0) timed(&acc_.S.wall_attitude_s, [&] { stepAttitude(t); });
    if (tick % c.div_physics == 0 && tick < c.ticks) timed(&acc_.S.wall_physics_s, [&] { stepPhysics(); });
    if (tick % c.div_figures == 0)
      timed(&acc_.S.wall_figures_s, [&] { observeFigures(t); });
    if (log_.due(tick, c.base_hz)) {
      timed(&acc_.S.wall_log_s, [&] { log_.write(t, plant_, team_, master_); });
      ++acc_.S.log_rows;
    }
    if (opt_.progress && (tick & 1023) == 0 && Clock::now() >= next_progress_) {
      progress(t, step_wall_s_ + seconds(step_w0_, Clock::now()));
      next_progress_ = Clock::now() + period(opt_.progress_period_wall_s);
    }
  }

  static Clock::duration period(double s) {
    return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
  }
  template <typename F>
  static void timed(double* wall_s, F&& f) {
    const auto w0 = Clock::now();
    f();
    *wall_s += seconds(w0, Clock::now());
  }

  void buildUavs() {
    uavs_.reserve(N_);
    vp_times_.assign(static_cast<std::size_t>(N_), 0.0);
    for (auto* v : {&sample_.x_ned_m, &sample_.vp_ned_m, &sample_.v_ned_mps, &sample_.uo_ned_mps})
      v->assign(static_cast<std::size_t>(N_), Vec3::Zero());
    const double hover_rotor_N = sc_.vehicle.hoverThrust_N() / 4.0;
    const core::AgentSets& sets = master_.sets();
    for (int i = 0; i < N_; ++i) {
      uavs_.emplace_back(team_.uav(i),
                         NetworkLink<DownMsg>(sc_.network, core::deriveSeed(sc_.seed, core::kDownlinkStream, i)),
                         NetworkLink<UpMsg>(sc_.network, core::deriveSeed(sc_.seed, core::kUplinkStream, i)),
                         StackFaults(sc_.faults, core::UavId::ofIndex(i)));
      team_.uav(i).vp.setSets(sets.inControl(core::UavId::ofIndex(i)), sets.inSensing(core::UavId::ofIndex(i)));
      plant_.setRotorCommands(i, Vec4::Constant(hover_rotor_N));
    }
    for (const FaultSpec& f : sc_.faults) {
      double& first = uavs_[f.uav.index()].first_fault_s;
      first = std::min(first, f.at_s);
    }
  }

  /// The 100 Hz figures: what the accumulator reads of the plant, the team and the master.
  void observeFigures(double t) {
    FigureSample& s = sample_;
    s.t_s = t;
    for (int i = 0; i < N_; ++i) {
      const core::RigidBodyState x = plant_.truth(i);
      s.x_ned_m[i] = x.pos_ned_m;
      s.v_ned_mps[i] = x.vel_ned_mps;
      s.vp_ned_m[i] = team_.vpPosition(i);
      s.uo_ned_mps[i] = team_.uav(i).vp.vp().state().uo_ned_mps;
    }
    s.q_m = plant_.device().q_m();
    s.qdot_mps = plant_.device().qdot_mps();
    s.f_N = plant_.handForce_N();
    s.E_J = master_.pspm().E_J();
    acc_.observe(s);
  }

  /// The outcomes at the end of the run: the accumulated figures and what every unit counted.
  RunSummary finish() {
    std::uint64_t edges = 0;  // each edge of G twice
    for (int i = 0; i < N_; ++i) {
      sample_.x_ned_m[i] = plant_.truth(i).pos_ned_m;
      edges += team_.neighbours(i).size();
    }
    acc_.finish(sample_.x_ned_m, edges / 2);
    RunSummary& S = acc_.S;
    const ContactCounts& cc = plant_.contacts();
    S.uav_uav_contacts = cc.uav_uav_events;
    S.uav_obstacle_contacts = cc.uav_obstacle_events;
    S.collisions = cc.uav_uav_events + cc.uav_obstacle_events;
    const core::Pspm& pspm = master_.pspm();
    S.pspm_passthrough = pspm.passThroughCount();
    S.pspm_modulated = pspm.modulatedCount();
    S.device_saturations = plant_.device().saturationCount();
    auto addCounts = [](NetworkLinkCounts* a, const NetworkLinkCounts& b) {
      a->sent += b.sent; a->lost += b.lost; a->reordered += b.reordered;
      a->duplicated += b.duplicated; a->delivered += b.delivered; a->outage_lost += b.outage_lost;
    };
    std::uint64_t rej = pspm.health().rejected() + master_.feedback().health().rejected() +
                        plant_.device().health().rejected() + plant_.hand().health().rejected();
    for (int i = 0; i < N_; ++i) {
      const UavRun& u = uavs_[i];
      const stack::UavStack& k = team_.uav(i);
      addCounts(&S.downlink, u.downlink.counts());
      addCounts(&S.uplink, u.uplink.counts());
      rej += k.attitude.filter().health().rejected() + k.attitude.controller().health().rejected() +
             k.position.controller().health().rejected() + k.vp.vp().health().rejected() +
             k.vp.command().health().rejected() + k.position.tracker().health().rejected() +
             plant_.quadrotor(i).health().rejected() + plant_.imu(i).health().rejected() +
             plant_.mocap(i).health().rejected();
      S.uavs.push_back(outcomeOf(u, core::UavId::ofIndex(i)));
    }
    S.rejected_inputs = rej;
    return S;
  }

  static UavOutcome outcomeOf(const UavRun& u, core::UavId id) {
    UavOutcome oc;
    oc.uav = id;
    oc.final_mode = core::toString(u.stack.safe.status().mode);
    oc.attitude_mode = core::toString(u.stack.attitude.output().mode);
    oc.max_rotor_residual_Nm = u.stack.attitude.rotorFault().maxResidual_Nm();
    oc.max_mocap_innovation_m = u.stack.safe.module().maxMocapInnovation_m();
    oc.max_attitude_error_rad = u.stack.safe.module().maxAttitudeError_rad();
    oc.blind_reason = core::toString(u.stack.safe.status().blind_reason);
    oc.taken_over = u.taken_over;
    oc.takeover_reason = core::toString(u.takeover_reason);
    oc.takeover_s = u.takeover_s;
    oc.fault_s = u.first_fault_s;
    oc.reaction_s = u.taken_over && std::isfinite(oc.fault_s) ? u.takeover_s - oc.fault_s
                                                              : std::numeric_limits<double>::quiet_NaN();
    return oc;
  }

  /// Network deliveries and the master loop (eq. (16) on the device (3)); y(k) from eq. (15).
  void stepLinksAndMaster(double t, bool do_master) {
    for (UavRun& u : uavs_) {
      const bool lost = u.faulty(FaultKind::kMasterLost, t);  // what is in flight is lost too
      u.downlink.poll(t, [&](const DownMsg& m) {
        if (!lost) u.stack.vp.observeMasterCommand(u.now(t), m.q_m);
      });
      u.uplink.poll(t, [&](const UpMsg& m) {
        if (!lost) master_.receive(t, core::HapticFeedbackSample{m.id, m.seq, m.xdot_ned_mps, m.uo_ned_mps});
      });
    }
    if (!do_master) {  // a VP tick between master ticks: a y(k) that came in is used at once
      master_.applyFeedback(t, plant_.device().q_m());
      return;
    }
    master_.observePresence(t, !plant_.hand().released(t));  // the device's presence signal
    const Vec3 tau_N = master_.step(t, plant_.device().q_m(), plant_.device().qdot_mps());
    acc_.S.master_energy_in_J += plant_.stepDevice(tau_N);
    acc_.S.min_master_energy_in_J = std::min(acc_.S.min_master_energy_in_J, acc_.S.master_energy_in_J);
    if (acc_.S.master_energy_in_J < acc_.S.master_bound_J - 1e-9) ++acc_.S.master_bound_violations;  // (17)
    acc_.S.min_energy_reservoir_J = std::min(acc_.S.min_energy_reservoir_J, master_.pspm().E_J());
    ++acc_.S.ticks_master;
  }

  /// VP layer: eq. (14), (10)-(12) and (10') for the whole team; q(k) down, y_i up.
  void stepVp(double t) {
    const Vec3 q_now = master_.command_m(t, plant_.device().q_m());  // zero while disengaged
    const core::AgentSets& sets = master_.sets();
    for (int i = 0; i < N_; ++i) {
      UavRun& u = uavs_[i];
      if (sets.inControl(core::UavId::ofIndex(i)) && !u.faulty(FaultKind::kMasterLost, t)) u.downlink.send(t, DownMsg{t, q_now});
      vp_times_[static_cast<std::size_t>(i)] = u.now(t);
    }
    team_.stepVps(vp_times_.data(), sc_.obstacles);
    acc_.S.proximity_max_pairs = std::max<std::uint64_t>(acc_.S.proximity_max_pairs, team_.lastProximityPairs());
    for (int i = 0; i < N_; ++i) {
      UavRun& u = uavs_[i];
      const stack::VpLayerOutput& o = team_.vpOutput(i);
      if (o.send_y && !u.faulty(FaultKind::kMasterLost, t))
        u.uplink.send(t, UpMsg{o.y.id, o.y.seq, o.y.vel_ned_mps, o.y.obstacle_ned_mps});
    }
    ++acc_.S.ticks_vp;
  }

  /// Position loop: mocap -> tracker -> eqs. (7)-(8); faults between it and the Safe Module.
  void stepPosition(double t) {
    for (int i = 0; i < N_; ++i) {
      UavRun& u = uavs_[i];
      const double tu = u.now(t);
      const bool dead = u.faulty(FaultKind::kPositionRestart, t);
      if (dead && u.stack.positionUp()) u.stack.stopPosition();
      if (!dead && u.faults.restartDue(t))  // a fresh process: no memory
        u.stack.restartPosition(stack_params_.position, u.last_mocap.pos_ned_m);
      MocapSample m;
      if (plant_.pollMocap(i, &m) && plant_faults_.mocap(i, t, &m)) {
        u.last_mocap = m;
        u.stack.observeMocap(tu, u.stamp(m.stamp_s), m.pos_ned_m, m.rpy_rad);
      }
      const stack::PositionLayerOutput& o = u.stack.stepPosition(tu);
      if (!o.valid) continue;
      u.faults.deliverSetpoint(t, tu, o.setpoint, &u.stack);
    }
    ++acc_.S.ticks_position;
  }

  /// Safe Module: watches the setpoints, the mocap and the IMU heartbeat; takes over.
  void stepSafe(double t) {
    for (UavRun& u : uavs_) {
      u.stack.stepSafe(u.now(t));
      const core::SafeStatus& st = u.stack.safe.status();
      if (st.taken_over && !u.taken_over) {
        u.taken_over = true;
        u.takeover_s = t;  // simulated time (the status is on the stack's clock)
        u.takeover_reason = st.takeover_reason;
      }
    }
    ++acc_.S.ticks_safe;
  }

  /// Attitude loop: IMU -> complementary filter -> eq. (9) -> mixer -> rotors (with the fallback).
  void stepAttitude(double t) {
    for (int i = 0; i < N_; ++i) {
      UavRun& u = uavs_[i];
      ImuSample imu = plant_.sampleImu(i);  // always sampled: the noise streams stay the same
      if (plant_faults_.imu(i, t, &imu) && wire::usableByAttitudeLoop(imu)) {
        u.imu = imu;
        u.imu_rx_s = t;
      }
      const double tu = u.now(t);
      const stack::AttitudeLayerOutput& o = u.stack.stepAttitude(
          tu, stack::ImuReading{t - u.imu_rx_s, u.imu.gyro_body_rps, u.imu.accel_body_mps2, u.stamp(u.imu.stamp_s)});
      Vec4 f = o.rotor_force_N;
      plant_faults_.rotors(i, t, &f);
      plant_.setRotorCommands(i, f);
      acc_.filterError(o.estimate, core::rollPitchFromRotation(plant_.trueAttitude(i)));
    }
    ++acc_.S.ticks_attitude;
  }

  void stepPhysics() {
    plant_.stepPhysics();
    ++acc_.S.ticks_physics;
    for (const ContactEvent& e : plant_.newContactEvents()) classifyContact(e);
  }
  /// Books one new contact by what it hit (summary contacts_by_kind and contact_events).
  void classifyContact(const ContactEvent& e) {
    RunSummary& S = acc_.S;
    const bool with_uav = e.tag_b == BodyTag::kUav;
    const char* what = "obstacle";
    if (with_uav) {
      const bool in_g = team_.inG(e.id_a, e.id_b);
      what = in_g ? "uav_in_g" : "uav_not_in_g";
      ++(in_g ? S.contacts_uav_uav_in_g : S.contacts_uav_uav_not_in_g);
    } else if (e.id_b >= 0 && e.id_b < static_cast<int>(sc_.obstacles.size()) &&
               sc_.obstacles[static_cast<std::size_t>(e.id_b)].kind() == core::ObstacleKind::kPlane) {
      what = "floor";
      ++S.contacts_floor;
    } else {
      ++S.contacts_obstacle;
    }
    if (S.contact_events.size() < RunSummary::kMaxContactEventsListed)
      S.contact_events.push_back({e.time_s, core::UavId::ofIndex(e.id_a), with_uav,
                                  with_uav ? core::UavId::ofIndex(e.id_b).value() : e.id_b, what});
  }

  void progress(double t, double wall_s) const {
    std::fprintf(opt_.progress, "[scenario_runner] %s: t = %7.2f / %.2f s (%3.0f %%), %.1f x real time, %.0f UAV-s/s\n",
                 sc_.name.c_str(), t, sc_.duration_s, 100.0 * t / sc_.duration_s, t / wall_s, N_ * t / wall_s);
    std::fflush(opt_.progress);
  }

  const Scenario& sc_;
  const RunOptions& opt_;
  const RunSchedule sched_;
  const int N_;
  Plant plant_;
  const stack::UavStackParams stack_params_;
  stack::Team team_;            ///< the N stacks, their exchange and the proximity term
  stack::MasterSide master_;    ///< the sets, eq. (15), PSPM and eq. (16)
  std::vector<UavRun> uavs_;    ///< per UAV: its links and faults
  std::vector<double> vp_times_;  ///< each UAV's clock at the VP tick
  PlantFaults plant_faults_;  ///< the hardware's faults; the flight software's: UavRun::faults
  RunSummaryAccumulator acc_;
  RunLogWriter log_;
  FigureSample sample_;  ///< the figure tick's values, reused
  long long tick_ = 0;   ///< the next base tick to run
  double step_wall_s_ = 0.0;  ///< wall time inside step() [s]
  Clock::time_point step_w0_, next_progress_;
};

RunState Runner::state() const {
  RunState r;
  const auto n = static_cast<std::size_t>(N_);
  r.physics_steps = acc_.S.ticks_physics;
  r.t_s = t_s();
  r.done = done();
  for (auto* v : {&r.pos_ned_m, &r.vel_ned_mps, &r.rpy_rad, &r.est_pos_ned_m, &r.est_vel_ned_mps, &r.est_rpy_rad,
                  &r.vp_pos_ned_m, &r.vp_vel_ned_mps})
    v->resize(n);
  r.obstacle_distance_m.assign(n, std::numeric_limits<double>::infinity());
  r.safe_mode.resize(n);
  r.taken_over.resize(n);
  for (int i = 0; i < N_; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const core::RigidBodyState x = plant_.truth(i);
    r.pos_ned_m[k] = x.pos_ned_m;
    r.vel_ned_mps[k] = x.vel_ned_mps;
    r.rpy_rad[k] = core::eulerFromRotation(x.R_body_to_ned);
    const stack::UavStack& u = team_.uav(i);
    const core::UavState& est = u.position.output().state;
    r.est_pos_ned_m[k] = est.pos_ned_m;
    r.est_vel_ned_mps[k] = est.vel_ned_mps;
    const core::RollPitchEstimate& rp = u.attitude.output().estimate;
    r.est_rpy_rad[k] = Vec3(rp.roll_rad, rp.pitch_rad, est.yaw_rad);
    r.vp_pos_ned_m[k] = team_.vpPosition(i);
    r.vp_vel_ned_mps[k] = u.vp.vp().state().dp_ned_mps;
    for (const core::Obstacle& o : sc_.obstacles)
      if (o.kind() != core::ObstacleKind::kPlane)
        r.obstacle_distance_m[k] = std::min(r.obstacle_distance_m[k], o.distance_m(x.pos_ned_m));
    r.safe_mode[k] = core::toString(u.safe.status().mode);
    r.taken_over[k] = uavs_[k].taken_over;
    r.takeovers += uavs_[k].taken_over;
  }
  r.min_obstacle_distance_m = std::numeric_limits<double>::infinity();
  r.min_north_m = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < n; ++k) {
    r.centroid_ned_m += r.pos_ned_m[k] / static_cast<double>(n);
    r.centroid_vel_ned_mps += r.vel_ned_mps[k] / static_cast<double>(n);
    r.min_obstacle_distance_m = std::min(r.min_obstacle_distance_m, r.obstacle_distance_m[k]);
    r.min_north_m = std::min(r.min_north_m, r.pos_ned_m[k].x());
  }
  for (const auto& e : sc_.formation.edges)
    r.max_edge_error_m = std::max(r.max_edge_error_m,
                                  std::abs((r.pos_ned_m[e.i] - r.pos_ned_m[e.j]).norm() - e.desired_m));
  r.q_m = plant_.device().q_m();
  r.qdot_mps = plant_.device().qdot_mps();
  r.tau_N = master_.force_N();
  r.hand_force_N = plant_.handForce_N();
  r.hand_target_m = plant_.hand().target_m(r.t_s);
  r.E_J = master_.pspm().E_J();
  r.uav_uav_contacts = plant_.contacts().uav_uav_events;
  r.uav_obstacle_contacts = plant_.contacts().uav_obstacle_events;
  r.separations = acc_.separationsSoFar();
  return r;
}

}  // namespace

struct ScenarioRun::Impl {
  Impl(const Scenario& scenario, const RunOptions& options) : sc(scenario), opt(options), run(sc, opt) {}
  const Scenario sc;
  const RunOptions opt;
  Runner run;
  bool finished = false;
};

ScenarioRun::ScenarioRun(const Scenario& scenario, const RunOptions& options)
    : impl_(std::make_unique<Impl>(scenario, options)) {}
ScenarioRun::~ScenarioRun() = default;

long long ScenarioRun::step(long long n_physics_steps) {
  if (impl_->finished) throw std::logic_error("ScenarioRun::step: the run is finished");
  if (n_physics_steps < 1) throw std::invalid_argument("ScenarioRun::step: n_physics_steps must be >= 1");
  return impl_->run.step(n_physics_steps);
}
void ScenarioRun::runToEnd() {
  while (!done()) step(std::numeric_limits<int>::max());
}
bool ScenarioRun::done() const { return impl_->run.done(); }
double ScenarioRun::t_s() const { return impl_->run.t_s(); }
double ScenarioRun::duration_s() const { return impl_->sc.duration_s; }
double ScenarioRun::physicsPeriod_s() const { return 1.0 / impl_->sc.rates.physics_hz; }
bool ScenarioRun::setHandTarget(const Vec3& target_m) { return impl_->run.plant().hand().setTargetOverride(target_m); }
void ScenarioRun::clearHandTarget() { impl_->run.plant().hand().clearTargetOverride(); }
RunState ScenarioRun::state() const { return impl_->run.state(); }
RunSummary ScenarioRun::finish() {
  if (impl_->finished) throw std::logic_error("ScenarioRun::finish: called twice");
  impl_->finished = true;
  return impl_->run.finishRun();
}

RunSummary runScenario(const Scenario& sc, const RunOptions& opt) {
  ScenarioRun run(sc, opt);
  run.runToEnd();
  return run.finish();
}

}  // namespace sim
}  // namespace swarm_teleop
