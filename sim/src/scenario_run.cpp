#include "swarm_teleop/sim/scenario_run.hpp"

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <numeric>
#include <utility>

#include <array>

#include "swarm_teleop/core/rotation.hpp"
#include "swarm_teleop/sim/flight_figures.hpp"
#include "swarm_teleop/sim/plant.hpp"
#include "swarm_teleop/sim/plant_faults.hpp"
#include "swarm_teleop/sim/stack_faults.hpp"
#include "swarm_teleop/stack/master_side.hpp"
#include "swarm_teleop/stack/team.hpp"

namespace swarm_teleop {
namespace sim {

namespace {

using core::Vec3;
using core::Vec4;
using Clock = std::chrono::steady_clock;

constexpr double kRadToDeg = 180.0 / core::kPi;

struct DownMsg {  // q(k) of the master, as sent
  double t_k_s;
  Vec3 q_m;
};
struct UpMsg {  // y_i(k) of one UAV
  int id;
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

long long gcdll(long long a, long long b) { return b == 0 ? a : gcdll(b, a % b); }

/// Appends v in the shortest %.9g-like form (std::to_chars: exact, locale-free, fast).
inline void put(std::string* s, double v) {
  char buf[32];
  if (v == 0.0) v = 0.0;  // no "-0"
  const auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, 9);
  s->push_back(',');
  s->append(buf, r.ptr);
}
inline void put3(std::string* s, const Vec3& v) {
  put(s, v.x());
  put(s, v.y());
  put(s, v.z());
}

double seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

}  // namespace

std::string logHeader(int n) {
  std::string h = "t";
  auto cols = [&](const std::string& base, int k) {
    for (int c = 0; c < k; ++c) h += "," + base + "_" + std::to_string(c);
  };
  for (const char* b : {"q", "dq", "tau", "f", "y", "ybar"}) cols(b, 3);
  h += ",E";
  for (int i = 1; i <= n; ++i) {
    const std::string id = std::to_string(i);
    for (const char* b : {"x", "v", "p", "dp", "ut", "uc", "uo", "rpy"}) cols(b + id, 3);
    cols("rpyhat" + id, 2);
  }
  for (int i = 1; i <= n; ++i) cols("up" + std::to_string(i), 3);  // the extension: u^p of (10')
  return h;
}

namespace {

/// The schedule: one integer base tick, the least common multiple of every rate, and each
/// loop's divider of it.
struct Schedule {
  long long base_hz = 1;
  long long div_physics = 1, div_master = 1, div_attitude = 1, div_safe = 1, div_vp = 1, div_position = 1,
            div_figures = 1;
  long long ticks = 0;  ///< the run's last tick

  static Schedule of(const Scenario& sc) {
    const LoopRates& r = sc.rates;
    const double safe_rate = sc.safe.rate_hz;
    if (safe_rate != std::floor(safe_rate))
      throw ScenarioError(sc.file + ": safe_module.rate_hz: the runner needs an integer rate, got " + std::to_string(safe_rate));
    const int safe_hz = static_cast<int>(safe_rate);
    Schedule s;
    for (int hz : {r.physics_hz, r.master_hz, r.attitude_hz, r.vp_hz, r.position_hz, safe_hz}) {
      s.base_hz = s.base_hz / gcdll(s.base_hz, hz) * hz;
      if (s.base_hz > 2000000)
        throw ScenarioError(sc.file + ": rates: the rates' least common multiple exceeds 2 MHz; choose rates with common factors");
    }
    s.div_physics = s.base_hz / r.physics_hz;
    s.div_master = s.base_hz / r.master_hz;
    s.div_attitude = s.base_hz / r.attitude_hz;
    s.div_safe = s.base_hz / safe_hz;
    s.div_vp = s.base_hz / r.vp_hz;
    s.div_position = s.base_hz / r.position_hz;
    s.div_figures = s.base_hz / 100;  // figures at 100 Hz whatever the log rate
    s.ticks = std::llround(sc.duration_s * static_cast<double>(s.base_hz));
    return s;
  }
};

/// Accumulates the run's figures (summary.json) from the states it is shown.
class SummaryAccumulator {
 public:
  SummaryAccumulator(const Scenario& sc, double E0_J)
      : sc_(sc),
        figures_(sc.formation, sc.obstacles, sc.vp.inter_vp.separation_distance_m, sc.report.pass_line_north_m),
        x_now_(static_cast<std::size_t>(sc.numUavs()), Vec3::Zero()),
        steady_on_(std::isfinite(sc.report.steady_from_s)) {
    S.num_uavs = sc.numUavs();
    S.min_energy_reservoir_J = E0_J;
    steady_.min_E_J = std::numeric_limits<double>::infinity();
  }

  /// The filter's estimate against the truth, once per attitude step and UAV.
  void filterError(const core::RollPitchEstimate& est, const Eigen::Vector2d& true_rp) {
    const double er = est.roll_rad - true_rp.x(), ep = est.pitch_rad - true_rp.y();
    cf_sq_ += er * er + ep * ep;
    cf_max_ = std::max({cf_max_, std::abs(er), std::abs(ep)});
    cf_n_ += 2;
  }
  /// The 100 Hz figures: distances, tracking, and Theorem 1's steady state.
  void observe(double t, const Plant& plant, const stack::Team& team, double E_J) {
    const int N = sc_.numUavs();
    for (int i = 0; i < N; ++i) x_now_[i] = plant.truth(i).pos_ned_m;
    figures_.setTime(t);
    figures_.observe(x_now_);
    if (S.all_past_line_s < 0.0 && std::isfinite(sc_.report.pass_line_north_m) &&
        std::all_of(x_now_.begin(), x_now_.end(), [&](const Vec3& x) { return x.x() > sc_.report.pass_line_north_m; }))
      S.all_past_line_s = t;
    for (int i = 0; i < N; ++i)
      S.max_tracking_error_m = std::max(S.max_tracking_error_m, (team.vpPosition(i) - x_now_[i]).norm());
    if (!steady_on_ || t < sc_.report.steady_from_s) return;
    Vec3 sx = Vec3::Zero(), so = Vec3::Zero();
    for (int i = 0; i < N; ++i) {
      const Vec3 v = plant.truth(i).vel_ned_mps;
      sx += v;
      so += team.uav(i).vp.vp().state().uo_ned_mps;
      steady_.max_speed_mps = std::max(steady_.max_speed_mps, v.norm());
    }
    steady_.q_m += plant.device().q_m();
    steady_.f_N += plant.handForce_N();
    steady_.sum_xdot_mps += sx;
    steady_.sum_uo_mps += so;
    steady_.max_qdot_mps = std::max(steady_.max_qdot_mps, plant.device().qdot_mps().norm());
    steady_.min_E_J = std::min(steady_.min_E_J, E_J);
    ++steady_n_;
  }
  /// The outcomes at the end of the run.
  RunSummary finish(const Plant& plant, const stack::Team& team, const std::vector<UavRun>& uavs,
                    const stack::MasterSide& master) {
    const core::Pspm& pspm = master.pspm();
    const core::HapticFeedbackAggregator& feedback = master.feedback();
    const int N = sc_.numUavs();
    const ContactCounts& cc = plant.contacts();
    S.uav_uav_contacts = cc.uav_uav_events;
    S.uav_obstacle_contacts = cc.uav_obstacle_events;
    S.collisions = cc.uav_uav_events + cc.uav_obstacle_events;
    for (int i = 0; i < N; ++i) x_now_[i] = plant.truth(i).pos_ned_m;
    figures_.finish(x_now_);
    S.min_interdistance_m = figures_.minInterdistance_m();
    {
      const std::uint64_t n = static_cast<std::uint64_t>(N);
      std::uint64_t edges = 0;
      for (int i = 0; i < N; ++i) edges += team.neighbours(i).size();
      S.non_g_pairs = n * (n - 1) / 2 - edges / 2;
      S.min_non_g_interdistance_m = figures_.minNonGDistance_m();
      S.non_g_approaches = figures_.nonGApproaches();
      if (S.non_g_approaches.size() > RunSummary::kMaxNonGApproachesListed)
        S.non_g_approaches.resize(RunSummary::kMaxNonGApproachesListed);
    }
    S.max_edge_distance_m = figures_.maxEdgeDistance_m();
    S.separations = figures_.separations();
    S.min_obstacle_clearance_m = figures_.minObstacleClearance_m();
    S.min_uav_altitude_m = figures_.minAltitude_m();
    S.uavs_past_line = figures_.uavsPastLine();
    S.final_max_edge_error_m = figures_.finalMaxEdgeError_m();
    S.cf_rms_error_deg = cf_n_ ? std::sqrt(cf_sq_ / cf_n_) * kRadToDeg : 0.0;
    S.cf_max_error_deg = cf_max_ * kRadToDeg;
    if (steady_on_ && steady_n_ > 0) {
      steady_.valid = true;
      steady_.from_s = sc_.report.steady_from_s;
      steady_.q_m /= steady_n_;
      steady_.f_N /= steady_n_;
      steady_.sum_xdot_mps /= steady_n_;
      steady_.sum_uo_mps /= steady_n_;
      S.steady = steady_;
    }
    S.pspm_passthrough = pspm.passThroughCount();
    S.pspm_modulated = pspm.modulatedCount();
    S.device_saturations = plant.device().saturationCount();
    auto addCounts = [](NetworkLinkCounts* a, const NetworkLinkCounts& b) {
      a->sent += b.sent; a->lost += b.lost; a->reordered += b.reordered;
      a->duplicated += b.duplicated; a->delivered += b.delivered; a->outage_lost += b.outage_lost;
    };
    std::uint64_t rej = pspm.health().rejected() + feedback.health().rejected() +
                        plant.device().health().rejected() + plant.hand().health().rejected();
    for (int i = 0; i < N; ++i) {
      const UavRun& u = uavs[i];
      const stack::UavStack& k = team.uav(i);
      addCounts(&S.downlink, u.downlink.counts());
      addCounts(&S.uplink, u.uplink.counts());
      rej += k.attitude.filter().health().rejected() + k.attitude.controller().health().rejected() +
             k.position.controller().health().rejected() + k.vp.vp().health().rejected() +
             k.vp.command().health().rejected() + k.position.tracker().health().rejected() +
             plant.quadrotor(i).health().rejected() + plant.imu(i).health().rejected() +
             plant.mocap(i).health().rejected();
      S.uavs.push_back(outcomeOf(u, i + 1));
    }
    S.rejected_inputs = rej;
    return S;
  }

  RunSummary S;  ///< the counters and wall times the steps add to directly

 private:
  static UavOutcome outcomeOf(const UavRun& u, int id) {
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

  const Scenario& sc_;
  FlightFigures figures_;
  std::vector<Vec3> x_now_;  // true positions at the figure tick
  bool steady_on_;
  long steady_n_ = 0;
  SteadyState steady_;
  double cf_sq_ = 0.0, cf_max_ = 0.0;
  std::uint64_t cf_n_ = 0;
};

/// log.csv: the contract's columns, one row per log tick.
class LogWriter {
 public:
  LogWriter(std::FILE* out, double rate_hz, int num_uavs) : out_(out), rate_hz_(rate_hz), n_(num_uavs) {
    if (!enabled()) return;
    line_.reserve(64 + static_cast<std::size_t>(n_) * 32 * 14);
    const std::string h = logHeader(n_) + "\n";
    std::fwrite(h.data(), 1, h.size(), out_);
  }
  bool enabled() const { return out_ != nullptr && rate_hz_ > 0.0; }
  /// Row k is written at tick ceil(k * base / rate).
  bool due(long long tick, long long base_hz) const {
    return enabled() && tick * rate_hz_ >= static_cast<double>(next_k_) * static_cast<double>(base_hz);
  }
  void write(double t, const Plant& plant, const stack::Team& team, const stack::MasterSide& master) {
    const core::Pspm& pspm = master.pspm();
    ++next_k_;
    line_.clear();
    {
      char buf[32];
      const auto rr = std::to_chars(buf, buf + sizeof buf, t, std::chars_format::fixed, 6);
      line_.append(buf, rr.ptr);
    }
    put3(&line_, plant.device().q_m());
    put3(&line_, plant.device().qdot_mps());
    put3(&line_, master.force_N());
    put3(&line_, plant.handForce_N());
    put3(&line_, master.lastY_m());
    put3(&line_, pspm.ybar_m());
    put(&line_, pspm.E_J());
    for (int i = 0; i < n_; ++i) {
      const core::RigidBodyState x = plant.truth(i);
      const stack::UavStack& k = team.uav(i);
      const core::VpState& v = k.vp.vp().state();
      put3(&line_, x.pos_ned_m);
      put3(&line_, x.vel_ned_mps);
      put3(&line_, v.p_ned_m);
      put3(&line_, v.dp_ned_mps);
      put3(&line_, v.ut_ned_mps);
      put3(&line_, v.uc_ned_mps);
      put3(&line_, v.uo_ned_mps);
      put3(&line_, core::eulerFromRotation(x.R_body_to_ned));
      put(&line_, k.attitude.output().estimate.roll_rad);
      put(&line_, k.attitude.output().estimate.pitch_rad);
    }
    for (int i = 0; i < n_; ++i) put3(&line_, team.uav(i).vp.vp().state().up_ned_mps);  // the extension
    line_.push_back('\n');
    std::fwrite(line_.data(), 1, line_.size(), out_);
  }

 private:
  std::FILE* out_;
  double rate_hz_;
  int n_;
  long long next_k_ = 0;
  std::string line_;
};

/// One run: the plant, the master, N UAV stacks and their links, stepped on the schedule.
class ScenarioRun {
 public:
  ScenarioRun(const Scenario& sc, const RunOptions& opt)
      : sc_(sc),
        opt_(opt),
        sched_(Schedule::of(sc)),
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

  RunSummary run() {
    const auto wall0 = Clock::now();
    auto next_progress = wall0 + period(opt_.progress_period_wall_s);
    const Schedule& c = sched_;
    for (long long tick = 0; tick <= c.ticks; ++tick) {
      const double t = static_cast<double>(tick) / static_cast<double>(c.base_hz);
      const bool do_master = tick % c.div_master == 0, do_vp = tick % c.div_vp == 0;
      if (do_master || do_vp) timed(&acc_.S.wall_master_s, [&] { stepLinksAndMaster(t, do_master); });
      if (do_vp) timed(&acc_.S.wall_vp_s, [&] { stepVp(t); });
      if (tick % c.div_position == 0) timed(&acc_.S.wall_position_s, [&] { stepPosition(t); });
      if (tick % c.div_safe == 0) timed(&acc_.S.wall_safe_s, [&] { stepSafe(t); });
      if (tick % c.div_attitude == 0) timed(&acc_.S.wall_attitude_s, [&] { stepAttitude(t); });
      if (tick % c.div_physics == 0 && tick < c.ticks) timed(&acc_.S.wall_physics_s, [&] { stepPhysics(); });
      if (tick % c.div_figures == 0)
        timed(&acc_.S.wall_figures_s, [&] { acc_.observe(t, plant_, team_, master_.pspm().E_J()); });
      if (log_.due(tick, c.base_hz)) {
        timed(&acc_.S.wall_log_s, [&] { log_.write(t, plant_, team_, master_); });
        ++acc_.S.log_rows;
      }
      if (opt_.progress && (tick & 1023) == 0 && Clock::now() >= next_progress) {
        progress(t, seconds(wall0, Clock::now()));
        next_progress = Clock::now() + period(opt_.progress_period_wall_s);
      }
    }
    RunSummary S = acc_.finish(plant_, team_, uavs_, master_);
    S.proximity_active_vp_steps = team_.proximityActiveSteps();
    S.wall_time_s = seconds(wall0, Clock::now());
    S.ticks_physics_shortcut = plant_.shortcutStepCount();
    S.sim_time_s = static_cast<double>(c.ticks) / static_cast<double>(c.base_hz);
    S.uav_seconds_per_wall_second = S.wall_time_s > 0 ? N_ * S.sim_time_s / S.wall_time_s : 0.0;
    return S;
  }

 private:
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
    const double hover_rotor_N = sc_.vehicle.hoverThrust_N() / 4.0;
    const core::AgentSets& sets = master_.sets();
    for (int i = 0; i < N_; ++i) {
      uavs_.emplace_back(team_.uav(i),
                         NetworkLink<DownMsg>(sc_.network, core::deriveSeed(sc_.seed, core::kDownlinkStream, i)),
                         NetworkLink<UpMsg>(sc_.network, core::deriveSeed(sc_.seed, core::kUplinkStream, i)),
                         StackFaults(sc_.faults, i + 1));
      team_.uav(i).vp.setSets(sets.inControl(i + 1), sets.inSensing(i + 1));
      plant_.setRotorCommands(i, Vec4::Constant(hover_rotor_N));
    }
    for (const FaultSpec& f : sc_.faults) {
      double& first = uavs_[f.uav - 1].first_fault_s;
      first = std::min(first, f.at_s);
    }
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
      if (sets.inControl(i + 1) && !u.faulty(FaultKind::kMasterLost, t)) u.downlink.send(t, DownMsg{t, q_now});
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
      S.contact_events.push_back({e.time_s, e.id_a + 1, with_uav, with_uav ? e.id_b + 1 : e.id_b, what});
  }

  void progress(double t, double wall_s) const {
    std::fprintf(opt_.progress, "[scenario_runner] %s: t = %7.2f / %.2f s (%3.0f %%), %.1f x real time, %.0f UAV-s/s\n",
                 sc_.name.c_str(), t, sc_.duration_s, 100.0 * t / sc_.duration_s, t / wall_s, N_ * t / wall_s);
    std::fflush(opt_.progress);
  }

  const Scenario& sc_;
  const RunOptions& opt_;
  const Schedule sched_;
  const int N_;
  Plant plant_;
  const stack::UavStackParams stack_params_;
  stack::Team team_;            ///< the N stacks, their exchange and the proximity term
  stack::MasterSide master_;    ///< the sets, eq. (15), PSPM and eq. (16)
  std::vector<UavRun> uavs_;    ///< per UAV: its links and faults
  std::vector<double> vp_times_;  ///< each UAV's clock at the VP tick
  PlantFaults plant_faults_;  ///< the hardware's faults; the flight software's: UavRun::faults
  SummaryAccumulator acc_;
  LogWriter log_;
};

}  // namespace

RunSummary runScenario(const Scenario& sc, const RunOptions& opt) { return ScenarioRun(sc, opt).run(); }

}  // namespace sim
}  // namespace swarm_teleop
