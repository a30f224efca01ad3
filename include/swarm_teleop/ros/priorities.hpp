// The SCHED_FIFO priorities of the flight's threads, in one table (docs/realtime.md says why).
//
//   thread                                    wall clock   lockstep
//   sim_node (the physical world; sim/tools)     90           45
//   pspm_master_node's loop (2.5 kHz)            85           45
//   attitude loop (500 Hz)                       80           45
//   Safe Module loop (250 Hz)                    75           45
//   position loop (120 Hz)                       70           45
//   VP loop (150 Hz)                             65           45
//   link_emulator_node (1 kHz)                   60           45
//   every node process, roscpp's threads         50           50
//
// Wall clock: each loop above roscpp's transport threads, as deadlines on the wall clock demand,
// and the innermost loop highest. Lockstep: every loop below the transport threads, so that a
// ROS message between two layers is delivered before the loops run on. Each loop reads its LCM
// port in its own thread (ros_util::openLcm, links::LcmReader). sim_node, in the simulator, cannot
// include this header; its 90 / 45 are the same numbers (sim/tools/sim_node.cpp).
#pragma once

namespace swarm_teleop {
namespace ros_util {

enum class RtLoop { kMaster, kAttitude, kSafeModule, kPosition, kVp, kLinkEmulator };

/// roscpp's threads: the whole node process starts at this priority (runNode).
constexpr int kProcessPriority = 50;
/// Every loop in lockstep (below kProcessPriority).
constexpr int kLockstepLoopPriority = 45;

/// A loop's priority in the wall-clock flight.
constexpr int wallClockPriority(RtLoop loop) {
  switch (loop) {
    case RtLoop::kMaster: return 85;
    case RtLoop::kAttitude: return 80;
    case RtLoop::kSafeModule: return 75;
    case RtLoop::kPosition: return 70;
    case RtLoop::kVp: return 65;
    case RtLoop::kLinkEmulator: return 60;
  }
  return 60;
}

}  // namespace ros_util
}  // namespace swarm_teleop
