// The whole UAV control layer of Section II-B / III-B in closed loop on the rigid-body oracle:
// position control (7)-(8) at 120 Hz -> attitude control (9) at 500 Hz with the complementary
// filter fed by a synthetic IMU (paper's quantisation and ranges, noise, gyro bias) -> mixer ->
// first-order rotor model -> rigid body (1)-(2) at 3 kHz. Also oracle checks of the model itself.
#include <gtest/gtest.h>

#include <cstdio>
#include <random>

#include "swarm_teleop/core/attitude_control.hpp"
#include "swarm_teleop/core/complementary_filter.hpp"
#include "swarm_teleop/core/mixer.hpp"
#include "swarm_teleop/core/position_control.hpp"
#include "swarm_teleop/core/rigid_body_model.hpp"
#include "swarm_teleop/core/rotation.hpp"

using namespace swarm_teleop::core;

namespace {
constexpr double kDeg = kPi / 180.0;
const QuadrotorParams kQuad{};

double quantise(double v, double res, double range) {
  return std::clamp(std::round(v / res) * res, -range, range);
}

// One UAV with the full control stack. Rates: model 3 kHz, attitude 500 Hz (every 6 steps),
// position 120 Hz (every 25 steps).
struct ClosedLoopUav {
  static constexpr double kDt = 1.0 / 3000.0;
  // Filter variant: the paper's (compensate = false, accelerometer read as gravity) or with the
  // motion-capture acceleration removed (updateCompensated; mocap velocity differenced at 120 Hz).
  bool compensate;
  double cf_k;
  // Raw position steps of 2-5 m (no VP in front to smooth them): the softer gains that suit
  // steps (kp 4, kd 3.2, 0.5 rad), not the flight's defaults (kp 8, kd 5.5, 30 deg: tuned to
  // track a VP, they overshoot a raw 5 m step by ~0.9 m).
  PositionControlParams pos_p = [] {
    PositionControlParams p;
    p.kp_p = Vec3::Constant(4.0);
    p.kd_p = Vec3::Constant(3.2);
    p.max_tilt_rad = 0.5;
    return p;
  }();
  PositionController pos{pos_p};
  AttitudeController att{AttitudeControlParams{}};
  ComplementaryFilter cf{[this] {
    ComplementaryFilterParams p;
    p.dt_s = 0.002;
    p.gain_k_per_s = cf_k;
    return p;
  }()};
  Mixer mixer{kQuad};
  RotorModel rotors{kQuad, Vec4::Constant(kQuad.hoverThrust_N() / 4.0)};
  RigidBodyModel model;
  std::mt19937 rng{7};
  std::normal_distribution<double> n{0.0, 1.0};
  Vec3 gyro_bias = Vec3(0.3, -0.2, 0.1) * kDeg;
  AttitudeSetpoint sp;
  Vec4 rotor_cmd = Vec4::Constant(kQuad.hoverThrust_N() / 4.0);
  Vec3 mocap_vel_prev = Vec3::Zero(), mocap_acc = Vec3::Zero();
  long k = 0;
  // Limits seen at every step.
  double max_thrust_sp = 0.0, min_thrust_sp = 1e9, max_tilt_sp = 0.0, max_rotor = 0.0,
         min_rotor = 1e9, max_cf_err = 0.0;
  bool any_nan = false;

  ClosedLoopUav(const RigidBodyState& s0, bool compensate_accel, double k)
      : compensate(compensate_accel), cf_k(k), model(kQuad, s0) {
    mocap_vel_prev = s0.vel_ned_mps;
    const Vec3 e = model.euler();
    cf.reset(e(0), e(1));
    sp.thrust_N = kQuad.hoverThrust_N();
    sp.yaw_rad = e(2);
  }

  void step(const PositionReference& ref, double yaw_sp) {
    const RigidBodyState& s = model.state();
    const Vec3 eta = model.euler();
    if (k % 25 == 0) {  // mocap + position loop
      sp = pos.update(ref, UavState{s.pos_ned_m, s.vel_ned_mps, eta(0), eta(1), eta(2)}, yaw_sp);
      mocap_acc = (s.vel_ned_mps - mocap_vel_prev) / (25.0 * kDt);
      mocap_vel_prev = s.vel_ned_mps;
      max_thrust_sp = std::max(max_thrust_sp, sp.thrust_N);
      min_thrust_sp = std::min(min_thrust_sp, sp.thrust_N);
      max_tilt_sp = std::max(max_tilt_sp, std::acos(std::cos(sp.roll_rad) * std::cos(sp.pitch_rad)));
    }
    if (k % 6 == 0) {  // IMU + attitude loop
      Vec3 gyro, acc;
      const Vec3 f = model.specificForceBody_mps2();
      for (int i = 0; i < 3; ++i) {
        gyro(i) = quantise(s.rate_body_rps(i) + gyro_bias(i) + 0.3 * kDeg * n(rng), 0.586 * kDeg,
                           300.0 * kDeg);
        acc(i) = quantise(f(i) + 0.02 * kGravity_mps2 * n(rng), 0.0039 * kGravity_mps2,
                          2.0 * kGravity_mps2);
      }
      const RollPitchEstimate est =
          compensate ? cf.updateCompensated(gyro, acc, mocap_acc, eta(2)) : cf.update(gyro, acc);
      max_cf_err = std::max({max_cf_err, std::abs(wrapAngle(est.roll_rad - eta(0))),
                             std::abs(est.pitch_rad - eta(1))});
      const AttitudeCommand cmd =
          att.update(sp, AttitudeEstimate{est.roll_rad, est.pitch_rad, eta(2), gyro});
      rotor_cmd = mixer.mix(cmd.thrust_N, cmd.torque_body_Nm).rotor_force_N;
      any_nan |= !cmd.torque_body_Nm.allFinite() || !rotor_cmd.allFinite();
    }
    const Vec4& f = rotors.step(kDt, rotor_cmd);
    max_rotor = std::max(max_rotor, f.maxCoeff());
    min_rotor = std::min(min_rotor, f.minCoeff());
    const Wrench w = mixer.wrenchFromRotorForces(f);
    model.step(kDt, w.thrust_N, w.torque_body_Nm);
    any_nan |= !model.state().pos_ned_m.allFinite() || !model.state().R_body_to_ned.allFinite();
    ++k;
  }
  double t() const { return k * kDt; }
};
}  // namespace

TEST(RigidBodyModel, FreeFallAndHoverMatchAnalytic) {
  std::mt19937 rng(51);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  for (int c = 0; c < 50; ++c) {
    RigidBodyState s0;
    s0.pos_ned_m = Vec3(u(rng), u(rng), u(rng));
    s0.vel_ned_mps = Vec3(u(rng), u(rng), u(rng));
    s0.R_body_to_ned = rotationFromEuler(Vec3(u(rng), 0.5 * u(rng), u(rng)));
    RigidBodyModel fall(kQuad, s0);
    for (int i = 0; i < 1000; ++i) fall.step(0.001, 0.0, Vec3::Zero());
    const Vec3 expect = s0.pos_ned_m + s0.vel_ned_mps + 0.5 * kGravity_mps2 * Vec3::UnitZ();
    EXPECT_LT((fall.state().pos_ned_m - expect).norm(), 1e-9);
    // Thrust m g on a level vehicle (any yaw) cancels gravity: uniform motion, and the ideal
    // accelerometer reads (0, 0, -g).
    RigidBodyState lvl = s0;
    lvl.R_body_to_ned = rotZ(u(rng));
    RigidBodyModel hover(kQuad, lvl);
    for (int i = 0; i < 1000; ++i) hover.step(0.001, kQuad.hoverThrust_N(), Vec3::Zero());
    EXPECT_LT((hover.state().pos_ned_m - (s0.pos_ned_m + s0.vel_ned_mps)).norm(), 1e-9);
    EXPECT_LT((hover.specificForceBody_mps2() - Vec3(0, 0, -kGravity_mps2)).norm(), 1e-12);
  }
}

TEST(RigidBodyModel, TorqueFreeRotationConservesEnergyMomentumAndOrthonormality) {
  std::mt19937 rng(52);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Mat3 J = kQuad.inertia();
  for (int c = 0; c < 20; ++c) {
    RigidBodyState s0;
    s0.R_body_to_ned = rotationFromEuler(Vec3(kPi * u(rng), 1.5 * u(rng), kPi * u(rng)));
    s0.rate_body_rps = 8.0 * Vec3(u(rng), u(rng), u(rng));
    RigidBodyModel m(kQuad, s0);
    const Vec3 L0 = s0.R_body_to_ned * J * s0.rate_body_rps;  // world angular momentum
    const double E0 = m.kineticEnergy_J();
    for (int i = 0; i < 5000; ++i) m.step(0.001, 0.0, Vec3::Zero());  // 5 s
    const RigidBodyState& s = m.state();
    EXPECT_LT((s.R_body_to_ned * J * s.rate_body_rps - L0).norm(), 1e-7 * (1 + L0.norm()));
    EXPECT_NEAR(m.kineticEnergy_J() - 0.5 * kQuad.mass_kg * s.vel_ned_mps.squaredNorm(),
                E0, 1e-7 * (1 + E0));
    EXPECT_LT((s.R_body_to_ned.transpose() * s.R_body_to_ned - Mat3::Identity()).norm(), 1e-12);
  }
  // Constant torque about a principal axis from rest: w = tau / J_ii t, angle = tau / J_ii t^2 / 2.
  RigidBodyModel m(kQuad);
  for (int i = 0; i < 500; ++i) m.step(0.001, kQuad.hoverThrust_N(), Vec3(0, 0, 0.01));
  EXPECT_NEAR(m.state().rate_body_rps.z(), 0.01 / 0.021 * 0.5, 1e-12);
  EXPECT_NEAR(m.euler()(2), 0.5 * 0.01 / 0.021 * 0.25, 1e-9);
}

TEST(RigidBodyModel, BadInputRefusedAndCounted) {
  RigidBodyModel m(kQuad);
  const RigidBodyState before = m.state();
  EXPECT_FALSE(m.step(0.001, NAN, Vec3::Zero()));
  EXPECT_FALSE(m.step(0.001, 10.0, Vec3(0, INFINITY, 0)));
  EXPECT_FALSE(m.step(0.001, 10.0, Vec3::Zero(), Vec3(NAN, 0, 0)));
  EXPECT_FALSE(m.step(0.001, 10.0, Vec3::Zero(), Vec3::Zero(), Vec3(0, 0, -INFINITY)));
  EXPECT_FALSE(m.step(-0.001, 10.0, Vec3::Zero()));
  EXPECT_FALSE(m.step(NAN, 10.0, Vec3::Zero()));
  EXPECT_FALSE(m.step(1.0, 10.0, Vec3::Zero()));
  EXPECT_EQ(m.state().pos_ned_m, before.pos_ned_m);
  EXPECT_EQ(m.health().rejected(), 7u);
  RigidBodyState bad;
  bad.R_body_to_ned(0, 0) = 2.0;
  EXPECT_THROW(RigidBodyModel(kQuad, bad), ParamError);
  bad = RigidBodyState{};
  bad.vel_ned_mps.x() = NAN;
  EXPECT_THROW(RigidBodyModel(kQuad, bad), ParamError);
}

TEST(RotorModel, FirstOrderResponseClampAndHold) {
  std::mt19937 rng(53);
  std::uniform_real_distribution<double> f(-5.0, 15.0);
  for (int c = 0; c < 100; ++c) {
    const Vec4 f0 = Vec4(f(rng), f(rng), f(rng), f(rng)).cwiseMax(0.0).cwiseMin(9.0);
    const Vec4 cmd(f(rng), f(rng), f(rng), f(rng));
    RotorModel r(kQuad, f0);
    for (int i = 0; i < 100; ++i) r.step(0.001, cmd);
    const Vec4 target = cmd.cwiseMax(0.0).cwiseMin(9.0);
    const Vec4 expect = target + (f0 - target) * std::exp(-0.1 / 0.047);
    EXPECT_LT((r.force_N() - expect).norm(), 1e-12);
    r.step(0.001, Vec4(NAN, 0, 0, 0));  // held command: keeps converging to the old target
    EXPECT_LT((r.force_N() - target).norm(), (expect - target).norm() + 1e-15);
    EXPECT_EQ(r.health().non_finite, 1u);
  }
}

namespace {
struct SweepResult {
  double worst_settle = 0.0, worst_overshoot = 0.0;
};
// Step responses from a sweep of start/goal pairs 2-5 m apart (random directions incl. vertical,
// random start yaw and yaw setpoint). Asserts convergence, limits at every step and no NaN.
SweepResult runSweep(bool compensate, double cf_k) {
  std::mt19937 rng(54);
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_real_distribution<double> dist(2.0, 5.0), yaw(-kPi, kPi);
  SweepResult res;
  for (int c = 0; c < 24; ++c) {
    RigidBodyState s0;
    s0.pos_ned_m = Vec3(n(rng), n(rng), -2.0 + 0.5 * n(rng));
    s0.R_body_to_ned = rotZ(yaw(rng));
    ClosedLoopUav uav(s0, compensate, cf_k);
    const Vec3 dir = Vec3(n(rng), n(rng), 0.5 * n(rng)).normalized();
    const Vec3 goal = s0.pos_ned_m + dist(rng) * dir;
    const PositionReference ref{goal, Vec3::Zero(), Vec3::Zero()};
    const double psi_d = yaw(rng);
    double settle = -1.0, overshoot = 0.0;
    while (uav.t() < 12.0) {
      uav.step(ref, psi_d);
      const Vec3 e = goal - uav.model.state().pos_ned_m;
      overshoot = std::max(overshoot, -e.dot(dir));  // beyond the goal along the approach
      if (e.norm() > 0.1) settle = -1.0; else if (settle < 0) settle = uav.t();
    }
    EXPECT_FALSE(uav.any_nan);
    EXPECT_GT(settle, 0.0) << "case " << c << " final error "
                           << (goal - uav.model.state().pos_ned_m).norm();
    EXPECT_LE(uav.max_thrust_sp, uav.pos_p.max_thrust_N);
    EXPECT_GE(uav.min_thrust_sp, uav.pos_p.min_thrust_N);
    EXPECT_LE(uav.max_tilt_sp, uav.pos_p.max_tilt_rad + 1e-12);
    EXPECT_LE(uav.max_rotor, kQuad.rotor_force_max_N);
    EXPECT_GE(uav.min_rotor, kQuad.rotor_force_min_N);
    EXPECT_NEAR(wrapAngle(uav.model.euler()(2) - psi_d), 0.0, 0.02);
    EXPECT_EQ(uav.pos.health().rejected() + uav.att.health().rejected() +
                  uav.cf.health().rejected() + uav.mixer.health().rejected(), 0u);
    res.worst_settle = std::max(res.worst_settle, settle < 0 ? 99.0 : settle);
    res.worst_overshoot = std::max(res.worst_overshoot, overshoot);
  }
  std::printf("closed loop (%s filter, k=%.1f/s): 24 start/goal pairs 2-5 m apart, worst settle "
              "time (0.1 m) %.2f s, worst overshoot %.3f m\n",
              compensate ? "compensated" : "paper", cf_k, res.worst_settle, res.worst_overshoot);
  return res;
}

struct CircleResult {
  double worst = 0.0, rms = 0.0, cf_err = 0.0;
};
CircleResult runCircle(bool compensate, double cf_k) {
  const double r = 2.0, v = 1.0, om = v / r;
  auto refAt = [&](double t) {
    PositionReference ref;
    ref.p_ned_m = Vec3(r * std::cos(om * t), r * std::sin(om * t), -2.0);
    ref.dp_ned_mps = Vec3(-v * std::sin(om * t), v * std::cos(om * t), 0.0);
    ref.ddp_ned_mps2 = -om * om * Vec3(ref.p_ned_m.x(), ref.p_ned_m.y(), 0.0);
    return ref;
  };
  RigidBodyState s0;
  s0.pos_ned_m = refAt(0.0).p_ned_m;
  s0.vel_ned_mps = refAt(0.0).dp_ned_mps;
  ClosedLoopUav uav(s0, compensate, cf_k);
  CircleResult res;
  double sum_sq = 0.0;
  long n = 0;
  while (uav.t() < 30.0) {
    const PositionReference ref = refAt(uav.t());
    uav.step(ref, 0.0);
    if (uav.t() > 5.0) {  // after the start-up transient
      const double e = (ref.p_ned_m - uav.model.state().pos_ned_m).norm();
      res.worst = std::max(res.worst, e);
      sum_sq += e * e;
      ++n;
    }
  }
  EXPECT_FALSE(uav.any_nan);
  EXPECT_LE(uav.max_tilt_sp, uav.pos_p.max_tilt_rad + 1e-12);
  EXPECT_LE(uav.max_rotor, kQuad.rotor_force_max_N);
  res.rms = std::sqrt(sum_sq / n);
  res.cf_err = uav.max_cf_err;
  std::printf("circle r=2 m at 1 m/s (%s filter, k=%.1f/s): worst tracking error %.3f m, RMS "
              "%.3f m, worst cf error %.2f deg\n", compensate ? "compensated" : "paper", cf_k,
              res.worst, res.rms, res.cf_err / kDeg);
  return res;
}
}  // namespace

// Bounds: measured values (printed) plus margin. The paper's filter reads the specific force as
// gravity, which for a drag-free thrust-only vehicle says "level" whatever the tilt; its gain
// must stay small in closed loop (k = 1/s gave 1.5 m overshoot, k = 3/s diverged), and the 0.3
// deg/s gyro bias then costs b/k = 1.5 deg of tilt, i.e. g * 0.026 / kp ~ 0.06 m of offset.
TEST(UavClosedLoop, StepSweepPaperFilter) {
  const SweepResult r = runSweep(false, 0.2);  // measured: settle 3.8 s, overshoot 0.13 m
  EXPECT_LT(r.worst_settle, 5.0);
  EXPECT_LT(r.worst_overshoot, 0.25);
}

TEST(UavClosedLoop, StepSweepCompensatedFilter) {
  const SweepResult r = runSweep(true, 1.0);  // measured: settle 2.75 s, overshoot 0.07 m
  EXPECT_LT(r.worst_settle, 4.0);
  EXPECT_LT(r.worst_overshoot, 0.15);
}

TEST(UavClosedLoop, CirclePaperFilter) {
  // The 0.5 m/s^2 centripetal tilt (2.9 deg) is invisible to the uncompensated accelerometer
  // angle; measured worst 0.14 m.
  EXPECT_LT(runCircle(false, 0.2).worst, 0.2);
}

TEST(UavClosedLoop, CircleCompensatedFilter) {
  // Measured worst 0.034 m, well inside the paper's flight figure (< 5 % of 2 m = 0.1 m, Fig. 8).
  const CircleResult r = runCircle(true, 1.0);
  EXPECT_LT(r.worst, 0.06);
  EXPECT_LT(r.cf_err, 1.0 * kDeg);
}

TEST(UavClosedLoop, SurvivesBadSensorAndReferenceBursts) {
  RigidBodyState s0;
  s0.pos_ned_m = Vec3(0, 0, -2);
  ClosedLoopUav uav(s0, true, 1.0);
  const PositionReference good{Vec3(1, 1, -2), Vec3::Zero(), Vec3::Zero()};
  const PositionReference bad{Vec3(NAN, 0, 0), Vec3::Zero(), Vec3::Zero()};
  std::mt19937 rng(55);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  while (uav.t() < 8.0) {
    uav.step(u(rng) < 0.3 ? bad : good, 0.0);
    if (uav.k % 6 == 1 && u(rng) < 0.05) uav.cf.update(Vec3(NAN, 0, 0), Vec3::Zero());
  }
  ASSERT_FALSE(uav.any_nan);
  EXPECT_GT(uav.pos.health().rejected(), 0u);
  EXPECT_GT(uav.cf.health().rejected(), 0u);
  EXPECT_LT((good.p_ned_m - uav.model.state().pos_ned_m).norm(), 0.1);
}
