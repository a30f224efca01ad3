// Tests of the device model (3) (haptic_device_model.hpp).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "swarm_teleop/core/haptic_device_model.hpp"

using namespace swarm_teleop::core;

namespace {
Vec3 rnd(std::mt19937& rng, double a) {
  std::uniform_real_distribution<double> u(-a, a);
  return Vec3(u(rng), u(rng), u(rng));
}
}  // namespace

TEST(HapticDeviceModel, MassMatrixSpdMildAndDerivativeMatchesFiniteDifference) {
  HapticDeviceModel dev(HapticDeviceParams{});
  std::mt19937 rng(41);
  double worst = 0.0, mmin = 1e9, mmax = 0.0;
  for (int n = 0; n < 5000; ++n) {
    const Vec3 q = rnd(rng, 0.07);
    const Mat3 m = dev.massMatrix(q);
    ASSERT_LT((m - m.transpose()).norm(), 1e-15);
    const Eigen::SelfAdjointEigenSolver<Mat3> es(m);
    mmin = std::min(mmin, es.eigenvalues().minCoeff());
    mmax = std::max(mmax, es.eigenvalues().maxCoeff());
    ASSERT_GT(es.eigenvalues().minCoeff(), 0.2);
    ASSERT_LT(es.eigenvalues().maxCoeff(), 0.36);
    const double h = 1e-6;
    for (int k = 0; k < 3; ++k) {
      Vec3 e = Vec3::Zero();
      e(k) = h;
      const Mat3 fd = (dev.massMatrix(q + e) - dev.massMatrix(q - e)) / (2 * h);
      worst = std::max(worst, (fd - dev.massDerivative(q, k)).norm());
      ASSERT_LT((fd - dev.massDerivative(q, k)).norm(), 1e-8);
    }
  }
  std::printf("[device] eig(M) in [%.4f, %.4f] kg over the workspace; |dM/dq - FD| <= %.2g\n",
              mmin, mmax, worst);
}

// M_dot - 2C is skew-symmetric (C from Christoffel symbols); M_dot by finite differences.
TEST(HapticDeviceModel, MdotMinus2CIsSkewSymmetric) {
  HapticDeviceModel dev(HapticDeviceParams{});
  std::mt19937 rng(42);
  double worst = 0.0, cnorm = 0.0;
  for (int n = 0; n < 5000; ++n) {
    const Vec3 q = rnd(rng, 0.06);
    const Vec3 qd = rnd(rng, 2.0);
    const double h = 1e-7;
    const Mat3 mdot = (dev.massMatrix(q + h * qd) - dev.massMatrix(q - h * qd)) / (2 * h);
    const Mat3 c = dev.coriolisMatrix(q, qd);
    const Mat3 s = mdot - 2.0 * c;
    worst = std::max(worst, (s + s.transpose()).norm());
    cnorm = std::max(cnorm, c.norm());
    ASSERT_LT((s + s.transpose()).norm(), 1e-7);
    // hence x^T (M_dot - 2C) x = 0 for every x
    const Vec3 x = rnd(rng, 1.0);
    ASSERT_NEAR(x.dot(s * x), 0.0, 1e-7);
  }
  EXPECT_GT(cnorm, 0.05);  // C is not trivial
  std::printf("[device] max |(Mdot-2C) + (Mdot-2C)^T| = %.2g, max |C| = %.3f kg/s\n", worst,
              cnorm);
}

// Free motion inside the workspace conserves kappa (RK4 accuracy); with forces, the work of
// tau + f over each ZOH step equals the kinetic-energy change (passivity identity of Sec. II-B).
TEST(HapticDeviceModel, EnergyBalanceOfModel3) {
  HapticDeviceParams p;
  p.wall_stiffness_Npm = 0.0;  // no walls: pure (3)
  p.wall_damping_Nspm = 0.0;
  HapticDeviceModel dev(p);
  std::mt19937 rng(43);
  double worst_free = 0.0, worst_forced = 0.0;
  for (int n = 0; n < 200; ++n) {
    dev.setState(rnd(rng, 0.04), rnd(rng, 0.3));
    const double k0 = dev.kineticEnergy_J();
    for (int k = 0; k < 250; ++k) dev.step(Vec3::Zero(), Vec3::Zero());
    worst_free = std::max(worst_free, std::abs(dev.kineticEnergy_J() - k0) / k0);
    ASSERT_LT(std::abs(dev.kineticEnergy_J() - k0), 1e-9 * k0 + 1e-15);
    dev.setState(rnd(rng, 0.03), rnd(rng, 0.2));
    double work = 0.0;
    const double ka = dev.kineticEnergy_J();
    for (int k = 0; k < 500; ++k) {
      const Vec3 tau = rnd(rng, 3.0), f = rnd(rng, 3.0);
      const Vec3 q0 = dev.q_m();
      dev.step(tau, f);
      work += (tau + f).dot(dev.q_m() - q0);
    }
    const double err = std::abs(dev.kineticEnergy_J() - ka - work);
    worst_forced = std::max(worst_forced, err);
    ASSERT_LT(err, 1e-8);
  }
  std::printf("[device] free-motion rel. kappa drift %.2g; |dkappa - work| %.2g J\n", worst_free,
              worst_forced);
}

TEST(HapticDeviceModel, WallsKeepTheDeviceNearTheCubeAndArePassive) {
  HapticDeviceModel dev(HapticDeviceParams{});
  std::mt19937 rng(44);
  double max_pen = 0.0;
  for (int n = 0; n < 40; ++n) {
    dev.setState(rnd(rng, 0.05), rnd(rng, 1.0));
    double work = 0.0;
    const double e0 = dev.kineticEnergy_J() + dev.wallPotential_J(dev.q_m());
    for (int k = 0; k < 2500; ++k) {
      // a bounded force pushing towards a random wall
      const Vec3 f = (k / 500 % 2 ? 1.0 : -1.0) * Vec3(4.0, -3.0, 2.0) + rnd(rng, 1.0);
      const Vec3 q0 = dev.q_m();
      dev.step(Vec3::Zero(), f);
      work += f.dot(dev.q_m() - q0);
      const double stored = dev.kineticEnergy_J() + dev.wallPotential_J(dev.q_m());
      // passive: stored(T) - stored(0) <= work of the external force (walls dissipate)
      ASSERT_LE(stored - e0, work + 1e-9);
      max_pen = std::max(max_pen, dev.q_m().cwiseAbs().maxCoeff() - 0.06);
    }
  }
  EXPECT_GT(max_pen, 0.0);      // the walls were hit
  EXPECT_LT(max_pen, 0.01);     // stiff: < 1 cm even for ~2 m/s impacts
  std::printf("[device] max wall penetration %.2f mm\n", 1e3 * max_pen);
}

TEST(HapticDeviceModel, ForceLimitSaturatesAndReports) {
  HapticDeviceModel dev(HapticDeviceParams{});
  std::mt19937 rng(45);
  std::uint64_t sat = 0;
  for (int k = 0; k < 5000; ++k) {
    const Vec3 tau = rnd(rng, 12.0);
    dev.step(tau, Vec3::Zero());
    const bool s = tau.norm() > 10.0;
    sat += s;
    ASSERT_EQ(dev.lastSaturated(), s);
    ASSERT_LE(dev.appliedTau_N().norm(), 10.0 * (1 + 1e-12));
    if (s) {
      ASSERT_LT((dev.appliedTau_N().normalized() - tau.normalized()).norm(), 1e-12);
    } else {
      ASSERT_EQ(dev.appliedTau_N(), tau);
    }
  }
  EXPECT_EQ(dev.saturationCount(), sat);
  EXPECT_GT(sat, 100u);
}

TEST(HapticDeviceModel, BadInputAndParameters) {
  HapticDeviceModel dev(HapticDeviceParams{});
  const double nan = std::nan("");
  dev.setState(Vec3(0.01, 0, 0), Vec3::Zero());
  dev.step(Vec3(nan, 0, 0), Vec3(0, INFINITY, 0));
  EXPECT_EQ(dev.health().non_finite, 2u);
  EXPECT_TRUE(dev.q_m().allFinite());
  EXPECT_EQ(dev.appliedTau_N(), Vec3::Zero());
  dev.setState(Vec3(nan, 0, 0), Vec3::Zero());
  EXPECT_EQ(dev.health().non_finite, 3u);
  EXPECT_EQ(dev.q_m()(0), 0.01);
  auto expectKey = [](HapticDeviceParams p, const char* key) {
    try {
      HapticDeviceModel d(p);
      FAIL() << key;
    } catch (const ParamError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  };
  HapticDeviceParams p;
  p.mass_kg(1) = -1;
  expectKey(p, "device.mass_kg[1]");
  p = HapticDeviceParams{};
  p.force_limit_N = 0;
  expectKey(p, "device.force_limit_N");
  p = HapticDeviceParams{};
  p.dt_s = nan;
  expectKey(p, "device.dt_s");
  p = HapticDeviceParams{};
  p.substeps = 0;
  expectKey(p, "device.substeps");
  p = HapticDeviceParams{};
  p.wall_stiffness_Npm = -1;
  expectKey(p, "device.wall_stiffness_Npm");
  p = HapticDeviceParams{};
  p.half_edge_m = INFINITY;
  expectKey(p, "device.half_edge_m");
}
