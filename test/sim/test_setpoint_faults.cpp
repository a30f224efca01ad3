// wire::SetpointFaults, the faults of a UAV's setpoint stream that both the scenario runner
// (sim::StackFaults) and the ROS flight's setpoint_fault_relay_node apply: what arrives, when,
// and with what, per kind; and the validation of a fault's fields.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "swarm_teleop/wire/setpoint_faults.hpp"

using swarm_teleop::core::AttitudeSetpoint;
using swarm_teleop::wire::SetpointFault;
using swarm_teleop::wire::SetpointFaults;
using Fate = SetpointFaults::Fate;
using Kind = SetpointFault::Kind;

namespace {

constexpr double kPeriod_s = 1.0 / 120.0;  // the position loop

SetpointFault fault(Kind kind, double at_s, double duration_s, double magnitude) {
  SetpointFault f;
  f.kind = kind;
  f.at_s = at_s;
  f.duration_s = duration_s;
  f.magnitude = magnitude;
  return f;
}

AttitudeSetpoint setpoint(int k) {
  AttitudeSetpoint sp;
  sp.thrust_N = 10.0 + 1e-3 * k;  // tells the setpoints apart
  sp.roll_rad = 0.01;
  sp.pitch_rad = -0.02;
  return sp;
}

}  // namespace

TEST(SetpointFaults, NoFaultPassesEverythingUnchanged) {
  SetpointFaults f;
  std::vector<AttitudeSetpoint> out;
  for (int k = 0; k < 100; ++k) {
    ASSERT_EQ(f.route(k * kPeriod_s, setpoint(k), &out), Fate::kDelivered);
    ASSERT_EQ(out.size(), 1u);
    EXPECT_EQ(out[0].thrust_N, setpoint(k).thrust_N);
    EXPECT_EQ(out[0].roll_rad, 0.01);
  }
}

TEST(SetpointFaults, SilentAndNanOnlyInTheirWindow) {
  SetpointFaults f({fault(Kind::kSilent, 1.0, 0.05, 0.0), fault(Kind::kNan, 2.0, 0.1, 0.0)});
  std::vector<AttitudeSetpoint> out;
  int withheld = 0, invalid = 0;
  for (int k = 0; k < 360; ++k) {
    const double t = k * kPeriod_s;
    const Fate fate = f.route(t, setpoint(k), &out);
    const bool in_silent = t >= 1.0 && t < 1.05, in_nan = t >= 2.0 && t < 2.1;
    EXPECT_EQ(fate, in_silent ? Fate::kWithheld : in_nan ? Fate::kInvalid : Fate::kDelivered) << "t " << t;
    if (fate != Fate::kDelivered) {
      EXPECT_TRUE(out.empty());
    }
    withheld += fate == Fate::kWithheld;
    invalid += fate == Fate::kInvalid;
  }
  EXPECT_EQ(withheld, 6);  // 50 ms at 120 Hz
  EXPECT_EQ(invalid, 12);  // 100 ms
}

TEST(SetpointFaults, RateLetsTheFractionThroughEvenlySpread) {
  for (double fraction : {0.9, 0.7, 0.5, 0.0}) {
    SetpointFaults f({fault(Kind::kRate, 0.0, 1e9, fraction)});
    std::vector<AttitudeSetpoint> out;
    int passed = 0, longest_gap = 0, gap = 0;
    for (int k = 0; k < 1200; ++k) {
      if (f.route(k * kPeriod_s, setpoint(k), &out) == Fate::kDelivered) {
        ++passed;
        gap = 0;
      } else {
        longest_gap = std::max(longest_gap, ++gap);
      }
    }
    EXPECT_NEAR(passed, fraction * 1200, 1.0) << fraction;
    if (fraction >= 0.5) {
      EXPECT_LE(longest_gap, 1) << fraction;  // never two in a row withheld
    }
  }
}

TEST(SetpointFaults, StallHoldsThenDeliversInOrder) {
  const double hold = 0.030;
  SetpointFaults f({fault(Kind::kStall, 1.0, 1.0, hold)});
  std::vector<AttitudeSetpoint> out;
  int delivered = 0, bursts = 0, expected_next = 0;
  for (int k = 0; k < 300; ++k) {
    const double t = k * kPeriod_s;
    const Fate fate = f.route(t, setpoint(k), &out);
    const bool in_window = t >= 1.0 && t < 2.0 && std::fmod(t - 1.0, SetpointFaults::kStallEvery_s) < hold;
    ASSERT_EQ(fate, in_window ? Fate::kWithheld : Fate::kDelivered) << "t " << t;
    if (fate != Fate::kDelivered) continue;
    bursts += out.size() > 1;
    for (const AttitudeSetpoint& sp : out) {  // every setpoint exactly once, in order
      EXPECT_EQ(sp.thrust_N, setpoint(expected_next).thrust_N);
      ++expected_next;
      ++delivered;
    }
  }
  EXPECT_EQ(delivered, 300);
  EXPECT_EQ(bursts, 4);  // one release per stall: 1.0, 1.25, 1.5, 1.75 s
}

TEST(SetpointFaults, TiltIsExactlyTheMagnitude) {
  SetpointFaults f({fault(Kind::kTilt, 0.5, 0.02, 0.5336)});
  std::vector<AttitudeSetpoint> out;
  int tilted = 0;
  for (int k = 0; k < 120; ++k) {
    const double t = k * kPeriod_s;
    ASSERT_EQ(f.route(t, setpoint(k), &out), Fate::kDelivered);
    const bool in_window = t >= 0.5 && t < 0.52;
    EXPECT_EQ(out[0].roll_rad, in_window ? 0.5336 : 0.01);
    EXPECT_EQ(out[0].pitch_rad, in_window ? 0.0 : -0.02);  // the whole tilt in roll
    EXPECT_EQ(out[0].thrust_N, setpoint(k).thrust_N);
    tilted += in_window;
  }
  EXPECT_GE(tilted, 2);  // 20 ms at 120 Hz: 0.5 (if k / 120 rounds to it), 0.5083, 0.5167 s
  EXPECT_LE(tilted, 3);
}

TEST(SetpointFaults, BadFieldsNameTheKey) {
  const auto message = [](const SetpointFault& f) {
    try {
      SetpointFaults s({SetpointFault{}, f});
    } catch (const swarm_teleop::core::ParamError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(message(fault(Kind::kRate, 1.0, 1.0, 1.5)).find("faults[1].magnitude"), std::string::npos);
  EXPECT_NE(message(fault(Kind::kStall, 1.0, 1.0, 0.0)).find("faults[1].magnitude"), std::string::npos);
  EXPECT_NE(message(fault(Kind::kTilt, 1.0, 1.0, NAN)).find("faults[1].magnitude"), std::string::npos);
  EXPECT_NE(message(fault(Kind::kSilent, NAN, 1.0, 0.0)).find("faults[1].at_s"), std::string::npos);
  EXPECT_NE(message(fault(Kind::kSilent, 1.0, 0.0, 0.0)).find("faults[1].duration_s"), std::string::npos);
  EXPECT_EQ(message(fault(Kind::kStall, 1.0, 1.0, 0.03)), "accepted");
  Kind k;
  EXPECT_TRUE(swarm_teleop::wire::parseSetpointFaultKind("setpoint_stall", &k));
  EXPECT_EQ(k, Kind::kStall);
  EXPECT_STREQ(swarm_teleop::wire::toString(Kind::kTilt), "setpoint_tilt");
  EXPECT_FALSE(swarm_teleop::wire::parseSetpointFaultKind("setpoint_wobble", &k));
}
