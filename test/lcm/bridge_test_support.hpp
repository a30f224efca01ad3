// Shared by the SimBridge tests on memq:// (test/lcm): a one-UAV plant hovering 2 m up (NED).
#pragma once

#include "swarm_teleop/sim/plant.hpp"

namespace swarm_teleop {
namespace test {

inline sim::PlantParams onePlant() {
  sim::PlantParams p;
  core::RigidBodyState s;
  s.pos_ned_m = core::Vec3(0, 0, -2);
  p.initial_states.push_back(s);
  return p;
}

}  // namespace test
}  // namespace swarm_teleop
