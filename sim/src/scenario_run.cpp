#include "swarm_teleop/sim/scenario_run.hpp"

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <numeric>

#include <array>

#include "swarm_teleop/core/agent_sets.hpp"
#include "swarm_teleop/core/haptic_feedback.hpp"
#include "swarm_teleop/core/pspm.hpp"
#include "swarm_teleop/core/rotation.hpp"
#include "swarm_teleop/sim/flight_figures.hpp"
#include "swarm_teleop/sim/plant.hpp"
#include "swarm_teleop/stack/uav_stack.hpp"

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

/// One UAV in the runner: the per-UAV stack that the nodes fly (stack/uav_stack.hpp, Safe Module
/// included), its two network links to the master, and what its faults need.
struct UavRun {
  stack::UavStack stack;
  NetworkLink<DownMsg> downlink;
  NetworkLink<UpMsg> uplink;
  std::vector<int> neighbour_ids;      // 0-based
  links::ImuSample imu;                // the newest IMU sample the attitude layer received
  double imu_rx_s = -std::numeric_limits<double>::infinity();
  links::MocapSample last_mocap;       // the pose a mocap_freeze repeats
  bool have_mocap = false;
  /// Onset of each fault kind [s] (+inf: none), indexed by FaultKind.
  std::array<double, 5> fault_at{};
  bool taken_over = false;
  double takeover_s = 0.0;
  core::SafeReason takeover_reason = core::SafeReason::kNone;
  bool faulty(FaultKind k, double t) const { return t >= fault_at[static_cast<int>(k)]; }
  double firstFault_s() const { return *std::min_element(fault_at.begin(), fault_at.end()); }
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
  return h;
}

RunSummary runScenario(const Scenario& sc, const RunOptions& opt) {
  const LoopRates& r = sc.rates;
  // ---- the schedule: one integer base tick, the LCM of every rate.
  long long base = 1;
  const double safe_rate = sc.safe.rate_hz;
  if (safe_rate != std::floor(safe_rate))
    throw ScenarioError(sc.file + ": safe_module.rate_hz: the runner needs an integer rate, got " + std::to_string(safe_rate));
  const int safe_rate_hz = static_cast<int>(safe_rate);
  for (int hz : {r.physics_hz, r.master_hz, r.attitude_hz, r.vp_hz, r.position_hz, safe_rate_hz}) {
    base = base / gcdll(base, hz) * hz;
    if (base > 2000000) throw ScenarioError(sc.file + ": rates: the rates' least common multiple exceeds 2 MHz; choose rates with common factors");
  }
  const long long div_phys = base / r.physics_hz, div_master = base / r.master_hz,
                  div_att = base / r.attitude_hz, div_vp = base / r.vp_hz, div_pos = base / r.position_hz,
                  div_safe = base / safe_rate_hz;
  if (!(opt.log_rate_hz >= 0.0 && opt.log_rate_hz <= r.physics_hz))
    throw ScenarioError("--log-rate must be in [0, " + std::to_string(r.physics_hz) + "] Hz");
  const int N = sc.formation.num_agents;

  Plant plant(sc.plant);
  core::AgentSets sets(N);
  sets.setControlSet(sc.control_set);
  sets.setSensingSet(sc.sensing_set);

  const stack::UavStackParams stack_params{config::vpLayerParams(sc), config::positionLayerParams(sc),
                                            config::safeLayerParams(sc), config::attitudeLayerParams(sc)};
  const auto nbr = sc.formation.neighbourLists();
  std::vector<UavRun> uavs;
  uavs.reserve(N);
  const double hover_rotor_N = sc.vehicle.hoverThrust_N() / 4.0;
  for (int i = 0; i < N; ++i) {
    std::vector<core::NeighbourSpec> ns;
    std::vector<Vec3> ns_start;
    std::vector<int> ids;
    for (const auto& n : nbr[i]) {
      ns.push_back({n.j, n.desired_m});
      ns_start.push_back(sc.startPosition_ned_m(n.j + 1));
      ids.push_back(n.j);
    }
    uavs.push_back(UavRun{stack::UavStack(stack_params, i, sc.startPosition_ned_m(i + 1), ns, ns_start),
                          NetworkLink<DownMsg>(sc.network, core::deriveSeed(sc.seed, core::kDownlinkStream, i)),
                          NetworkLink<UpMsg>(sc.network, core::deriveSeed(sc.seed, core::kUplinkStream, i)),
                          ids, {}, -std::numeric_limits<double>::infinity(), {}, false, {}, false, 0.0,
                          core::SafeReason::kNone});
    UavRun& u = uavs.back();
    u.fault_at.fill(std::numeric_limits<double>::infinity());
    u.stack.vp.setSets(sets.inControl(i + 1), sets.inSensing(i + 1));
    plant.setRotorCommands(i, Vec4::Constant(hover_rotor_N));
  }
  for (const FaultSpec& f : sc.faults) {
    double& at = uavs[f.uav - 1].fault_at[static_cast<int>(f.kind)];
    at = std::min(at, f.at_s);
  }

  core::Pspm pspm(sc.pspm);
  pspm.reset(0.0, plant.device().q_m());
  core::HapticFeedbackAggregator feedback(sc.feedback);
  Vec3 tau_N = Vec3::Zero(), y_last = Vec3::Zero();

  // ---- figures
  RunSummary S;
  S.num_uavs = N;
  S.min_energy_reservoir_J = pspm.E_J();
  double cf_sq = 0.0, cf_max = 0.0;
  std::uint64_t cf_n = 0;
  FlightFigures figures(sc.formation, sc.obstacles, sc.vp.inter_vp.separation_distance_m,
                        sc.report.pass_line_north_m);
  std::vector<Vec3> x_now(N, Vec3::Zero());  // true positions at the figure tick
  const bool steady_on = std::isfinite(sc.report.steady_from_s);
  long steady_n = 0;
  SteadyState st;
  st.min_E_J = std::numeric_limits<double>::infinity();

  const long long ticks = std::llround(sc.duration_s * static_cast<double>(base));
  const bool logging = opt.log != nullptr && opt.log_rate_hz > 0.0;
  long long next_log_k = 0;  // log row k at tick ceil(k * base / rate)
  std::string line;
  line.reserve(64 + static_cast<std::size_t>(N) * 29 * 14);
  if (logging) {
    const std::string h = logHeader(N) + "\n";
    std::fwrite(h.data(), 1, h.size(), opt.log);
  }
  const long long figures_div = base / 100;  // figures at 100 Hz whatever the log rate

  const auto wall0 = Clock::now();
  auto next_progress = wall0 + std::chrono::duration_cast<Clock::duration>(
                                   std::chrono::duration<double>(opt.progress_period_wall_s));
  for (long long tick = 0; tick <= ticks; ++tick) {
    const double t = static_cast<double>(tick) / static_cast<double>(base);
    const bool do_master = tick % div_master == 0, do_vp = tick % div_vp == 0,
               do_pos = tick % div_pos == 0, do_att = tick % div_att == 0, do_safe = tick % div_safe == 0,
               do_phys = tick % div_phys == 0 && tick < ticks;

    // ---- network deliveries and the master loop (eq. (16) on the device (3)).
    if (do_master || do_vp) {
      const auto w0 = Clock::now();
      for (int i = 0; i < N; ++i) {
        UavRun& u = uavs[i];
        u.downlink.poll(t, [&](const DownMsg& m) { u.stack.vp.observeMasterCommand(t, m.q_m); });
        u.uplink.poll(t, [&](const UpMsg& m) {
          feedback.receive(t, core::HapticFeedbackSample{m.id, m.seq, m.xdot_ned_mps, m.uo_ned_mps});
        });
      }
      Vec3 y;
      if (feedback.hasNewData() && feedback.compute(t, sets, &y)) {
        pspm.update(t, plant.device().q_m(), y);  // y(k) at t_k, q(t_k)
        y_last = y;
      }
      if (do_master) {
        pspm.sample(t, plant.device().q_m());
        tau_N = pspm.force_N(plant.device().q_m(), plant.device().qdot_mps());
        S.master_energy_in_J += plant.stepDevice(tau_N);
        S.min_energy_reservoir_J = std::min(S.min_energy_reservoir_J, pspm.E_J());
        ++S.ticks_master;
      }
      S.wall_master_s += seconds(w0, Clock::now());
    }

    // ---- VP layer: eq. (14), (10)-(12); y_i up, q(k) down.
    if (do_vp) {
      const auto w0 = Clock::now();
      const Vec3 q_now = plant.device().q_m();
      for (int i = 0; i < N; ++i) {
        UavRun& u = uavs[i];
        if (sets.inControl(i + 1)) u.downlink.send(t, DownMsg{t, q_now});
        const stack::VpLayerOutput& o = u.stack.stepVp(t, sc.obstacles);
        if (o.send_y)
          u.uplink.send(t, UpMsg{o.y.id, o.y.seq, o.y.vel_ned_mps, o.y.obstacle_ned_mps});
      }
      for (int i = 0; i < N; ++i) {  // the neighbours' VPs of this step, for the next one
        UavRun& u = uavs[i];
        for (std::size_t k = 0; k < u.neighbour_ids.size(); ++k)
          u.stack.vp.observeNeighbour(k, uavs[u.neighbour_ids[k]].stack.vp.vp().state().p_ned_m);
      }
      ++S.ticks_vp;
      S.wall_vp_s += seconds(w0, Clock::now());
    }

    // ---- position loop: mocap -> x_dot estimate -> eqs. (7)-(8).
    if (do_pos) {
      const auto w0 = Clock::now();
      for (int i = 0; i < N; ++i) {
        UavRun& u = uavs[i];
        MocapSample m;
        if (plant.pollMocap(i, &m)) {
          if (u.faulty(FaultKind::kMocapFreeze, t) && u.have_mocap) {  // the tracker repeats its last pose
            m.pos_ned_m = u.last_mocap.pos_ned_m;
            m.rpy_rad = u.last_mocap.rpy_rad;
          } else {
            u.last_mocap = m;
            u.have_mocap = true;
          }
          u.stack.position.observeMocap(m.stamp_s, m.pos_ned_m, m.rpy_rad);
          u.stack.safe.observeMocap(t, m.stamp_s, m.pos_ned_m, m.rpy_rad);
        }
        const stack::PositionLayerOutput& o = u.stack.stepPosition(t);
        if (!o.valid || u.faulty(FaultKind::kPositionSilent, t)) continue;
        if (u.faulty(FaultKind::kNanSetpoint, t)) u.stack.safe.observeInvalidSetpoint(t);
        else u.stack.deliverSetpoint(t, o.setpoint);
      }
      ++S.ticks_position;
      S.wall_position_s += seconds(w0, Clock::now());
    }

    // ---- Safe Module: watches the setpoints, the mocap and the IMU heartbeat; takes over.
    if (do_safe) {
      const auto w0 = Clock::now();
      for (int i = 0; i < N; ++i) {
        UavRun& u = uavs[i];
        u.stack.stepSafe(t);
        const core::SafeStatus& st = u.stack.safe.status();
        if (st.taken_over && !u.taken_over) {
          u.taken_over = true;
          u.takeover_s = st.t_takeover_s;
          u.takeover_reason = st.takeover_reason;
        }
      }
      ++S.ticks_safe;
      S.wall_safe_s += seconds(w0, Clock::now());
    }

    // ---- attitude loop: IMU -> complementary filter -> eq. (9) -> mixer -> rotors.
    if (do_att) {
      const auto w0 = Clock::now();
      for (int i = 0; i < N; ++i) {
        UavRun& u = uavs[i];
        const ImuSample imu = plant.sampleImu(i);  // always sampled: the noise streams stay the same
        if (!u.faulty(FaultKind::kImuLoss, t)) {
          u.imu = imu;
          u.imu_rx_s = t;
        }
        const stack::AttitudeLayerOutput& o =
            u.stack.stepAttitude(t, stack::ImuReading{t - u.imu_rx_s, u.imu.gyro_body_rps, u.imu.accel_body_mps2});
        Vec4 f = o.rotor_force_N;
        if (u.faulty(FaultKind::kRotorLoss, t)) f(0) = 0.0;  // rotor 1 gives nothing
        plant.setRotorCommands(i, f);
        const Vec3 eta = core::eulerFromRotation(plant.truth(i).R_body_to_ned);
        const double er = o.estimate.roll_rad - eta.x(), ep = o.estimate.pitch_rad - eta.y();
        cf_sq += er * er + ep * ep;
        cf_max = std::max({cf_max, std::abs(er), std::abs(ep)});
        cf_n += 2;
      }
      ++S.ticks_attitude;
      S.wall_attitude_s += seconds(w0, Clock::now());
    }

    // ---- physics.
    if (do_phys) {
      const auto w0 = Clock::now();
      plant.stepPhysics();
      ++S.ticks_physics;
      S.wall_physics_s += seconds(w0, Clock::now());
    }

    // ---- figures at 100 Hz.
    if (tick % figures_div == 0) {
      const auto w0 = Clock::now();
      for (int i = 0; i < N; ++i) x_now[i] = plant.truth(i).pos_ned_m;
      figures.observe(x_now);
      for (int i = 0; i < N; ++i)
        S.max_tracking_error_m = std::max(S.max_tracking_error_m, (uavs[i].stack.vp.vp().state().p_ned_m - x_now[i]).norm());
      if (steady_on && t >= sc.report.steady_from_s) {
        Vec3 sx = Vec3::Zero(), so = Vec3::Zero();
        for (int i = 0; i < N; ++i) {
          const Vec3 v = plant.truth(i).vel_ned_mps;
          sx += v;
          so += uavs[i].stack.vp.vp().state().uo_ned_mps;
          st.max_speed_mps = std::max(st.max_speed_mps, v.norm());
        }
        st.q_m += plant.device().q_m();
        st.f_N += plant.handForce_N();
        st.sum_xdot_mps += sx;
        st.sum_uo_mps += so;
        st.max_qdot_mps = std::max(st.max_qdot_mps, plant.device().qdot_mps().norm());
        st.min_E_J = std::min(st.min_E_J, pspm.E_J());
        ++steady_n;
      }
      S.wall_figures_s += seconds(w0, Clock::now());
    }

    // ---- log row.
    if (logging && tick * opt.log_rate_hz >= static_cast<double>(next_log_k) * static_cast<double>(base)) {
      const auto w0 = Clock::now();
      ++next_log_k;
      line.clear();
      {
        char buf[32];
        const auto rr = std::to_chars(buf, buf + sizeof buf, t, std::chars_format::fixed, 6);
        line.append(buf, rr.ptr);
      }
      put3(&line, plant.device().q_m());
      put3(&line, plant.device().qdot_mps());
      put3(&line, tau_N);
      put3(&line, plant.handForce_N());
      put3(&line, y_last);
      put3(&line, pspm.ybar_m());
      put(&line, pspm.E_J());
      for (int i = 0; i < N; ++i) {
        const core::RigidBodyState x = plant.truth(i);
        const core::VpState& v = uavs[i].stack.vp.vp().state();
        put3(&line, x.pos_ned_m);
        put3(&line, x.vel_ned_mps);
        put3(&line, v.p_ned_m);
        put3(&line, v.dp_ned_mps);
        put3(&line, v.ut_ned_mps);
        put3(&line, v.uc_ned_mps);
        put3(&line, v.uo_ned_mps);
        put3(&line, core::eulerFromRotation(x.R_body_to_ned));
        put(&line, uavs[i].stack.attitude.output().estimate.roll_rad);
        put(&line, uavs[i].stack.attitude.output().estimate.pitch_rad);
      }
      line.push_back('\n');
      std::fwrite(line.data(), 1, line.size(), opt.log);
      ++S.log_rows;
      S.wall_log_s += seconds(w0, Clock::now());
    }

    if (opt.progress && (tick & 1023) == 0) {
      const auto now = Clock::now();
      if (now >= next_progress) {
        const double wall = seconds(wall0, now);
        std::fprintf(opt.progress, "[scenario_runner] %s: t = %7.2f / %.2f s (%3.0f %%), %.1f x real time, %.0f UAV-s/s\n",
                     sc.name.c_str(), t, sc.duration_s, 100.0 * t / sc.duration_s, t / wall, N * t / wall);
        std::fflush(opt.progress);
        next_progress = now + std::chrono::duration_cast<Clock::duration>(
                                  std::chrono::duration<double>(opt.progress_period_wall_s));
      }
    }
  }
  S.wall_time_s = seconds(wall0, Clock::now());
  S.sim_time_s = static_cast<double>(ticks) / static_cast<double>(base);
  S.uav_seconds_per_wall_second = S.wall_time_s > 0 ? N * S.sim_time_s / S.wall_time_s : 0.0;

  // ---- outcomes.
  const ContactCounts& cc = plant.contacts();
  S.uav_uav_contacts = cc.uav_uav_events;
  S.uav_obstacle_contacts = cc.uav_obstacle_events;
  S.collisions = cc.uav_uav_events + cc.uav_obstacle_events;
  for (int i = 0; i < N; ++i) x_now[i] = plant.truth(i).pos_ned_m;
  figures.finish(x_now);
  S.min_interdistance_m = figures.minInterdistance_m();
  S.max_edge_distance_m = figures.maxEdgeDistance_m();
  S.separations = figures.separations();
  S.min_obstacle_clearance_m = figures.minObstacleClearance_m();
  S.min_uav_altitude_m = figures.minAltitude_m();
  S.uavs_past_line = figures.uavsPastLine();
  S.final_max_edge_error_m = figures.finalMaxEdgeError_m();
  S.cf_rms_error_deg = cf_n ? std::sqrt(cf_sq / cf_n) * kRadToDeg : 0.0;
  S.cf_max_error_deg = cf_max * kRadToDeg;
  if (steady_on && steady_n > 0) {
    st.valid = true;
    st.from_s = sc.report.steady_from_s;
    st.q_m /= steady_n;
    st.f_N /= steady_n;
    st.sum_xdot_mps /= steady_n;
    st.sum_uo_mps /= steady_n;
    S.steady = st;
  }
  S.pspm_passthrough = pspm.passThroughCount();
  S.pspm_modulated = pspm.modulatedCount();
  S.device_saturations = plant.device().saturationCount();
  auto addCounts = [](NetworkLinkCounts* a, const NetworkLinkCounts& b) {
    a->sent += b.sent; a->lost += b.lost; a->reordered += b.reordered;
    a->duplicated += b.duplicated; a->delivered += b.delivered;
  };
  std::uint64_t rej = pspm.health().rejected() + feedback.health().rejected() +
                      plant.device().health().rejected() + plant.hand().health().rejected();
  for (int i = 0; i < N; ++i) {
    const UavRun& u = uavs[i];
    const stack::UavStack& k = u.stack;
    addCounts(&S.downlink, u.downlink.counts());
    addCounts(&S.uplink, u.uplink.counts());
    rej += k.attitude.filter().health().rejected() + k.attitude.controller().health().rejected() +
           k.position.controller().health().rejected() + k.vp.vp().health().rejected() +
           k.vp.command().health().rejected() + k.position.tracker().health().rejected() +
           plant.quadrotor(i).health().rejected() + plant.imu(i).health().rejected() +
           plant.mocap(i).health().rejected();
    UavOutcome oc;
    oc.uav = i + 1;
    oc.final_mode = core::toString(k.safe.status().mode);
    oc.taken_over = u.taken_over;
    oc.takeover_reason = core::toString(u.takeover_reason);
    oc.takeover_s = u.takeover_s;
    const double f0 = u.firstFault_s();
    oc.fault_s = f0;
    oc.reaction_s = u.taken_over && std::isfinite(f0) ? u.takeover_s - f0 : std::numeric_limits<double>::quiet_NaN();
    oc.attitude_mode = core::toString(k.attitude.output().mode);
    S.uavs.push_back(oc);
  }
  S.rejected_inputs = rej;
  return S;
}

namespace {
void jnum(std::string* s, const char* key, double v, bool comma = true) {
  *s += "  \"";
  *s += key;
  *s += "\": ";
  if (std::isfinite(v)) {
    char buf[32];
    const auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, 10);
    s->append(buf, r.ptr);
  } else {
    *s += "null";
  }
  if (comma) *s += ",";
  *s += "\n";
}
void jint(std::string* s, const char* key, long long v) {
  *s += "  \"";
  *s += key;
  *s += "\": " + std::to_string(v) + ",\n";
}
std::string jvec(const Vec3& v) {
  std::string s = "[";
  for (int i = 0; i < 3; ++i) {
    char buf[32];
    const auto r = std::to_chars(buf, buf + sizeof buf, v(i), std::chars_format::general, 10);
    s.append(buf, r.ptr);
    if (i < 2) s += ", ";
  }
  return s + "]";
}
std::string jcounts(const NetworkLinkCounts& c) {
  return "{\"sent\": " + std::to_string(c.sent) + ", \"lost\": " + std::to_string(c.lost) +
         ", \"reordered\": " + std::to_string(c.reordered) + ", \"duplicated\": " +
         std::to_string(c.duplicated) + ", \"delivered\": " + std::to_string(c.delivered) + "}";
}
}  // namespace

std::string summaryJson(const Scenario& sc, const RunSummary& S) {
  std::string s = "{\n";
  s += "  \"scenario\": \"" + sc.name + "\",\n";
  jint(&s, "num_uavs", S.num_uavs);
  jnum(&s, "sim_time_s", S.sim_time_s);
  jnum(&s, "wall_time_s", S.wall_time_s);
  jnum(&s, "uav_seconds_per_wall_second", S.uav_seconds_per_wall_second);
  jint(&s, "collisions", static_cast<long long>(S.collisions));
  jint(&s, "uav_uav_contacts", static_cast<long long>(S.uav_uav_contacts));
  jint(&s, "uav_obstacle_contacts", static_cast<long long>(S.uav_obstacle_contacts));
  jnum(&s, "min_interdistance_m", S.min_interdistance_m);
  jnum(&s, "max_edge_distance_m", S.max_edge_distance_m);
  jint(&s, "separations", static_cast<long long>(S.separations));
  jnum(&s, "min_obstacle_clearance_m", S.min_obstacle_clearance_m);
  jnum(&s, "max_tracking_error_m", S.max_tracking_error_m);
  jnum(&s, "min_energy_reservoir_J", S.min_energy_reservoir_J);
  jnum(&s, "master_energy_in_J", S.master_energy_in_J);
  jnum(&s, "cf_rms_error_deg", S.cf_rms_error_deg);
  jnum(&s, "cf_max_error_deg", S.cf_max_error_deg);
  jnum(&s, "final_max_edge_error_m", S.final_max_edge_error_m);
  if (S.uavs_past_line >= 0) jint(&s, "uavs_past_line", S.uavs_past_line);
  jnum(&s, "min_uav_altitude_m", S.min_uav_altitude_m);
  if (S.steady.valid) {
    const SteadyState& t = S.steady;
    s += "  \"steady_state\": {\"from_s\": " + std::to_string(t.from_s) + ", \"q_m\": " + jvec(t.q_m) +
         ", \"f_N\": " + jvec(t.f_N) + ", \"sum_xdot_mps\": " + jvec(t.sum_xdot_mps) +
         ", \"sum_uo_mps\": " + jvec(t.sum_uo_mps) + ", \"max_speed_mps\": " +
         std::to_string(t.max_speed_mps) + ", \"max_qdot_mps\": " + std::to_string(t.max_qdot_mps) +
         ", \"min_E_J\": " + std::to_string(t.min_E_J) + "},\n";
  }
  jint(&s, "pspm_passthrough", static_cast<long long>(S.pspm_passthrough));
  jint(&s, "pspm_modulated", static_cast<long long>(S.pspm_modulated));
  jint(&s, "device_saturations", static_cast<long long>(S.device_saturations));
  s += "  \"network\": {\"downlink\": " + jcounts(S.downlink) + ", \"uplink\": " + jcounts(S.uplink) + "},\n";
  jint(&s, "rejected_inputs", static_cast<long long>(S.rejected_inputs));
  {  // the Safe Module's takeovers (reaction from the UAV's first fault, simulated s) and final modes
    std::string tk, modes;
    for (const UavOutcome& o : S.uavs) {
      const std::string id = std::to_string(o.uav);
      modes += std::string(modes.empty() ? "" : ", ") + "\"" + id + "\": \"" + o.final_mode + "\"";
      if (!o.taken_over) continue;
      tk += std::string(tk.empty() ? "" : ", ") + "{\"uav\": " + id + ", \"reason\": \"" + o.takeover_reason +
            "\", \"at_s\": " + std::to_string(o.takeover_s) + ", \"reaction_s\": " +
            (std::isfinite(o.reaction_s) ? std::to_string(o.reaction_s) : std::string("null")) + "}";
    }
    s += "  \"takeovers\": [" + tk + "],\n";
    s += "  \"final_modes\": {" + modes + "},\n";
  }
  s += "  \"ticks\": {\"master\": " + std::to_string(S.ticks_master) + ", \"vp\": " + std::to_string(S.ticks_vp) +
       ", \"position\": " + std::to_string(S.ticks_position) + ", \"safe_module\": " + std::to_string(S.ticks_safe) +
       ", \"attitude\": " + std::to_string(S.ticks_attitude) +
       ", \"physics\": " + std::to_string(S.ticks_physics) + ", \"log_rows\": " + std::to_string(S.log_rows) + "},\n";
  s += "  \"wall_time_by_layer_s\": {\"master\": " + std::to_string(S.wall_master_s) + ", \"vp\": " +
       std::to_string(S.wall_vp_s) + ", \"position\": " + std::to_string(S.wall_position_s) +
       ", \"safe_module\": " + std::to_string(S.wall_safe_s) + ", \"attitude\": " + std::to_string(S.wall_attitude_s) + ", \"physics\": " +
       std::to_string(S.wall_physics_s) + ", \"log\": " + std::to_string(S.wall_log_s) +
       ", \"figures\": " + std::to_string(S.wall_figures_s) + "},\n";
  s += "  \"params\": " + resolvedParamsJson(sc) + "\n}\n";
  return s;
}

}  // namespace sim
}  // namespace swarm_teleop
