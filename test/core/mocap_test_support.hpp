// Shared by the motion-capture tests (test_mocap_tracker, the Safe Module's detection and landing).
#pragma once

#include "swarm_teleop/core/common.hpp"

namespace swarm_teleop {
namespace core {
namespace testing {

constexpr double kMocapRate_hz = 120.0;             // position loop / tracker rate (Section III-C)
constexpr double kMocapDt_s = 1.0 / kMocapRate_hz;
constexpr double kMocapNoise_m = 0.0005;            // sim::MocapParams::position_noise_std_m default

/// Quadratic trajectory p(t) = p0 + v0 t + a t^2 / 2 (a = 0: constant velocity).
struct Quadratic {
  Vec3 p0, v0, a;
  Vec3 pos(double t) const { return p0 + v0 * t + 0.5 * a * t * t; }
  Vec3 vel(double t) const { return v0 + a * t; }
};

}  // namespace testing
}  // namespace core
}  // namespace swarm_teleop
