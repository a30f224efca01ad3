// Properties of the attitude kinematics (rotation.hpp): R(eta) of eq. (5), T(eta) of eq. (4),
// S(a) of eq. (2).
#include <gtest/gtest.h>

#include <random>

#include "swarm_teleop/core/rotation.hpp"

using namespace swarm_teleop::core;

namespace {
Vec3 randomEuler(std::mt19937& rng, double max_pitch = 1.5) {
  std::uniform_real_distribution<double> ang(-kPi, kPi), pitch(-max_pitch, max_pitch);
  return Vec3(ang(rng), pitch(rng), ang(rng));
}
}  // namespace

TEST(Rotation, IsOrthonormalWithUnitDeterminant) {
  std::mt19937 rng(11);
  for (int i = 0; i < 5000; ++i) {
    const Mat3 R = rotationFromEuler(randomEuler(rng, kPi));
    EXPECT_LT((R.transpose() * R - Mat3::Identity()).norm(), 1e-12);
    EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
  }
}

TEST(Rotation, MatchesElementaryProductAndAxes) {
  // Rz(psi) Ry(theta) Rx(phi) and the NED meaning of the angles: positive roll lowers the right
  // side (body y gains +Down), positive pitch raises the nose (body x gains -Down).
  const Mat3 Rr = rotationFromEuler(Vec3(0.3, 0, 0));
  EXPECT_GT((Rr * Vec3::UnitY()).z(), 0.0);
  const Mat3 Rp = rotationFromEuler(Vec3(0, 0.3, 0));
  EXPECT_LT((Rp * Vec3::UnitX()).z(), 0.0);
  const Mat3 Ry = rotationFromEuler(Vec3(0, 0, 0.3));
  EXPECT_GT((Ry * Vec3::UnitX()).y(), 0.0);  // nose turns East
  std::mt19937 rng(12);
  for (int i = 0; i < 1000; ++i) {
    const Vec3 e = randomEuler(rng);
    const Mat3 R = Eigen::AngleAxisd(e(2), Vec3::UnitZ()) * Eigen::AngleAxisd(e(1), Vec3::UnitY()) *
                   Eigen::AngleAxisd(e(0), Vec3::UnitX()).toRotationMatrix();
    EXPECT_LT((rotationFromEuler(e) - R).norm(), 1e-12);
  }
}

TEST(Rotation, EulerRoundTrip) {
  std::mt19937 rng(13);
  for (int i = 0; i < 10000; ++i) {
    const Vec3 e = randomEuler(rng, 1.5);
    const Vec3 back = eulerFromRotation(rotationFromEuler(e));
    EXPECT_NEAR(wrapAngle(back(0) - e(0)), 0.0, 1e-9);
    EXPECT_NEAR(back(1) - e(1), 0.0, 1e-9);
    EXPECT_NEAR(wrapAngle(back(2) - e(2)), 0.0, 1e-9);
  }
}

TEST(Rotation, GimbalLockStillReproducesRotation) {
  std::mt19937 rng(14);
  std::uniform_real_distribution<double> ang(-kPi, kPi);
  for (int i = 0; i < 1000; ++i) {
    const double sgn = (i % 2) ? 1.0 : -1.0;
    const Vec3 e(ang(rng), sgn * kPi / 2.0, ang(rng));
    const Mat3 R = rotationFromEuler(e);
    const Vec3 back = eulerFromRotation(R);
    ASSERT_TRUE(back.allFinite());
    EXPECT_LT((rotationFromEuler(back) - R).norm(), 1e-6);
  }
}

TEST(Rotation, EulerRateMatrixMatchesNumericalDerivative) {
  // Along R(t) = R0 exp(S(w) t), d/dt euler(R(t)) at t = 0 must equal T(eta) w (eq. (4)).
  std::mt19937 rng(15);
  std::uniform_real_distribution<double> rate(-3.0, 3.0);
  const double h = 1e-6;
  for (int i = 0; i < 5000; ++i) {
    const Vec3 e = randomEuler(rng, 1.4);
    const Vec3 w(rate(rng), rate(rng), rate(rng));
    const Mat3 R0 = rotationFromEuler(e);
    const Mat3 Rp = R0 * Eigen::AngleAxisd(w.norm() * h, w.normalized()).toRotationMatrix();
    const Mat3 Rm = R0 * Eigen::AngleAxisd(-w.norm() * h, w.normalized()).toRotationMatrix();
    Vec3 d = eulerFromRotation(Rp) - eulerFromRotation(Rm);
    d(0) = wrapAngle(d(0));
    d(2) = wrapAngle(d(2));
    const Vec3 num = d / (2.0 * h);
    const Vec3 ana = eulerRateMatrix(e) * w;
    EXPECT_LT((num - ana).norm(), 1e-5 * (1.0 + ana.norm())) << "eta " << e.transpose();
  }
}

TEST(Rotation, InverseEulerRateMatrixIsInverseAndBounded) {
  std::mt19937 rng(16);
  for (int i = 0; i < 5000; ++i) {
    const Vec3 e = randomEuler(rng, 1.5);
    EXPECT_LT((eulerRateMatrix(e) * eulerRateMatrixInverse(e) - Mat3::Identity()).norm(), 1e-9);
  }
  // At and next to the singularity T stays finite and bounded, T^{-1} stays exact.
  for (double theta : {kPi / 2.0, -kPi / 2.0, kPi / 2.0 - 1e-12, kPi / 2.0 + 1e-9}) {
    const Mat3 T = eulerRateMatrix(Vec3(0.4, theta, 1.0));
    ASSERT_TRUE(T.allFinite());
    EXPECT_LE(T.cwiseAbs().maxCoeff(), 1.0 / kMinCosPitch + 1e-9);
    EXPECT_TRUE(eulerRateMatrixInverse(Vec3(0.4, theta, 1.0)).allFinite());
  }
}

TEST(Rotation, SkewIsCrossProduct) {
  std::mt19937 rng(17);
  std::normal_distribution<double> n(0.0, 2.0);
  for (int i = 0; i < 1000; ++i) {
    const Vec3 a(n(rng), n(rng), n(rng)), b(n(rng), n(rng), n(rng));
    EXPECT_LT((skew(a) * b - a.cross(b)).norm(), 1e-12);
    EXPECT_LT((skew(a) + skew(a).transpose()).norm(), 1e-15);
  }
}

TEST(Rotation, WrapAngleRange) {
  std::mt19937 rng(18);
  std::uniform_real_distribution<double> big(-100.0, 100.0);
  for (int i = 0; i < 10000; ++i) {
    const double a = big(rng);
    const double w = wrapAngle(a);
    EXPECT_GT(w, -kPi);
    EXPECT_LE(w, kPi);
    EXPECT_NEAR(std::remainder(a - w, 2.0 * kPi), 0.0, 1e-9);
  }
  EXPECT_DOUBLE_EQ(wrapAngle(-kPi), kPi);
  EXPECT_DOUBLE_EQ(wrapAngle(kPi), kPi);
}

TEST(Rotation, ReorthonormalizeRepairsDrift) {
  std::mt19937 rng(19);
  std::normal_distribution<double> n(0.0, 1e-4);
  for (int i = 0; i < 1000; ++i) {
    Mat3 R = rotationFromEuler(randomEuler(rng));
    Mat3 noisy = R;
    for (int k = 0; k < 9; ++k) noisy(k) += n(rng);
    const Mat3 fixed = reorthonormalize(noisy);
    EXPECT_LT((fixed.transpose() * fixed - Mat3::Identity()).norm(), 1e-12);
    EXPECT_LT((fixed - R).norm(), 1e-3);
  }
}

// The shared-trigonometry overloads give bit-identical results to the Vec3 ones, and
// rollPitchFromRotation gives the first two components of eulerFromRotation, gimbal lock included.
TEST(Rotation, SharedTrigOverloadsAreBitIdentical) {
  std::mt19937 rng(21);
  for (int i = 0; i < 5000; ++i) {
    const Vec3 e = (i % 50 == 0) ? Vec3(0.3, ((i / 50) % 2 ? 1.0 : -1.0) * kPi / 2.0, -2.0)
                                 : randomEuler(rng, 1.57);
    const RollPitchTrig rp(e(0), e(1));
    const Mat3 R = rotationFromEuler(e);
    const Mat3 A[3][2] = {{R, rotationFromEuler(rp, e(2))},
                          {eulerRateMatrix(e), eulerRateMatrix(rp)},
                          {eulerRateMatrixInverse(e), eulerRateMatrixInverse(rp)}};
    for (const auto& pair : A)
      for (int k = 0; k < 9; ++k) ASSERT_EQ(pair[0](k), pair[1](k)) << "eta " << e.transpose();
    const Vec3 full = eulerFromRotation(R);
    const Eigen::Vector2d rpb = rollPitchFromRotation(R);
    ASSERT_EQ(full(0), rpb(0));
    ASSERT_EQ(full(1), rpb(1));
  }
}
