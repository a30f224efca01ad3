// The master side composed once (stack::MasterSide): the same PSPM and eq. (15) as their own units
// in the runner's order, the sets validated and applied together, and the operator's presence:
// disengaged it sends q(k) = 0 and damps the device (its power never positive), and it never
// touches E(k) >= 0.
#include "swarm_teleop/stack/master_side.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

using swarm_teleop::core::UavId;

namespace st = swarm_teleop;
using st::core::Vec3;

namespace {

st::core::HapticFeedbackParams feedbackParams(int n) {
  st::core::HapticFeedbackParams p;
  p.num_agents = n;
  return p;
}

}  // namespace

// The composition is the units in the runner's order: a hand-built Pspm + aggregator fed the same
// y_i and q give the same tau and E(k) bit for bit, at every tick of a random run.
TEST(MasterSide, IsThePspmAndAggregatorInTheRunnersOrder) {
  std::mt19937 rng(3);
  std::normal_distribution<double> g(0.0, 0.02);
  const st::core::PspmParams pp;
  const auto fp = feedbackParams(3);
  st::stack::MasterSide m(pp, fp, {1, 2, 3}, {1, 2, 3});
  st::core::AgentSets sets(3);
  st::core::Pspm pspm(pp);
  st::core::HapticFeedbackAggregator agg(fp);
  Vec3 q = Vec3::Zero(), qd = Vec3::Zero();
  m.start(0.0, q);
  pspm.reset(0.0, q);
  std::uint64_t seq = 0;
  for (int k = 0; k < 5000; ++k) {
    const double t = k * 4e-4;
    q += 4e-4 * qd;
    qd = 0.98 * qd + Vec3(g(rng), g(rng), g(rng));
    if (k % 17 == 0) {
      const st::core::HapticFeedbackSample y{UavId(1 + static_cast<int>(rng() % 3)), ++seq, Vec3(g(rng), g(rng), g(rng)) * 20,
                                             Vec3(g(rng), 0, 0) * 10};
      m.receive(t, y);
      agg.receive(t, y);
    }
    const Vec3 tau = m.step(t, q, qd);
    Vec3 y;
    if (agg.hasNewData() && agg.compute(t, sets, &y)) pspm.update(t, q, y);
    pspm.sample(t, q);
    ASSERT_EQ(tau, pspm.force_N(q, qd)) << "tick " << k;
    ASSERT_EQ(m.pspm().E_J(), pspm.E_J());
    ASSERT_GE(m.pspm().E_J(), 0.0);
  }
  EXPECT_GT(m.pspm().passThroughCount() + m.pspm().modulatedCount(), 200u);
}

TEST(MasterSide, SetsAreValidatedFirstThenAppliedTogether) {
  st::stack::MasterSide m(st::core::PspmParams{}, feedbackParams(4), {1, 2}, {1, 2, 3, 4});
  EXPECT_THROW(m.setSets({1, 5}, {1}), st::core::ParamError);
  EXPECT_THROW(m.setSets({1}, {}), st::core::ParamError) << "N_s may not be empty";
  EXPECT_EQ(m.sets().control(), (std::vector<int>{1, 2}));
  EXPECT_EQ(m.sets().sensing(), (std::vector<int>{1, 2, 3, 4}));
  m.setSets({}, {3});
  EXPECT_EQ(m.sets().numControl(), 0);
  EXPECT_EQ(m.sets().sensing(), (std::vector<int>{3}));
  EXPECT_THROW(m.setFeedbackMode(st::core::FeedbackMode::kLeader, UavId(9)), st::core::ParamError);
  EXPECT_EQ(m.feedback().mode(), st::core::FeedbackMode::kVelocityAndObstacle);
}

// Disengaged (the hand off for release_s): q(k) = 0 for the UAVs, and the release damping added
// to eq. (16): tau differs from the engaged tau by -B_r q_dot, whose power is never positive.
TEST(MasterSide, ADisengagedMasterSendsZeroAndDampsTheDevice) {
  const st::core::OperatorPresenceParams pr;
  st::stack::MasterSide engaged(st::core::PspmParams{}, feedbackParams(2), {1, 2}, {1, 2}, pr);
  st::stack::MasterSide released(st::core::PspmParams{}, feedbackParams(2), {1, 2}, {1, 2}, pr);
  const Vec3 q(0.03, -0.01, 0.0), qd(0.2, 0.1, -0.05);
  engaged.start(0.0, Vec3::Zero());
  released.start(0.0, Vec3::Zero());
  released.observePresence(1.0, false);
  released.observePresence(1.0 + pr.release_s, false);
  engaged.observePresence(1.0 + pr.release_s, true);
  const double t = 1.0 + pr.release_s;
  EXPECT_TRUE(engaged.engaged(t));
  EXPECT_FALSE(released.engaged(t));
  EXPECT_EQ(engaged.command_m(t, q), q);
  EXPECT_EQ(released.command_m(t, q), Vec3::Zero());
  const Vec3 a = engaged.step(t, q, qd), b = released.step(t, q, qd);
  EXPECT_LT((b - a + pr.release_damping_Nspm * qd).norm(), 1e-12);
  EXPECT_LT((b - a).dot(qd), 0.0) << "the release damping only takes energy out";
  EXPECT_EQ(released.pspm().E_J(), engaged.pspm().E_J()) << "PSPM does not harvest it";
  // Without a sensor: never disengaged.
  st::core::OperatorPresenceParams none;
  none.sensor = false;
  st::stack::MasterSide paper(st::core::PspmParams{}, feedbackParams(2), {1, 2}, {1, 2}, none);
  paper.observePresence(0.0, false);
  EXPECT_EQ(paper.command_m(10.0, q), q);
}
