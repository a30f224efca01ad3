// core_demo: the whole architecture of the paper in one process, from the core library and the
// per-UAV stack alone (no ROS, no LCM, no Bullet): N quadrotor rigid-body models (1)-(2) with
// rotor lag, each flying the nodes' own stack (stack::UavStack: VP (10)-(12) and eq. (14) at
// 150 Hz, position loop (7)-(8) with the mocap tracker at 120 Hz, the Safe Module at 500 Hz,
// complementary filter (III-B) and attitude loop (9) with its fallback at 500 Hz); the PSPM
// master (16) at 2.5 kHz on the device model (3) with y of eq. (15); and a simulated
// operator, a spring-damper on the device towards a scripted target, who pushes the 2 m square
// of experiment 1 through the 2.5 m gap of a wall and lets go.
//
// All loops run on one integer base tick of 1/15000 s (LCM of 2500, 1000, 500, 150, 120 Hz), so
// every rate is exact. The network between master and UAVs is a fixed delay. The motion capture is the true pose; the IMU adds white noise.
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
#include "swarm_teleop/stack/uav_stack.hpp"

using namespace swarm_teleop::core;

namespace {

constexpr long kBaseHz = 15000;  // every loop rate divides it
constexpr long kPhysicsDiv = kBaseHz / 1000, kMasterDiv = kBaseHz / 2500, kAttitudeDiv = kBaseHz / 500,
               kSafeDiv = kBaseHz / 500, kVpDiv = kBaseHz / 150, kPositionDiv = kBaseHz / 120;

/// One UAV: its plant model (rigid body, rotor lag) and the flight stack the nodes run.
struct Uav {
  RigidBodyModel body;
  RotorModel rotors;
  Mixer geometry;                   // the plant's rotor geometry (forces -> wrench)
  swarm_teleop::stack::UavStack stack;
  Vec4 rotor_cmd_N;                 // latest attitude-layer output, held between attitude ticks
};

struct Delayed {  // a message in flight on the master <-> UAV link
  double deliver_s;
  int id;  // 0 = master's q(k); i >= 1 = y_i of UAV i
  Vec3 a, b;
  std::uint64_t seq;  // y_i's sequence number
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
  // Position gains: the core's defaults (kp 8, kd 5.5, 30 deg), as in the flight.
  vp_params.accel_filter_tau_s = 0.01;  // less lag on the p_ddot feed-forward

  namespace sk = swarm_teleop::stack;
  sk::UavStackParams sp;
  sp.vp.vp = vp_params;
  sp.vp.teleop = cmd_params;
  sp.position.control = pos_params;
  sp.position.tracker.theta = 0.5;
  sp.safe.module.setpoint_nominal_rate_hz = 120.0;
  sp.safe.module.hover_controller = pos_params;
  sp.safe.rate_hz = 500.0;     // with the attitude loop: the setpoint waits at most 2 ms
  sp.safe.output_divider = 4;  // 500 Hz / 120 Hz
  sp.attitude.filter = cf_params;
  sp.attitude.filter_aided = !paper_filter;
  sp.attitude.control = att_params;

  std::vector<Uav> uavs;
  uavs.reserve(N);
  const auto nbr = formation.neighbourLists();
  for (int i = 0; i < N; ++i) {
    RigidBodyState s0;
    s0.pos_ned_m = formation.nominal_positions_ned_m[i] + start_offset_ned_m;
    std::vector<NeighbourSpec> ns;
    std::vector<Vec3> ns_start;
    for (const auto& n : nbr[i]) {
      ns.push_back({n.j, n.desired_m});
      ns_start.push_back(formation.nominal_positions_ned_m[n.j] + start_offset_ned_m);
    }
    uavs.push_back(Uav{RigidBodyModel(quad, s0), RotorModel(quad, Vec4::Constant(quad.hoverThrust_N() / 4.0)),
                       Mixer(quad), sk::UavStack(sp, i, s0.pos_ned_m, ns, ns_start),
                       Vec4::Constant(quad.hoverThrust_N() / 4.0)});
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
        for (auto& u : uavs) u.stack.vp.observeMasterCommand(t, m.a);  // q(k) to the control set
      } else {
        HapticFeedbackSample smp{m.id, m.seq, m.a, m.b};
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
      link.push_back({t + delay_s, 0, device.q_m(), Vec3::Zero(), 0});
      for (int i = 0; i < N; ++i) {
        const sk::VpLayerOutput& o = uavs[i].stack.stepVp(t, obstacles);
        if (o.send_y) link.push_back({t + delay_s, i + 1, o.y.vel_ned_mps, o.y.obstacle_ned_mps, o.y.seq});
      }
      for (int i = 0; i < N; ++i)  // neighbours' positions as received for the next step
        for (std::size_t k = 0; k < nbr[i].size(); ++k)
          uavs[i].stack.vp.observeNeighbour(k, uavs[nbr[i][k].j].stack.vp.vp().state().p_ned_m);
    }

    for (auto& u : uavs) {
      // ---- position loop, 120 Hz: mocap (the true pose here) -> tracker -> eqs. (7)-(8).
      if (tick % kPositionDiv == 0) {
        const Vec3 eta = u.body.euler();
        u.stack.position.observeMocap(t, u.body.state().pos_ned_m, eta);
        u.stack.safe.observeMocap(t, t, u.body.state().pos_ned_m, eta);
        const sk::PositionLayerOutput& o = u.stack.stepPosition(t);
        if (o.valid) u.stack.deliverSetpoint(t, o.setpoint);
      }
      // ---- Safe Module, 500 Hz.
      if (tick % kSafeDiv == 0) u.stack.stepSafe(t);
      // ---- attitude loop, 500 Hz: IMU -> complementary filter -> eq. (9) -> mixer.
      if (tick % kAttitudeDiv == 0) {
        const Vec3 w = u.body.state().rate_body_rps;
        const Vec3 gyro = w + Vec3(gyro_noise(rng), gyro_noise(rng), gyro_noise(rng));
        const Vec3 acc = u.body.specificForceBody_mps2() + Vec3(acc_noise(rng), acc_noise(rng), acc_noise(rng));
        // The paper's filter (III-B) assumes the accelerometer sees gravity only; on a
        // thrust-driven vehicle it sees the specific force, so by default the filter is aided
        // with the motion-capture acceleration (ComplementaryFilter::updateCompensated).
        const sk::AttitudeLayerOutput& o = u.stack.stepAttitude(t, sk::ImuReading{0.0, gyro, acc});
        const Vec3 eta = u.body.euler();
        fig.cf_sq_sum += std::pow(o.estimate.roll_rad - eta.x(), 2) + std::pow(o.estimate.pitch_rad - eta.y(), 2);
        fig.cf_samples += 2;
        u.rotor_cmd_N = o.rotor_force_N;  // held until the next attitude tick
      }
      // ---- physics, 1 kHz: rotor lag and eqs. (1)-(2), with linear drag delta.
      if (tick % kPhysicsDiv == 0) {
        const Vec4& f = u.rotors.step(1.0 / 1000.0, u.rotor_cmd_N);
        const Wrench wr = u.geometry.wrenchFromRotorForces(f);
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
        fig.max_tracking_m = std::max(fig.max_tracking_m, (uavs[i].stack.vp.vp().state().p_ned_m - xi).norm());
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

  int takeovers = 0;
  for (const auto& u : uavs) takeovers += u.stack.safe.status().taken_over;
  std::printf("  Safe Module takeovers            %d\n", takeovers);

  const bool ok = takeovers == 0 && through == N && fig.min_interdistance_m > ivp.collision_distance_m - 0.1 &&
                  fig.max_edge_m < ivp.separation_distance_m &&
                  fig.min_clearance_m > 0.0 && fig.max_tracking_m < 0.1 && fig.min_E_J >= 0.0 &&
                  max_shape_err_m < 0.1;
  std::printf("core_demo: %s\n", ok ? "OK" : "FAILED (see figures above)");
  return ok ? 0 : 1;
}
