// Property tests of the proximity potential phi^p between VPs (10'), and of its use in the VP's
// right-hand side: gradients against finite differences of the values, exact zero at and beyond
// the range and C^1 there, saturation, exact antisymmetry (a pair's forces cancel), no energy
// created over a closed path (the term is conservative), its peers' bad entries counted, and
// parameter errors naming the key.
#include "swarm_teleop/core/proximity_potential.hpp"
#include "swarm_teleop/core/vp_integrator.hpp"

#include <gtest/gtest.h>

#include "core/test_support.hpp"

#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <random>

using namespace swarm_teleop::core;
using swarm_teleop::core::testing::randomUnit;

namespace {

double uni(std::mt19937& rng, double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); }

ProximityParams randomParams(std::mt19937& rng) {
  ProximityParams p;
  p.distance_m = uni(rng, 0.0, 1.5);
  p.range_m = p.distance_m + uni(rng, 0.1, 2.0);
  p.gain_m4ps = uni(rng, 0.002, 0.2);
  p.max_gradient_mps = uni(rng, 1.0, 50.0);
  return p;
}

std::string errorOf(const std::function<void()>& f) {
  try { f(); } catch (const ParamError& e) { return e.what(); }
  return "";
}

/// V^p of VP i at p among the peers: the sum of psi over the pairs.
double pairSum(const ProximityPotential& pot, const Vec3& p, const std::vector<Vec3>& peers) {
  double v = 0.0;
  for (const Vec3& q : peers) v += pot.valueOfDistance((p - q).norm());
  return v;
}
Vec3 pairGradient(const ProximityPotential& pot, const Vec3& p, const std::vector<Vec3>& peers) {
  Vec3 g = Vec3::Zero();
  for (const Vec3& q : peers) g += pot.gradient(p - q);
  return g;
}

}  // namespace

TEST(ProximityPotential, GradientMatchesFiniteDifferencesOfValue) {
  std::mt19937 rng(31);
  double worst = 0.0;
  int checked = 0;
  for (int c = 0; c < 200; ++c) {
    const ProximityParams prm = randomParams(rng);
    const ProximityPotential pot(prm);
    for (int k = 0; k < 25; ++k) {
      const double r = uni(rng, 0.01, prm.range_m + 0.5);
      if (std::abs(r - pot.saturationDistance_m()) < 1e-3 || std::abs(r - prm.range_m) < 1e-3) continue;  // the C^1 kinks
      const Vec3 pj = 10.0 * Vec3(uni(rng, -1, 1), uni(rng, -1, 1), uni(rng, -1, 1));
      const Vec3 pi = pj + r * randomUnit(rng);
      const Vec3 g = pot.gradient(pi - pj);
      const double h = 1e-6;
      for (int a = 0; a < 3; ++a) {
        Vec3 e = Vec3::Zero();
        e[a] = h;
        const double fd = (pot.valueOfDistance((pi + e - pj).norm()) - pot.valueOfDistance((pi - e - pj).norm())) / (2 * h);
        const double err = std::abs(fd - g[a]) / (1.0 + std::abs(g[a]));
        worst = std::max(worst, err);
        ASSERT_LT(err, 1e-4) << "case " << c << " r " << r << " axis " << a;
      }
      ++checked;
    }
  }
  std::printf("phi^p: %d points, worst relative FD error %.2e\n", checked, worst);
  EXPECT_GT(checked, 4000);
}

TEST(ProximityPotential, ExactlyZeroAtAndBeyondRangeAndC1There) {
  std::mt19937 rng(32);
  for (int c = 0; c < 200; ++c) {
    const ProximityParams prm = randomParams(rng);
    const ProximityPotential pot(prm);
    for (double r : {prm.range_m, prm.range_m + 1e-9, prm.range_m + 0.3, 1e6}) {
      EXPECT_EQ(pot.valueOfDistance(r), 0.0);
      EXPECT_EQ(pot.derivativeOfDistance(r), 0.0);
      EXPECT_EQ(pot.gradient(Vec3(r, 0, 0)), Vec3::Zero());
    }
    // C^1 at R: from inside, the slope goes to 0 linearly and the value quadratically.
    const double D = prm.range_m - prm.distance_m;
    const double s1 = pot.derivativeOfDistance(prm.range_m - 1e-6 * D), s2 = pot.derivativeOfDistance(prm.range_m - 1e-7 * D);
    EXPECT_NEAR(s1 / s2, 10.0, 0.01);
    EXPECT_NEAR(pot.valueOfDistance(prm.range_m - 1e-6 * D) / pot.valueOfDistance(prm.range_m - 1e-7 * D), 100.0, 0.1);
    EXPECT_GT(pot.valueOfDistance(prm.range_m - 0.5 * (prm.range_m - prm.distance_m)), 0.0);  // and acts inside
  }
}

TEST(ProximityPotential, RepulsiveMonotoneSaturatedAndFiniteAtCoincidence) {
  std::mt19937 rng(33);
  for (int c = 0; c < 200; ++c) {
    const ProximityParams prm = randomParams(rng);
    const ProximityPotential pot(prm);
    double last = 0.0;
    for (double r = prm.range_m; r >= 0.0; r -= 1e-3) {  // stepping inward: the push only grows
      const double d = pot.derivativeOfDistance(r);
      ASSERT_LE(d, 0.0);
      ASSERT_LE(d, last + 1e-12) << "r " << r;
      ASSERT_GE(d, -prm.max_gradient_mps);
      last = d;
    }
    EXPECT_EQ(pot.derivativeOfDistance(pot.saturationDistance_m()), -prm.max_gradient_mps);
    EXPECT_EQ(pot.derivativeOfDistance(0.0), -prm.max_gradient_mps);
    EXPECT_GT(pot.saturationDistance_m(), prm.distance_m);
    EXPECT_LT(pot.saturationDistance_m(), prm.range_m);
    const Vec3 g0 = pot.gradient(Vec3::Zero(), Vec3::UnitY());
    EXPECT_TRUE(g0.allFinite());
    EXPECT_NEAR(g0.norm(), prm.max_gradient_mps, 1e-12);
  }
}

// The pair's two forces are exact negatives: the internal forces of (10') cancel in the team's sum.
TEST(ProximityPotential, PairForcesCancelExactly) {
  std::mt19937 rng(34);
  const ProximityPotential pot;
  for (int c = 0; c < 10000; ++c) {
    const Vec3 pi = 5.0 * Vec3(uni(rng, -1, 1), uni(rng, -1, 1), uni(rng, -1, 1));
    const Vec3 pj = pi + uni(rng, 0.0, 1.5) * randomUnit(rng);
    const Vec3 tie = randomUnit(rng);
    ASSERT_EQ(pot.gradient(pi - pj, tie), Vec3(-pot.gradient(pj - pi, -tie))) << "case " << c;
  }
}

// Conservative: moving one VP around a closed path among fixed peers, the work of u^p is zero
// (to the quadrature's error), and along an open path it equals the drop of V^p, with a loop
// that enters the range and the barrier and saturates. A curl in the field would show here.
TEST(ProximityPotential, NoEnergyCreatedOverAClosedPath) {
  std::mt19937 rng(35);
  const ProximityPotential pot;
  double worst_closed = 0.0, largest_open = 0.0;
  for (int c = 0; c < 100; ++c) {
    std::vector<Vec3> peers;
    for (int k = 0; k < 4; ++k) peers.push_back(Vec3(uni(rng, -1, 1), uni(rng, -1, 1), uni(rng, -0.3, 0.3)));
    // A random smooth closed loop (a Lissajous curve) around and through the peers' ranges.
    const Vec3 a = uni(rng, 0.8, 1.6) * randomUnit(rng), b = uni(rng, 0.8, 1.6) * randomUnit(rng);
    const Vec3 o(uni(rng, -0.3, 0.3), uni(rng, -0.3, 0.3), uni(rng, -0.2, 0.2));
    const int m = 1 + static_cast<int>(rng() % 3);
    auto path = [&](double s) { return Vec3(o + a * std::cos(s) + b * std::sin(m * s)); };
    const int n = 200000;
    double work = 0.0, work_half = 0.0;
    for (int k = 0; k < n; ++k) {  // midpoint rule on the line integral of u^p = -grad V^p
      const double s0 = 2 * kPi * k / n, s1 = 2 * kPi * (k + 1) / n;
      const Vec3 mid = path(0.5 * (s0 + s1));
      const double dw = -pairGradient(pot, mid, peers).dot(path(s1) - path(s0));
      work += dw;
      if (k < n / 2) work_half += dw;
    }
    const double drop = pairSum(pot, path(0.0), peers) - pairSum(pot, path(kPi), peers);
    worst_closed = std::max(worst_closed, std::abs(work));
    largest_open = std::max(largest_open, std::abs(work_half));
    ASSERT_LT(std::abs(work), 1e-5 * (1.0 + std::abs(work_half))) << "loop " << c;
    ASSERT_NEAR(work_half, drop, 1e-5 * (1.0 + std::abs(drop))) << "loop " << c;
  }
  std::printf("phi^p over 100 closed loops: worst |work| %.2e m^3/s^2-units, largest half-loop work %.3f\n",
              worst_closed, largest_open);
  EXPECT_GT(largest_open, 0.1) << "the loops must cross the range";
}

// In the VP's right-hand side: u^p is minus the sum over the peers within range, G neighbours
// or not; beyond range a peer adds nothing; bad entries are skipped and counted.
TEST(ProximityPotential, VirtualPointSumsItsPeersAndCountsBadOnes) {
  VpParams prm;
  VirtualPoint vp(prm, 0, Vec3(0, 0, -2), {});
  const ProximityPotential& pot = vp.proximityPotential();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<VpPeer> peers = {{1, Vec3(1.0, 0, -2)}, {2, Vec3(0, -1.1, -2)}, {3, Vec3(5.0, 0, -2)}};
  VirtualPoint::Surroundings around;
  around.peers = peers.data();
  around.n_peers = peers.size();
  const VirtualPoint::Field f = vp.field(Vec3(0, 0, -2), Vec3::Zero(), around);
  const Vec3 expect = -(pot.gradient(Vec3(-1.0, 0, 0)) + pot.gradient(Vec3(0, 1.1, 0)));
  EXPECT_LT((f.up_ned_mps - expect).norm(), 1e-15);
  EXPECT_GT(f.up_ned_mps.norm(), 0.1);
  EXPECT_EQ(f.velocity_ned_mps, f.up_ned_mps);
  EXPECT_NEAR(f.clearance_m, 1.0 - pot.distance_m(), 1e-12);
  // Off: the paper's VP layer, no term.
  VpParams off = prm;
  off.proximity.enabled = false;
  VirtualPoint paper(off, 0, Vec3(0, 0, -2), {});
  EXPECT_EQ(paper.field(Vec3(0, 0, -2), Vec3::Zero(), around).up_ned_mps, Vec3::Zero());
  // Bad entries: NaN, far out, the VP itself.
  peers.push_back({4, Vec3(nan, 0, 0)});
  peers.push_back({5, Vec3(2e6, 0, 0)});
  peers.push_back({0, Vec3(0.1, 0, -2)});
  around.peers = peers.data();
  around.n_peers = peers.size();
  vp.step(1.0 / 150.0, Vec3::Zero(), around);
  EXPECT_EQ(vp.health().non_finite, 1u);
  EXPECT_EQ(vp.health().out_of_range, 1u);
  EXPECT_EQ(vp.health().malformed, 1u);
  EXPECT_LT((vp.state().up_ned_mps - expect).norm(), 1e-15) << "bad entries must not act";
  EXPECT_TRUE(vp.state().p_ned_m.allFinite());
}

TEST(ProximityPotential, BadParametersNameTheKey) {
  auto msg = [](const std::function<void(ProximityParams&)>& edit) {
    ProximityParams p;
    edit(p);
    return errorOf([&] { ProximityPotential pot(p); });
  };
  EXPECT_NE(msg([](ProximityParams& p) { p.range_m = 0.0; }).find("vp.proximity_range_m"), std::string::npos);
  EXPECT_NE(msg([](ProximityParams& p) { p.distance_m = -0.1; }).find("vp.proximity_distance_m"), std::string::npos);
  EXPECT_NE(msg([](ProximityParams& p) { p.gain_m4ps = std::nan(""); }).find("vp.proximity_gain"), std::string::npos);
  EXPECT_NE(msg([](ProximityParams& p) { p.max_gradient_mps = 0.0; }).find("vp.max_proximity_action_mps"), std::string::npos);
  EXPECT_NE(msg([](ProximityParams& p) { p.distance_m = 2.0; }).find("must be < vp.proximity_range_m"), std::string::npos);
  EXPECT_EQ(msg([](ProximityParams&) {}), "");
  VpParams vp;
  vp.proximity.range_m = -1.0;
  EXPECT_NE(errorOf([&] { vp.validate(); }).find("vp.proximity_range_m"), std::string::npos);
}
