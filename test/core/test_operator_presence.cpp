// The operator's presence (core/operator_presence.hpp): engaged while the hand is on and for
// release_s after it leaves, disengaged beyond, engaged again at once when it comes back; always
// engaged without a sensor; the releases counted; parameters naming the key.
#include "swarm_teleop/core/operator_presence.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace swarm_teleop::core;

TEST(OperatorPresence, DisengagesJustAfterReleaseSAndReengagesAtOnce) {
  OperatorPresence p;
  const double r = p.params().release_s;
  for (int k = 0; k <= 1000; ++k) p.observe(k * 4e-4, true);
  EXPECT_TRUE(p.engaged(0.4));
  p.observe(1.0, false);  // the hand leaves at 1 s
  EXPECT_TRUE(p.engaged(1.0));
  EXPECT_TRUE(p.engaged(1.0 + r - 1e-6)) << "a hand readjusting its grip keeps the master engaged";
  p.observe(1.0 + r, false);
  EXPECT_FALSE(p.engaged(1.0 + r));
  EXPECT_EQ(p.releases(), 1u);
  for (int k = 0; k < 100; ++k) p.observe(1.0 + r + k * 4e-4, false);
  EXPECT_EQ(p.releases(), 1u) << "one release, counted once";
  p.observe(2.0, true);
  EXPECT_TRUE(p.engaged(2.0));
  // A short release (a regrip) never disengages.
  p.observe(3.0, false);
  p.observe(3.0 + 0.5 * r, true);
  EXPECT_TRUE(p.engaged(3.0 + 0.5 * r));
  EXPECT_EQ(p.releases(), 1u);
}

TEST(OperatorPresence, WithoutASensorAlwaysEngaged) {
  OperatorPresenceParams prm;
  prm.sensor = false;  // the paper's master
  OperatorPresence p(prm);
  p.observe(0.0, false);
  EXPECT_TRUE(p.engaged(100.0));
}

TEST(OperatorPresence, BadParametersNameTheKey) {
  OperatorPresenceParams prm;
  prm.release_s = -1.0;
  try {
    OperatorPresence p(prm);
    FAIL() << "accepted a negative release_s";
  } catch (const ParamError& e) {
    EXPECT_NE(std::string(e.what()).find("device.release_s"), std::string::npos);
  }
  prm.release_s = 0.05;
  prm.release_damping_Nspm = std::nan("");
  EXPECT_THROW(OperatorPresence p(prm), ParamError);
}
