// core::RotorFaultDetector on the rotational dynamics of eq. (2) driven through the motor lag:
// no fault for a healthy vehicle (any commands), none for a torque deficit just below the
// threshold, a fault for one just above it after the persistence, a lost rotor caught fast,
// and nothing judged while `judge` is false.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "swarm_teleop/core/mixer.hpp"
#include "swarm_teleop/core/rotor_fault_detector.hpp"

using namespace swarm_teleop::core;

namespace {

/// Integrates J w_dot = tau - w x (J w) at 1 kHz substeps with the rotor forces lagging their
/// commands, plus a disturbance torque; the detector runs at 500 Hz on the exact gyro.
struct Bench {
  QuadrotorParams q;
  Mixer mixer{q};
  RotorFaultParams p;
  Vec3 w = Vec3::Zero();
  Vec4 f;
  double t = 0.0;
  explicit Bench(const RotorFaultParams& params = RotorFaultParams{}) : p(params), f(Vec4::Constant(q.hoverThrust_N() / 4.0)) {}

  /// Runs [t, t + T) with commands cmd(t), a torque disturbance d(t) and rotor `dead` (-1: none)
  /// giving no force; returns the fault time (NaN: none).
  template <typename Cmd, typename Dist>
  double run(RotorFaultDetector* det, double T, Cmd cmd, Dist d, int dead = -1, bool judge = true) {
    const double dt_att = 1.0 / 500.0, dt_sub = dt_att / 20.0;
    const Mat3 J = q.inertia();
    const double t_end = t + T;
    while (t < t_end - 1e-12) {
      const Vec4 c = cmd(t);
      if (det->step(t, w, c, judge) && std::isnan(fault_s)) fault_s = det->faultTime_s();
      for (int k = 0; k < 20; ++k) {
        f += (1.0 - std::exp(-dt_sub / q.motor_time_constant_s)) * (c - f);
        Vec4 fa = f;
        if (dead >= 0) fa(dead) = 0.0;
        const Vec3 tau = mixer.wrenchFromRotorForces(fa).torque_body_Nm + d(t);
        w += dt_sub * J.inverse() * (tau - w.cross(J * w));
        t += dt_sub;
      }
    }
    return fault_s;
  }
  double fault_s = std::nan("");
};

Vec4 hover(const QuadrotorParams& q) { return Vec4::Constant(q.hoverThrust_N() / 4.0); }

}  // namespace

TEST(RotorFaultDetector, HealthyVehicleNeverFaultsWhateverTheCommands) {
  Bench b;
  RotorFaultDetector det(b.p, b.q);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0.5, 5.0);
  Vec4 c = hover(b.q);
  double next = 0.0;
  auto cmd = [&](double t) {  // steps of the commands every 50 ms, within the rotors' range
    if (t >= next) {
      c = Vec4(u(rng), u(rng), u(rng), u(rng));
      next += 0.05;
    }
    return c;
  };
  b.run(&det, 5.0, cmd, [](double) { return Vec3::Zero(); });
  EXPECT_FALSE(det.faulted());
  // The model is exact here: what remains is the discretisation at 500 Hz of violent commands.
  EXPECT_LT(det.maxResidual_Nm(), 0.1 * b.p.torque_threshold_Nm);
}

TEST(RotorFaultDetector, TorqueDeficitJustBelowTheThresholdNotAbove) {
  for (double factor : {0.9, 1.1}) {
    SCOPED_TRACE(factor);
    Bench b;
    RotorFaultDetector det(b.p, b.q);
    const double thr = b.p.torque_threshold_Nm;
    auto cmd = [&](double) { return hover(b.q); };
    auto d = [&](double t) { return t >= 1.0 ? Vec3(0.0, -factor * thr, 0.0) : Vec3::Zero(); };
    const double tf = b.run(&det, 3.0, cmd, d);
    if (factor < 1.0) {
      EXPECT_FALSE(det.faulted()) << "fault at " << tf;
    } else {
      ASSERT_TRUE(det.faulted());
      // The filter reaches the threshold after -tau ln(1 - 1/1.1) ~ 2.4 tau, then the persistence.
      const double settle = -b.p.filter_tau_s * std::log(1.0 - 1.0 / factor);
      EXPECT_GE(tf - 1.0, b.p.persistence_s + settle - 0.004);
      EXPECT_LE(tf - 1.0, b.p.persistence_s + settle + 0.006);
    }
  }
}

TEST(RotorFaultDetector, LostRotorCaughtWithin40msAndNothingJudgedWhenTold) {
  for (int rotor = 0; rotor < 4; ++rotor) {
    SCOPED_TRACE(rotor);
    Bench b;
    RotorFaultDetector det(b.p, b.q);
    auto cmd = [&](double) { return hover(b.q); };
    auto none = [](double) { return Vec3::Zero(); };
    b.run(&det, 1.0, cmd, none);
    const double tf = b.run(&det, 0.5, cmd, none, rotor);
    ASSERT_TRUE(det.faulted());
    EXPECT_LE(tf - 1.0, 0.04);
  }
  // Not judging (motors off, IMU stale): no fault, and judging resumes cleanly.
  Bench b;
  RotorFaultDetector det(b.p, b.q);
  auto cmd = [&](double) { return hover(b.q); };
  auto none = [](double) { return Vec3::Zero(); };
  b.run(&det, 0.5, cmd, none, 0, /*judge=*/false);
  EXPECT_FALSE(det.faulted());
  // Disabled: never.
  RotorFaultParams off;
  off.enabled = false;
  Bench c(off);
  RotorFaultDetector det_off(off, c.q);
  c.run(&det_off, 0.5, cmd, none, 0);
  EXPECT_FALSE(det_off.faulted());
}

TEST(RotorFaultDetector, RepeatedSampleAndBadInputAreNotNews) {
  QuadrotorParams q;
  RotorFaultDetector det(RotorFaultParams{}, q);
  det.step(0.0, Vec3::Zero(), hover(q), true);
  det.step(0.002, Vec3::Zero(), hover(q), true);
  det.step(0.002, Vec3(5.0, 0.0, 0.0), hover(q), true);  // same sample time: ignored
  det.step(0.004, Vec3(NAN, 0.0, 0.0), hover(q), true);  // non-finite: ignored
  EXPECT_FALSE(det.faulted());
  EXPECT_LT(det.maxResidual_Nm(), 1e-9);
  RotorFaultParams bad;
  bad.torque_threshold_Nm = 0.0;
  EXPECT_THROW(RotorFaultDetector(bad, q), ParamError);
}
