// core_demo: the whole architecture of the paper in one process, from the core library and the
// stack alone (no ROS, no LCM, no Bullet): N quadrotor rigid-body models (1)-(2) with rotor lag,
// flying the team the runner flies (stack::Team: each UAV the nodes' own stack, VP (10)-(12) with
// the proximity term (10') and eq. (14) at 150 Hz, position loop (7)-(8) with the mocap tracker at
// 120 Hz, the Safe Module at 250 Hz, complementary filter (III-B) and attitude loop (9) with its
// fallback at 500 Hz); the master side (stack::MasterSide: eq. (15), PSPM and (16)) at 2.5 kHz on
// the device model (3); and a simulated operator, a spring-damper on the device towards a
// scripted target, who pushes the 2 m square of experiment 1 through the 2.5 m gap of a wall and
// lets go.
//
// All loops run on one integer base tick of 1/15000 s (LCM of 2500, 1000, 500, 250, 150, 120 Hz), so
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
#include "swarm_teleop/core/uav_id.hpp"
#include "swarm_teleop/core/velocity_command.hpp"
#include "swarm_teleop/core/vp_integrator.hpp"
#include "swarm_teleop/stack/master_side.hpp"
#include "swarm_teleop/stack/team.hpp"

using namespace swarm_teleop::core;

namespace {

constexpr long kBaseHz = 15000;  // every loop rate divides it
constexpr long kPhysicsDiv = kBaseHz / 1000, kMasterDiv = kBaseHz / 2500, kAttitudeDiv = kBaseHz / 500,
               kSafeDiv = kBaseHz / 250, kVpDiv = kBaseHz / 150, kPositionDiv = kBaseHz / 120;

/// One UAV's plant model (rigid body, rotor lag); its flight stack is the team's.
struct Uav {
  RigidBodyModel body;
  RotorModel rotors;
  Mixer geometry;                   // the plant's rotor geometry (forces -> wrench)
  Vec4 rotor_cmd_N;                 // latest attitude-layer output, held between attitude ticks
};

struct Delayed {  // a message in flight on the master <-> UAV link
  double deliver_s;
  swarm_teleop::core::UavId id;  // no UAV: the master's q(k); else y_i of that UAV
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

struct Options {
  double duration_s = 30.0, delay_s = 0.02, rotate_deg = 0.0;
  bool quiet = false, paper_filter = false;
};

/// False (usage printed) on a bad command line.
bool parseOptions(int argc, char** argv, Options* o) {
  for (int a = 1; a < argc; ++a) {
    if (!std::strcmp(argv[a], "--duration") && a + 1 < argc) o->duration_s = std::atof(argv[++a]);
    else if (!std::strcmp(argv[a], "--delay-ms") && a + 1 < argc) o->delay_s = std::atof(argv[++a]) * 1e-3;
    else if (!std::strcmp(argv[a], "--rotate-deg") && a + 1 < argc) o->rotate_deg = std::atof(argv[++a]);
    else if (!std::strcmp(argv[a], "--quiet")) o->quiet = true;
    else if (!std::strcmp(argv[a], "--paper-filter")) o->paper_filter = true;
    else {
      std::fprintf(stderr, "usage: core_demo [--duration S] [--delay-ms D] [--rotate-deg A] [--paper-filter] [--quiet]\n");
      return false;
    }
  }
  if (!(o->duration_s > 0 && o->duration_s < 1e5) || !(o->delay_s >= 0 && o->delay_s < 10)) {
    std::fprintf(stderr, "core_demo: --duration must be in (0, 1e5) s, --delay-ms in [0, 1e4)\n");
    return false;
  }
  return true;
}

/// Experiment 1's world: the 2 m square (turned by --rotate-deg about its centroid) 6 m South
/// of a wall with a 2.5 m gap at North = 0, and the parameters of every unit.
struct World {
  Formation formation = Formation::square(2.0);
  Vec3 start_offset_ned_m{-6.0, 0.0, -1.5};
  std::vector<Obstacle> obstacles = makeWallWithGap(0.0, 0.2, 0.0, 8.0, 4.0, 0.0, 2.5);
  double wall_far_side_m = 0.1;
  QuadrotorParams quad;
  PspmParams pspm;
  HapticDeviceParams device;
  HapticFeedbackParams feedback;
  swarm_teleop::stack::UavStackParams stack;

  explicit World(const Options& o) {
    const int N = formation.num_agents;
    Vec3 c = Vec3::Zero();
    for (const auto& p : formation.nominal_positions_ned_m) c += p / N;
    const Mat3 Rz = rotZ(o.rotate_deg * kPi / 180.0);
    for (auto& p : formation.nominal_positions_ned_m) p = c + Rz * (p - c);
    VelocityCommandParams cmd;
    feedback.num_agents = N;
    feedback.lambda = cmd.lambda;
    VpParams vp;
    vp.accel_filter_tau_s = 0.01;  // less lag on the p_ddot feed-forward
    ComplementaryFilterParams cf;
    cf.dt_s = 1.0 / 500.0;
    const PositionControlParams pos;  // the core's defaults (kp 8, kd 5.5, 30 deg), as in the flight
    stack.vp.vp = vp;
    stack.vp.teleop = cmd;
    stack.position.control = pos;
    stack.position.tracker.theta = 0.5;
    stack.safe.module.setpoint_nominal_rate_hz = 120.0;
    stack.safe.module.hover_controller = pos;
    // The Safe Module at the stack's default rate (250 Hz, an output every 2nd step), as the
    // system configuration runs it; kSafeDiv schedules it at that rate.
    stack.attitude.filter = cf;
    stack.attitude.filter_aided = !o.paper_filter;
    stack.attitude.control = AttitudeControlParams{};
  }
  Vec3 start_ned_m(int i) const { return formation.nominal_positions_ned_m[i] + start_offset_ned_m; }
  std::vector<Vec3> starts_ned_m() const {
    std::vector<Vec3> s;
    for (int i = 0; i < formation.num_agents; ++i) s.push_back(start_ned_m(i));
    return s;
  }
  std::vector<int> allIds() const {
    std::vector<int> ids;
    for (int i = 1; i <= formation.num_agents; ++i) ids.push_back(i);
    return ids;
  }
};

/// The flight: N UAVs on their rigid-body models, the master and the operator, on one base tick.
class Demo {
 public:
  Demo(const Options& o, const World& w)
      : o_(o), w_(w), N_(w.formation.num_agents), team_(w.stack, w.formation, w.starts_ned_m()),
        device_(w.device), master_(w.pspm, w.feedback, w.allIds(), w.allIds()) {  // III-D: N_t = N_s = all, K_f = 0
    uavs_.reserve(N_);
    const QuadrotorParams& q = w.quad;
    for (int i = 0; i < N_; ++i) {
      RigidBodyState s0;
      s0.pos_ned_m = w.start_ned_m(i);
      uavs_.push_back(Uav{RigidBodyModel(q, s0), RotorModel(q, Vec4::Constant(q.hoverThrust_N() / 4.0)), Mixer(q),
                          Vec4::Constant(q.hoverThrust_N() / 4.0)});
    }
    master_.start(0.0, device_.q_m());
  }

  void run() {
    const long ticks = static_cast<long>(std::llround(o_.duration_s * kBaseHz));
    long progress_next = kBaseHz * 5;
    for (long tick = 0; tick <= ticks; ++tick) {
      const double t = static_cast<double>(tick) / kBaseHz;
      deliver(t);
      if (tick % kMasterDiv == 0) stepMaster(t);
      if (tick % kVpDiv == 0) stepVp(t);
      for (int i = 0; i < N_; ++i) stepUav(i, tick, t);
      if (tick % (kBaseHz / 100) == 0 && t > 0.5) observe();
      if (!o_.quiet && tick == progress_next) {
        progress(t);
        progress_next += kBaseHz * 5;
      }
    }
  }

  /// Prints the figures; true when the flight met the paper's outcomes.
  bool report() const;

 private:
  /// The network: deliver what is due (FIFO with a constant delay keeps order).
  void deliver(double t) {
    while (!link_.empty() && link_.front().deliver_s <= t) {
      const Delayed m = link_.front();
      link_.pop_front();
      if (!m.id.isUav()) {
        for (int i = 0; i < N_; ++i) team_.uav(i).vp.observeMasterCommand(t, m.a);  // q(k) to the control set
      } else {
        master_.receive(t, HapticFeedbackSample{m.id, m.seq, m.a, m.b});
        master_.applyFeedback(t, device_.q_m());
      }
    }
  }
  /// Master loop, 2.5 kHz: eq. (16) on the device (3), the human a spring-damper.
  void stepMaster(double t) {
    const double human_k_Npm = 150.0, human_b_Nspm = 4.0, push_s = 17.0;
    const Vec3 tau = master_.step(t, device_.q_m(), device_.qdot_mps());
    const Vec3 human_f = human_k_Npm * (operatorTarget_m(t, push_s) - device_.q_m()) - human_b_Nspm * device_.qdot_mps();
    const Vec3 q_before = device_.q_m();
    device_.step(tau, human_f);
    fig_.energy_in_J += human_f.dot(device_.q_m() - q_before);  // f held over the step: exact work
    fig_.min_E_J = std::min(fig_.min_E_J, master_.pspm().E_J());
  }
  /// VP layer, 150 Hz: eq. (14), (10)-(12) and (10') for the team; y_i to the master.
  void stepVp(double t) {
    link_.push_back({t + o_.delay_s, swarm_teleop::core::UavId(), device_.q_m(), Vec3::Zero(), 0});
    team_.stepVps(t, w_.obstacles);
    for (int i = 0; i < N_; ++i) {
      const swarm_teleop::stack::VpLayerOutput& o = team_.vpOutput(i);
      if (o.send_y) link_.push_back({t + o_.delay_s, o.y.id, o.y.vel_ned_mps, o.y.obstacle_ned_mps, o.y.seq});
    }
  }
  /// One UAV's position (120 Hz), Safe Module (250 Hz), attitude (500 Hz) and physics (1 kHz).
  void stepUav(int i, long tick, double t) {
    namespace sk = swarm_teleop::stack;
    Uav& u = uavs_[i];
    sk::UavStack& stack = team_.uav(i);
    if (tick % kPositionDiv == 0) {  // mocap (the true pose here) -> tracker -> eqs. (7)-(8)
      stack.observeMocap(t, t, u.body.state().pos_ned_m, u.body.euler());
      const sk::PositionLayerOutput& o = stack.stepPosition(t);
      if (o.valid) stack.deliverSetpoint(t, o.setpoint);
    }
    if (tick % kSafeDiv == 0) stack.stepSafe(t);  // kBaseHz / kSafeDiv == stack.safe.rate_hz (checked at start)
    if (tick % kAttitudeDiv == 0) {  // IMU -> complementary filter -> eq. (9) -> mixer
      const Vec3 w = u.body.state().rate_body_rps;
      const Vec3 gyro = w + Vec3(gyro_noise_(rng_), gyro_noise_(rng_), gyro_noise_(rng_));
      const Vec3 acc = u.body.specificForceBody_mps2() + Vec3(acc_noise_(rng_), acc_noise_(rng_), acc_noise_(rng_));
      // The paper's filter (III-B) assumes the accelerometer sees gravity only; on a
      // thrust-driven vehicle it sees the specific force, so by default the filter is aided
      // with the motion-capture acceleration (ComplementaryFilter::updateCompensated).
      const sk::AttitudeLayerOutput& o = stack.stepAttitude(t, sk::ImuReading{0.0, gyro, acc, t});
      const Vec3 eta = u.body.euler();
      fig_.cf_sq_sum += std::pow(o.estimate.roll_rad - eta.x(), 2) + std::pow(o.estimate.pitch_rad - eta.y(), 2);
      fig_.cf_samples += 2;
      u.rotor_cmd_N = o.rotor_force_N;  // held until the next attitude tick
    }
    if (tick % kPhysicsDiv == 0) {  // rotor lag and eqs. (1)-(2), with linear drag delta
      const Vec4& f = u.rotors.step(1.0 / 1000.0, u.rotor_cmd_N);
      const Wrench wr = u.geometry.wrenchFromRotorForces(f);
      u.body.step(1.0 / 1000.0, wr.thrust_N, wr.torque_body_Nm, -0.05 * u.body.state().vel_ned_mps);
    }
  }
  /// The figures at 100 Hz.
  void observe() {
    for (const auto& e : w_.formation.edges) {
      const double d = (uavs_[e.i].body.state().pos_ned_m - uavs_[e.j].body.state().pos_ned_m).norm();
      fig_.max_edge_m = std::max(fig_.max_edge_m, d);
    }
    for (int i = 0; i < N_; ++i) {
      const Vec3 xi = uavs_[i].body.state().pos_ned_m;
      for (int j = i + 1; j < N_; ++j)
        fig_.min_interdistance_m = std::min(fig_.min_interdistance_m, (xi - uavs_[j].body.state().pos_ned_m).norm());
      for (const auto& ob : w_.obstacles) fig_.min_clearance_m = std::min(fig_.min_clearance_m, ob.distance_m(xi));
      fig_.max_tracking_m = std::max(fig_.max_tracking_m, (team_.vpPosition(i) - xi).norm());
    }
  }
  void progress(double t) const {
    double mean_north = 0;
    for (const auto& u : uavs_) mean_north += u.body.state().pos_ned_m.x() / N_;
    std::fprintf(stderr, "[core_demo] t=%5.1f s  team north=%6.2f m  q=%.3f m  E=%.3f J\n", t, mean_north,
                 device_.q_m().x(), master_.pspm().E_J());
  }

  const Options& o_;
  const World& w_;
  const int N_;
  swarm_teleop::stack::Team team_;          // the N stacks, their exchange and the proximity term
  std::vector<Uav> uavs_;                   // the plant, one per UAV
  HapticDeviceModel device_;
  swarm_teleop::stack::MasterSide master_;  // eq. (15), PSPM, (16)
  std::mt19937 rng_{7};
  std::normal_distribution<double> gyro_noise_{0.0, 0.003}, acc_noise_{0.0, 0.05};
  std::deque<Delayed> link_;
  Figures fig_;
};

bool Demo::report() const {
  int through = 0;
  double max_shape_err_m = 0.0;
  for (const auto& u : uavs_) through += u.body.state().pos_ned_m.x() > w_.wall_far_side_m + 0.5;
  for (const auto& e : w_.formation.edges) {
    const double d = (uavs_[e.i].body.state().pos_ned_m - uavs_[e.j].body.state().pos_ned_m).norm();
    max_shape_err_m = std::max(max_shape_err_m, std::abs(d - e.desired_m));
  }
  const double cf_rms_deg = std::sqrt(fig_.cf_sq_sum / std::max(1L, fig_.cf_samples)) * 180.0 / kPi;
  const InterVpParams& ivp = w_.stack.vp.vp.inter_vp;
  std::printf("core_demo: %d UAVs, %.1f s simulated, network delay %.0f ms\n", N_, o_.duration_s, o_.delay_s * 1e3);
  std::printf("  through the 2.5 m gap            %d / %d\n", through, N_);
  std::printf("  min inter-UAV distance           %.3f m  (collision distance %.2f m)\n", fig_.min_interdistance_m, ivp.collision_distance_m);
  std::printf("  max edge distance                %.3f m  (separation distance %.2f m)\n", fig_.max_edge_m, ivp.separation_distance_m);
  std::printf("  min UAV-obstacle clearance       %.3f m  (UAV radius %.2f m)\n", fig_.min_clearance_m, w_.stack.vp.vp.obstacle.collision_margin_m);
  std::printf("  max VP-UAV tracking error        %.3f m  (paper: < 0.1 m)\n", fig_.max_tracking_m);
  std::printf("  square restored, max edge error  %.3f m\n", max_shape_err_m);
  std::printf("  min energy reservoir E(k)        %.4f J  (E_max %.2f J)\n", fig_.min_E_J, w_.pspm.E_max_J);
  std::printf("  master energy in  int f^T qdot   %.4f J  (eq. 17: >= -d^2)\n", fig_.energy_in_J);
  std::printf("  PSPM updates: %llu passed through, %llu modulated\n",
              static_cast<unsigned long long>(master_.pspm().passThroughCount()),
              static_cast<unsigned long long>(master_.pspm().modulatedCount()));
  std::printf("  complementary filter RMS error   %.3f deg\n", cf_rms_deg);
  int takeovers = 0;
  for (int i = 0; i < N_; ++i) takeovers += team_.uav(i).safe.status().taken_over;
  std::printf("  Safe Module takeovers            %d\n", takeovers);
  const bool ok = takeovers == 0 && through == N_ && fig_.min_interdistance_m > ivp.collision_distance_m - 0.1 &&
                  fig_.max_edge_m < ivp.separation_distance_m && fig_.min_clearance_m > 0.0 &&
                  fig_.max_tracking_m < 0.1 && fig_.min_E_J >= 0.0 && max_shape_err_m < 0.1;
  std::printf("core_demo: %s\n", ok ? "OK" : "FAILED (see figures above)");
  return ok;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  if (!parseOptions(argc, argv, &o)) return 2;
  const World world(o);
  if (static_cast<double>(kBaseHz / kSafeDiv) != world.stack.safe.rate_hz) {
    std::fprintf(stderr, "core_demo: the Safe Module's rate %.1f Hz is not the schedule's %ld Hz\n",
                 world.stack.safe.rate_hz, kBaseHz / kSafeDiv);
    return 1;
  }
  Demo demo(o, world);
  demo.run();
  return demo.report() ? 0 : 1;
}
