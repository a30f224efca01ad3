// core_demo: the whole architecture of the paper in one process, composed from the core
// library alone (no ROS, no LCM, no Bullet): N quadrotor rigid-body models (1)-(2) with
// rotor lag, each with its complementary filter (III-B), attitude loop (9) at 500 Hz and
// position loop (7)-(8) at 120 Hz tracking its VP (10)-(12) at 150 Hz; the PSPM master
// (16) at 2.5 kHz on the device model (3), with u_t of eq. (14) and y of eq. (15); and a
// simulated operator, a spring-damper on the device towards a scripted target, who pushes
// the 2 m square of experiment 1 through the 2.5 m gap of a wall and lets go.
//
// All loops run on one integer base tick of 1/15000 s (LCM of 2500, 1000, 500, 150, 120
// Hz), so every rate is exact. The network between master and UAVs is a fixed delay.
// Prints its figures and exits 0 when the flight met the paper's outcomes.
//
// Usage: core_demo [--duration S] [--delay-ms D] [--rotate-deg A] [--paper-filter] [--quiet]
//   --paper-filter: the complementary filter exactly as in Section III-B (gravity-only
//   accelerometer model), instead of the default aided by the mocap acceleration.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "swarm_teleop/core/agent_sets.hpp"
#include "swarm_teleop/core/attitude_control.hpp"
#include "swarm_teleop/core/complementary_filter.hpp"
#include "swarm_teleop/core/formation.hpp"
#include "swarm_teleop/core/haptic_device_model.hpp"
#include "swarm_teleop/core/haptic_feedback.hpp"
#include "swarm_teleop/core/mixer.hpp"
#include "swarm_teleop/core/obstacles.hpp"
#include "swarm_teleop/core/position_control.hpp"
#include "swarm_teleop/core/pspm.hpp"
#include "swarm_teleop/core/rigid_body_model.hpp"
#include "swarm_teleop/core/rotation.hpp"
#include "swarm_teleop/core/velocity_command.hpp"
#include "swarm_teleop/core/vp_integrator.hpp"

using namespace swarm_teleop::core;

namespace {

constexpr long kBaseHz = 15000;  // every loop rate divides it
constexpr long kPhysicsDiv = kBaseHz / 1000, kMasterDiv = kBaseHz / 2500,
               kAttitudeDiv = kBaseHz / 500, kVpDiv = kBaseHz / 150, kPositionDiv = kBaseHz / 120;

/// Everything one UAV carries: its plant model and its three control layers.
struct UavStack {
  RigidBodyModel body;
  RotorModel rotors;
  Mixer mixer;
  ComplementaryFilter filter;
  AttitudeController attitude;
  PositionController position;
  VirtualPoint vp;
  VelocityCommand command;
  AttitudeSetpoint setpoint;
  Vec4 rotor_cmd_N;                 // latest mixer output, held between attitude ticks
  Vec3 accel_ned_mps2 = Vec3::Zero();  // x_ddot from differentiated mocap velocity (filter aid)
  Vec3 prev_vel_ned_mps = Vec3::Zero();
  std::vector<Vec3> neighbour_pos;  // latest neighbour VP positions (as received)
  std::uint64_t feedback_seq = 0;
};

struct Delayed {  // a message in flight on the master <-> UAV link
  double deliver_s;
  int id;  // 0 = master's q(k); i >= 1 = y_i of UAV i
  Vec3 a, b;
};

struct Figures {
  double min_interdistance_m = std::numeric_limits<double>::infinity();
  double max_edge_m = 0.0, min_clearance_m = std::numeric_limits<double>::infinity();
  double max_tracking_m = 0.0, min_E_J = std::numeric_limits<double>::infinity();
  double energy_in_J = 0.0, cf_sq_sum = 0.0;
  long cf_samples = 0;
};

/// The operator's script: push North (device +x) for push_s, then let go.
Vec3 operatorTarget_m(double t_s, double push_s) {
  if (t_s < 1.0) return Vec3::Zero();
  if (t_s < 1.0 + push_s) return Vec3(0.035, 0.0, 0.0);
  return Vec3::Zero();
}

}  // namespace

int main(int argc, char** argv) {
  double duration_s = 30.0, delay_s = 0.02, rotate_deg = 0.0;
  bool quiet = false, paper_filter = false;
  for (int a = 1; a < argc; ++a) {
    if (!std::strcmp(argv[a], "--duration") && a + 1 < argc) duration_s = std::atof(argv[++a]);
    else if (!std::strcmp(argv[a], "--delay-ms") && a + 1 < argc) delay_s = std::atof(argv[++a]) * 1e-3;
    else if (!std::strcmp(argv[a], "--rotate-deg") && a + 1 < argc) rotate_deg = std::atof(argv[++a]);
    else if (!std::strcmp(argv[a], "--quiet")) quiet = true;
    else if (!std::strcmp(argv[a], "--paper-filter")) paper_filter = true;
    else { std::fprintf(stderr, "usage: core_demo [--duration S] [--delay-ms D] [--rotate-deg A] [--paper-filter] [--quiet]\n"); return 2; }
  }
  if (!(duration_s > 0 && duration_s < 1e5) || !(delay_s >= 0 && delay_s < 10)) {
    std::fprintf(stderr, "core_demo: --duration must be in (0, 1e5) s, --delay-ms in [0, 1e4)\n");
    return 2;
  }

  // ---- the world: experiment 1's square and the wall with a 2.5 m gap at North = 0.
  Formation formation = Formation::square(2.0);
  const int N = formation.num_agents;
  {  // optionally turn the square about its centroid (--rotate-deg)
    Vec3 c = Vec3::Zero();
    for (const auto& p : formation.nominal_positions_ned_m) c += p / N;
    const Mat3 Rz = rotZ(rotate_deg * kPi / 180.0);
    for (auto& p : formation.nominal_positions_ned_m) p = c + Rz * (p - c);
  }
  const Vec3 start_offset_ned_m(-6.0, 0.0, -1.5);
  const std::vector<Obstacle> obstacles = makeWallWithGap(0.0, 0.2, 0.0, 8.0, 4.0, 0.0, 2.5);
  const double wall_far_side_m = 0.1;

  QuadrotorParams quad;
  VpParams vp_params;
  VelocityCommandParams cmd_params;
  PspmParams pspm_params;
  HapticDeviceParams device_params;
  HapticFeedbackParams fb_params;
  fb_params.num_agents = N;
  fb_params.lambda = cmd_params.lambda;
  ComplementaryFilterParams cf_params;
  cf_params.dt_s = 1.0 / 500.0;
  AttitudeControlParams att_params;
  PositionControlParams pos_params;
  // Stiffer than the library default (kp 4, kd 3.2): the VPs accelerate sharply when they
  // leave the gap, and the paper's tracking figure (< 5 % of 2 m) needs the faster loop.
  pos_params.kp_p = Vec3::Constant(12.0);
  pos_params.kd_p = Vec3::Constant(7.0);
  vp_params.accel_filter_tau_s = 0.01;  // less lag on the p_ddot feed-forward

  std::vector<UavStack> uavs;
  uavs.reserve(N);
  const auto nbr = formation.neighbourLists();
  for (int i = 0; i < N; ++i) {
    RigidBodyState s0;
    s0.pos_ned_m = formation.nominal_positions_ned_m[i] + start_offset_ned_m;
    std::vector<NeighbourSpec> ns;
    for (const auto& n : nbr[i]) ns.push_back({n.j, n.desired_m});
    uavs.push_back(UavStack{RigidBodyModel(quad, s0),
                            RotorModel(quad, Vec4::Constant(quad.hoverThrust_N() / 4.0)),
                            Mixer(quad), ComplementaryFilter(cf_params),
                            AttitudeController(att_params), PositionController(pos_params),
                            VirtualPoint(vp_params, i, s0.pos_ned_m, ns),
                            VelocityCommand(cmd_params), AttitudeSetpoint{},
                            Vec4::Constant(quad.hoverThrust_N() / 4.0), Vec3::Zero(), Vec3::Zero(), {}, 0});
    uavs.back().setpoint.thrust_N = quad.hoverThrust_N();
    for (const auto& n : nbr[i])
      uavs.back().neighbour_pos.push_back(formation.nominal_positions_ned_m[n.j] + start_offset_ned_m);
  }

  AgentSets sets(N);
  std::vector<int> all;
  for (int i = 1; i <= N; ++i) all.push_back(i);
  sets.setControlSet(all);  // Section III-D: N_t = N_s = all, K_f = 0
  sets.setSensingSet(all);
  HapticDeviceModel device(device_params);
  Pspm pspm(pspm_params);
  pspm.reset(0.0, device.q_m());
  HapticFeedbackAggregator feedback(fb_params);
  const double human_k_Npm = 150.0, human_b_Nspm = 4.0;  // passive hand: spring-damper
  const double push_s = 17.0;

  std::mt19937 rng(7);
  std::normal_distribution<double> gyro_noise(0.0, 0.003), acc_noise(0.0, 0.05);
  std::deque<Delayed> link;
  Figures fig;

  const long ticks = static_cast<long>(std::llround(duration_s * kBaseHz));
  Vec3 human_f = Vec3::Zero();
  long progress_next = kBaseHz * 5;
  for (long tick = 0; tick <= ticks; ++tick) {
    const double t = static_cast<double>(tick) / kBaseHz;

    // ---- the network: deliver what is due (FIFO with a constant delay keeps order).
    while (!link.empty() && link.front().deliver_s <= t) {
      const Delayed m = link.front();
      link.pop_front();
      if (m.id == 0) {
        for (auto& u : uavs) u.command.receive(t, m.a);  // q(k) to the control set
      } else {
        HapticFeedbackSample smp{m.id, ++uavs[m.id - 1].feedback_seq, m.a, m.b};
        feedback.receive(t, smp);
        Vec3 y;
        if (feedback.hasNewData() && feedback.compute(t, sets, &y)) pspm.update(t, device.q_m(), y);
      }
    }

    // ---- master loop, 2.5 kHz: eq. (16) on the device (3), human spring-damper.
    if (tick % kMasterDiv == 0) {
      pspm.sample(t, device.q_m());
      const Vec3 tau = pspm.force_N(device.q_m(), device.qdot_mps());
      human_f = human_k_Npm * (operatorTarget_m(t, push_s) - device.q_m()) -
                human_b_Nspm * device.qdot_mps();
      const Vec3 q_before = device.q_m();
      device.step(tau, human_f);
      fig.energy_in_J += human_f.dot(device.q_m() - q_before);  // f held over the step: exact work
      fig.min_E_J = std::min(fig.min_E_J, pspm.E_J());
    }

    // ---- VP layer, 150 Hz: eq. (14), (10)-(12); send p to neighbours and y_i to the master.
    if (tick % kVpDiv == 0) {
      link.push_back({t + delay_s, 0, device.q_m(), Vec3::Zero()});
      for (int i = 0; i < N; ++i) {
        UavStack& u = uavs[i];
        u.command.step(t, sets.inControl(i + 1));
        u.vp.step(1.0 / 150.0, u.command.command_mps(), u.neighbour_pos, obstacles);
      }
      for (int i = 0; i < N; ++i) {  // neighbours' positions as received for the next step
        for (std::size_t k = 0; k < nbr[i].size(); ++k)
          uavs[i].neighbour_pos[k] = uavs[nbr[i][k].j].vp.state().p_ned_m;
        if (sets.inSensing(i + 1))
          link.push_back({t + delay_s, i + 1, uavs[i].body.state().vel_ned_mps,
                          uavs[i].vp.state().uo_ned_mps});
      }
    }

    for (auto& u : uavs) {
      // ---- position loop, 120 Hz: eqs. (7)-(8) from mocap (true state here).
      if (tick % kPositionDiv == 0) {
        const VpState& v = u.vp.state();
        const Vec3 eta = u.body.euler();
        const PositionReference ref{v.p_ned_m, v.dp_ned_mps, v.ddp_ned_mps2};
        const UavState st{u.body.state().pos_ned_m, u.body.state().vel_ned_mps, eta.x(), eta.y(), eta.z()};
        u.setpoint = u.position.update(ref, st, 0.0);
        // Mocap-differentiated acceleration, low-passed (tau 0.03 s), aids the filter below.
        const Vec3 a_raw = (st.vel_ned_mps - u.prev_vel_ned_mps) * 120.0;
        u.prev_vel_ned_mps = st.vel_ned_mps;
        u.accel_ned_mps2 += (1.0 - std::exp(-1.0 / (120.0 * 0.03))) * (a_raw - u.accel_ned_mps2);
      }
      // ---- attitude loop, 500 Hz: IMU -> complementary filter -> eq. (9) -> mixer.
      if (tick % kAttitudeDiv == 0) {
        const Vec3 w = u.body.state().rate_body_rps;
        const Vec3 gyro = w + Vec3(gyro_noise(rng), gyro_noise(rng), gyro_noise(rng));
        const Vec3 acc = u.body.specificForceBody_mps2() + Vec3(acc_noise(rng), acc_noise(rng), acc_noise(rng));
        const Vec3 eta = u.body.euler();
        // The paper's filter (III-B) assumes the accelerometer sees gravity only; on a
        // thrust-driven vehicle it sees the specific force, so by default the filter is aided
        // with the motion-capture acceleration (ComplementaryFilter::updateCompensated).
        const RollPitchEstimate est = paper_filter ? u.filter.update(gyro, acc)
                                                   : u.filter.updateCompensated(gyro, acc, u.accel_ned_mps2, eta.z());
        fig.cf_sq_sum += std::pow(est.roll_rad - eta.x(), 2) + std::pow(est.pitch_rad - eta.y(), 2);
        fig.cf_samples += 2;
        const AttitudeCommand c = u.attitude.update(u.setpoint, {est.roll_rad, est.pitch_rad, eta.z(), gyro});
        const MixerOutput m = u.mixer.mix(c.thrust_N, c.torque_body_Nm);
        u.rotor_cmd_N = m.rotor_force_N;  // held until the next attitude tick
      }
      // ---- physics, 1 kHz: rotor lag and eqs. (1)-(2), with linear drag delta.
      if (tick % kPhysicsDiv == 0) {
        const Vec4& f = u.rotors.step(1.0 / 1000.0, u.rotor_cmd_N);
        const Wrench wr = u.mixer.wrenchFromRotorForces(f);
        u.body.step(1.0 / 1000.0, wr.thrust_N, wr.torque_body_Nm, -0.05 * u.body.state().vel_ned_mps);
      }
    }

    // ---- figures at 100 Hz.
    if (tick % (kBaseHz / 100) == 0 && t > 0.5) {
      for (const auto& e : formation.edges) {
        const double d = (uavs[e.i].body.state().pos_ned_m - uavs[e.j].body.state().pos_ned_m).norm();
        fig.max_edge_m = std::max(fig.max_edge_m, d);
      }
      for (int i = 0; i < N; ++i) {
        const Vec3 xi = uavs[i].body.state().pos_ned_m;
        for (int j = i + 1; j < N; ++j)
          fig.min_interdistance_m = std::min(fig.min_interdistance_m, (xi - uavs[j].body.state().pos_ned_m).norm());
        for (const auto& o : obstacles) fig.min_clearance_m = std::min(fig.min_clearance_m, o.distance_m(xi));
        fig.max_tracking_m = std::max(fig.max_tracking_m, (uavs[i].vp.state().p_ned_m - xi).norm());
      }
    }
    if (!quiet && tick == progress_next) {
      double mean_north = 0;
      for (const auto& u : uavs) mean_north += u.body.state().pos_ned_m.x() / N;
      std::fprintf(stderr, "[core_demo] t=%5.1f s  team north=%6.2f m  q=%.3f m  E=%.3f J\n", t,
                   mean_north, device.q_m().x(), pspm.E_J());
      progress_next += kBaseHz * 5;
    }
  }

  // ---- outcomes.
  int through = 0;
  double max_shape_err_m = 0.0;
  for (const auto& u : uavs) through += u.body.state().pos_ned_m.x() > wall_far_side_m + 0.5;
  for (const auto& e : formation.edges) {
    const double d = (uavs[e.i].body.state().pos_ned_m - uavs[e.j].body.state().pos_ned_m).norm();
    max_shape_err_m = std::max(max_shape_err_m, std::abs(d - e.desired_m));
  }
  const double cf_rms_deg = std::sqrt(fig.cf_sq_sum / std::max(1L, fig.cf_samples)) * 180.0 / kPi;
  const InterVpParams& ivp = vp_params.inter_vp;
  std::printf("core_demo: %d UAVs, %.1f s simulated, network delay %.0f ms\n", N, duration_s, delay_s * 1e3);
  std::printf("  through the 2.5 m gap            %d / %d\n", through, N);
  std::printf("  min inter-UAV distance           %.3f m  (collision distance %.2f m)\n", fig.min_interdistance_m, ivp.collision_distance_m);
  std::printf("  max edge distance                %.3f m  (separation distance %.2f m)\n", fig.max_edge_m, ivp.separation_distance_m);
  std::printf("  min UAV-obstacle clearance       %.3f m  (UAV radius %.2f m)\n", fig.min_clearance_m, vp_params.obstacle.collision_margin_m);
  std::printf("  max VP-UAV tracking error        %.3f m  (paper: < 0.1 m)\n", fig.max_tracking_m);
  std::printf("  square restored, max edge error  %.3f m\n", max_shape_err_m);
  std::printf("  min energy reservoir E(k)        %.4f J  (E_max %.2f J)\n", fig.min_E_J, pspm_params.E_max_J);
  std::printf("  master energy in  int f^T qdot   %.4f J  (eq. 17: >= -d^2)\n", fig.energy_in_J);
  std::printf("  PSPM updates: %llu passed through, %llu modulated\n",
              static_cast<unsigned long long>(pspm.passThroughCount()),
              static_cast<unsigned long long>(pspm.modulatedCount()));
  std::printf("  complementary filter RMS error   %.3f deg\n", cf_rms_deg);

  const bool ok = through == N && fig.min_interdistance_m > ivp.collision_distance_m - 0.1 &&
                  fig.max_edge_m < ivp.separation_distance_m &&
                  fig.min_clearance_m > 0.0 && fig.max_tracking_m < 0.1 && fig.min_E_J >= 0.0 &&
                  max_shape_err_m < 0.1;
  std::printf("core_demo: %s\n", ok ? "OK" : "FAILED (see figures above)");
  return ok ? 0 : 1;
}
