// The sensor payloads of the hardware links, as the flight software receives them, and the
// limits it accepts them within. The links library's own types: the simulator's sensor models
// (sim::ImuModel, sim::MocapModel) produce them, a real MK-Quadro board and a real motion-capture
// system are what they stand for (docs/flying_real_vehicles.md), and the flight nodes consume
// them. Header-only and core-only, so the deterministic scenario runner uses them without LCM.
//
// Frames: body x forward / y right / z down (FRD) for the IMU; NED world for the mocap pose.
// Units SI.
#pragma once

#include <cstdint>

#include "swarm_teleop/core/common.hpp"

namespace swarm_teleop {
namespace wire {

/// One IMU sample of the flight controller board (LIS344alh accelerometer, ADXRS610 gyros).
struct ImuSample {
  double stamp_s = 0.0;                             ///< sample time [s]
  core::Vec3 accel_body_mps2 = core::Vec3::Zero();  ///< quantised specific force [m/s^2], body FRD
  core::Vec3 gyro_body_rps = core::Vec3::Zero();    ///< quantised body rate [rad/s], body FRD
  bool accel_saturated = false;                     ///< some axis hit +-accel_range
  bool gyro_saturated = false;                      ///< some axis hit +-gyro_range
  bool valid = false;                               ///< false: the sensor repeats its last good sample
  std::uint64_t seq = 0;                            ///< 1, 2, ... per produced sample
};

/// Whether the attitude loop may use a sample: not when a gyro axis sat at its full scale (the
/// rate is unknown beyond it; the filter would integrate a wrong rate and the controller damp a
/// wrong one). An unusable sample counts as no sample: the IMU's age grows, the attitude loop's
/// fallback and the Safe Module's imu_stale rule take it from there. A clipped accelerometer axis
/// is the complementary filter's business (it stops trusting the accelerometer).
inline bool usableByAttitudeLoop(const ImuSample& s) { return !s.gyro_saturated; }

/// One pose of a UAV from the motion-capture system.
struct MocapSample {
  double stamp_s = 0.0;                           ///< time the pose was sampled [s]
  double deliver_s = 0.0;                         ///< stamp_s + latency_s [s] (the receiver's knowledge)
  core::Vec3 pos_ned_m = core::Vec3::Zero();      ///< measured position [m], NED
  core::Vec3 rpy_rad = core::Vec3::Zero();        ///< measured roll, pitch, yaw [rad] (ZYX)
  std::uint64_t seq = 0;                          ///< 1, 2, ... per sample taken (drops leave gaps)
};

/// IMU acceptance: |accel| <= accel_range + accel_resolution per axis (quantising a clamped
/// value may exceed the range by half a step), likewise for the gyro. The sensor's data-sheet
/// figures: part of the system configuration (sensors.imu.*_range_*, *_resolution_*).
struct ImuLimits {
  double accel_range_mps2 = 2.0 * core::kGravity_mps2;          ///< (0, 1000]
  double accel_resolution_mps2 = 0.0039 * core::kGravity_mps2;  ///< (0, 1]
  double gyro_range_rps = 300.0 * core::kPi / 180.0;            ///< (0, 100]
  double gyro_resolution_rps = 0.586 * core::kPi / 180.0;       ///< (0, 1]

  /// Throws core::ParamError naming the key ("imu.<field>").
  void validate() const {
    core::requireAbove("imu.accel_range_mps2", accel_range_mps2, 0.0, 1000.0);
    core::requireAbove("imu.accel_resolution_mps2", accel_resolution_mps2, 0.0, 1.0);
    core::requireAbove("imu.gyro_range_rps", gyro_range_rps, 0.0, 100.0);
    core::requireAbove("imu.gyro_resolution_rps", gyro_resolution_rps, 0.0, 1.0);
  }
};

/// Mocap acceptance: |position| <= max_abs_pos_m per axis, |angle| <= max_abs_angle_rad.
struct MocapLimits {
  double max_abs_pos_m = 1.0e4;
  double max_abs_angle_rad = 2.0 * core::kPi;  ///< noise is added without re-wrapping
};

}  // namespace wire
}  // namespace swarm_teleop
