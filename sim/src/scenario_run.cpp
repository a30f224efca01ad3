#include "swarm_teleop/sim/scenario_run.hpp"

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <numeric>

#include "swarm_teleop/core/agent_sets.hpp"
#include "swarm_teleop/core/attitude_control.hpp"
#include "swarm_teleop/core/complementary_filter.hpp"
#include "swarm_teleop/core/haptic_feedback.hpp"
#include "swarm_teleop/core/mixer.hpp"
#include "swarm_teleop/core/mocap_tracker.hpp"
#include "swarm_teleop/core/position_control.hpp"
#include "swarm_teleop/core/pspm.hpp"
#include "swarm_teleop/core/rotation.hpp"
#include "swarm_teleop/core/velocity_command.hpp"
#include "swarm_teleop/core/vp_integrator.hpp"
#include "swarm_teleop/sim/flight_figures.hpp"
#include "swarm_teleop/sim/plant.hpp"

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

/// One UAV's three control layers (exactly what vp_node, position_node and attitude_node run).
struct UavStack {
  core::ComplementaryFilter filter;
  core::AttitudeController attitude;
  core::Mixer mixer;
  core::PositionController position;
  core::MocapTracker mocap_velocity;  // x, x_dot, x_ddot from the tracker's poses
  core::VirtualPoint vp;
  core::VelocityCommand command;
  NetworkLink<DownMsg> downlink;
  NetworkLink<UpMsg> uplink;
  core::AttitudeSetpoint setpoint;
  core::RollPitchEstimate estimate;
  Vec3 mocap_rpy_rad = Vec3::Zero();
  std::vector<int> neighbour_ids;      // 0-based
  std::vector<Vec3> neighbour_pos;     // their VP positions as last received
  std::uint64_t y_seq = 0;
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
  for (int hz : {r.physics_hz, r.master_hz, r.attitude_hz, r.vp_hz, r.position_hz}) {
    base = base / gcdll(base, hz) * hz;
    if (base > 2000000) throw ScenarioError(sc.file + ": rates: the rates' least common multiple exceeds 2 MHz; choose rates with common factors");
  }
  const long long div_phys = base / r.physics_hz, div_master = base / r.master_hz,
                  div_att = base / r.attitude_hz, div_vp = base / r.vp_hz, div_pos = base / r.position_hz;
  if (!(opt.log_rate_hz >= 0.0 && opt.log_rate_hz <= r.physics_hz))
    throw ScenarioError("--log-rate must be in [0, " + std::to_string(r.physics_hz) + "] Hz");
  const double dt_vp = 1.0 / r.vp_hz;
  const int N = sc.formation.num_agents;

  Plant plant(sc.plant);
  core::AgentSets sets(N);
  sets.setControlSet(sc.control_set);
  sets.setSensingSet(sc.sensing_set);

  core::MocapTrackerParams mv;
  mv.theta = sc.mocap_tracker_theta;
  mv.latency_s = sc.plant.mocap.latency_s;  // the tracker's latency is known: predict over it
  const auto nbr = sc.formation.neighbourLists();
  std::vector<UavStack> uavs;
  uavs.reserve(N);
  const double hover_rotor_N = sc.plant.quadrotor.vehicle.hoverThrust_N() / 4.0;
  for (int i = 0; i < N; ++i) {
    const Vec3 p0 = sc.plant.initial_states[i].pos_ned_m;
    std::vector<core::NeighbourSpec> ns;
    for (const auto& n : nbr[i]) ns.push_back({n.j, n.desired_m});
    uavs.push_back(UavStack{core::ComplementaryFilter(sc.filter), core::AttitudeController(sc.attitude),
                            core::Mixer(sc.plant.quadrotor.vehicle), core::PositionController(sc.position),
                            core::MocapTracker(mv), core::VirtualPoint(sc.vp, i, p0, ns),
                            core::VelocityCommand(sc.teleop),
                            NetworkLink<DownMsg>(sc.network, core::deriveSeed(sc.seed, core::kDownlinkStream, i)),
                            NetworkLink<UpMsg>(sc.network, core::deriveSeed(sc.seed, core::kUplinkStream, i)),
                            core::AttitudeSetpoint{}, core::RollPitchEstimate{}, Vec3::Zero(), {}, {}, 0});
    UavStack& u = uavs.back();
    u.setpoint.thrust_N = sc.plant.quadrotor.vehicle.hoverThrust_N();
    for (const auto& n : nbr[i]) {
      u.neighbour_ids.push_back(n.j);
      u.neighbour_pos.push_back(sc.plant.initial_states[n.j].pos_ned_m);
    }
    plant.setRotorCommands(i, Vec4::Constant(hover_rotor_N));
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
               do_pos = tick % div_pos == 0, do_att = tick % div_att == 0,
               do_phys = tick % div_phys == 0 && tick < ticks;

    // ---- network deliveries and the master loop (eq. (16) on the device (3)).
    if (do_master || do_vp) {
      const auto w0 = Clock::now();
      for (int i = 0; i < N; ++i) {
        UavStack& u = uavs[i];
        u.downlink.poll(t, [&](const DownMsg& m) { u.command.receive(t, m.q_m); });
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
        UavStack& u = uavs[i];
        if (sets.inControl(i + 1)) u.downlink.send(t, DownMsg{t, q_now});
        u.command.step(t, sets.inControl(i + 1));
        u.vp.step(dt_vp, u.command.command_mps(), u.neighbour_pos, sc.obstacles);
      }
      for (int i = 0; i < N; ++i) {
        UavStack& u = uavs[i];
        for (std::size_t k = 0; k < u.neighbour_ids.size(); ++k)
          u.neighbour_pos[k] = uavs[u.neighbour_ids[k]].vp.state().p_ned_m;
        if (sets.inSensing(i + 1))
          u.uplink.send(t, UpMsg{i + 1, ++u.y_seq, u.mocap_velocity.velocity_ned_mps(),
                                 u.vp.state().uo_ned_mps});
      }
      ++S.ticks_vp;
      S.wall_vp_s += seconds(w0, Clock::now());
    }

    // ---- position loop: mocap -> x_dot estimate -> eqs. (7)-(8).
    if (do_pos) {
      const auto w0 = Clock::now();
      for (int i = 0; i < N; ++i) {
        UavStack& u = uavs[i];
        MocapSample m;
        if (plant.pollMocap(i, &m)) {
          u.mocap_rpy_rad = m.rpy_rad;
          u.mocap_velocity.update(m.stamp_s, m.pos_ned_m);
        }
        const core::VpState& v = u.vp.state();
        const core::PositionReference ref{v.p_ned_m, v.dp_ned_mps, v.ddp_ned_mps2};
        const core::UavState x{u.mocap_velocity.position_ned_m(), u.mocap_velocity.velocity_ned_mps(),
                               u.mocap_rpy_rad.x(), u.mocap_rpy_rad.y(), u.mocap_rpy_rad.z()};
        u.setpoint = u.position.update(ref, x, 0.0);
      }
      ++S.ticks_position;
      S.wall_position_s += seconds(w0, Clock::now());
    }

    // ---- attitude loop: IMU -> complementary filter -> eq. (9) -> mixer -> rotors.
    if (do_att) {
      const auto w0 = Clock::now();
      for (int i = 0; i < N; ++i) {
        UavStack& u = uavs[i];
        const ImuSample imu = plant.sampleImu(i);
        const double yaw = u.mocap_rpy_rad.z();
        u.estimate = sc.filter_aided
                         ? u.filter.updateCompensated(imu.gyro_body_rps, imu.accel_body_mps2,
                                                      u.mocap_velocity.acceleration_ned_mps2(), yaw)
                         : u.filter.update(imu.gyro_body_rps, imu.accel_body_mps2);
        const core::AttitudeCommand c =
            u.attitude.update(u.setpoint, {u.estimate.roll_rad, u.estimate.pitch_rad, yaw, imu.gyro_body_rps});
        plant.setRotorCommands(i, u.mixer.mix(c.thrust_N, c.torque_body_Nm).rotor_force_N);
        const Vec3 eta = core::eulerFromRotation(plant.truth(i).R_body_to_ned);
        const double er = u.estimate.roll_rad - eta.x(), ep = u.estimate.pitch_rad - eta.y();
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
        S.max_tracking_error_m = std::max(S.max_tracking_error_m, (uavs[i].vp.state().p_ned_m - x_now[i]).norm());
      if (steady_on && t >= sc.report.steady_from_s) {
        Vec3 sx = Vec3::Zero(), so = Vec3::Zero();
        for (int i = 0; i < N; ++i) {
          const Vec3 v = plant.truth(i).vel_ned_mps;
          sx += v;
          so += uavs[i].vp.state().uo_ned_mps;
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
        const core::VpState& v = uavs[i].vp.state();
        put3(&line, x.pos_ned_m);
        put3(&line, x.vel_ned_mps);
        put3(&line, v.p_ned_m);
        put3(&line, v.dp_ned_mps);
        put3(&line, v.ut_ned_mps);
        put3(&line, v.uc_ned_mps);
        put3(&line, v.uo_ned_mps);
        put3(&line, core::eulerFromRotation(x.R_body_to_ned));
        put(&line, uavs[i].estimate.roll_rad);
        put(&line, uavs[i].estimate.pitch_rad);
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
    const UavStack& u = uavs[i];
    addCounts(&S.downlink, u.downlink.counts());
    addCounts(&S.uplink, u.uplink.counts());
    rej += u.filter.health().rejected() + u.attitude.health().rejected() +
           u.position.health().rejected() + u.vp.health().rejected() + u.command.health().rejected() +
           u.mocap_velocity.health().rejected() + plant.quadrotor(i).health().rejected() +
           plant.imu(i).health().rejected() + plant.mocap(i).health().rejected();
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
  s += "  \"ticks\": {\"master\": " + std::to_string(S.ticks_master) + ", \"vp\": " + std::to_string(S.ticks_vp) +
       ", \"position\": " + std::to_string(S.ticks_position) + ", \"attitude\": " + std::to_string(S.ticks_attitude) +
       ", \"physics\": " + std::to_string(S.ticks_physics) + ", \"log_rows\": " + std::to_string(S.log_rows) + "},\n";
  s += "  \"wall_time_by_layer_s\": {\"master\": " + std::to_string(S.wall_master_s) + ", \"vp\": " +
       std::to_string(S.wall_vp_s) + ", \"position\": " + std::to_string(S.wall_position_s) +
       ", \"attitude\": " + std::to_string(S.wall_attitude_s) + ", \"physics\": " +
       std::to_string(S.wall_physics_s) + ", \"log\": " + std::to_string(S.wall_log_s) +
       ", \"figures\": " + std::to_string(S.wall_figures_s) + "},\n";
  s += "  \"params\": " + resolvedParamsJson(sc) + "\n}\n";
  return s;
}

}  // namespace sim
}  // namespace swarm_teleop
