// Everything physical of the simulated test bed (Section III-A), in one object shared by the
// in-process scenario runner and the LCM sim_node: the Bullet world with the scenario's
// obstacles, N MK-Quadro bodies (BulletQuadrotor) with their IMU (ImuModel), their markers seen
// by the motion-tracking system (MocapModel) and the wind on them (WindModel); the Omega.3
// (core::HapticDeviceModel, eq. (3)) and the operator's hand on it (HumanHand).
//
// The plant has no controllers. Its user decides the schedule: stepPhysics() at 1/physics_dt_s
// (>= 1 kHz), sampleImu() at the IMU rate, pollMocap() whenever it wants the newest pose, and
// stepDevice() at the device's servo rate (2.5 kHz). UAVs are 0-based indices here (the ids
// of the wire and the logs are core::UavId, whose index() this is).
//
// Frames: NED world, body x forward / y right / z down; device frame x North, y East, z Down.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "swarm_teleop/core/common.hpp"
#include "swarm_teleop/core/haptic_device_model.hpp"
#include "swarm_teleop/core/obstacles.hpp"
#include "swarm_teleop/core/rigid_body_model.hpp"
#include "swarm_teleop/core/seed_streams.hpp"
#include "swarm_teleop/sim/bullet_quadrotor.hpp"
#include "swarm_teleop/sim/bullet_world.hpp"
#include "swarm_teleop/sim/human_hand.hpp"
#include "swarm_teleop/sim/imu_model.hpp"
#include "swarm_teleop/sim/mocap_model.hpp"
#include "swarm_teleop/sim/wind_model.hpp"

namespace swarm_teleop {
namespace sim {

struct PlantParams {
  BulletWorldParams world;
  BulletQuadrotorParams quadrotor;
  ImuParams imu;
  MocapParams mocap;
  WindParams wind;
  core::HapticDeviceParams device;
  HumanHandParams hand;
  std::vector<core::Obstacle> obstacles;
  /// One initial state per UAV (at least 1, at most 4096).
  std::vector<core::RigidBodyState> initial_states;
  /// Physics step [s], [1e-4, 1e-3] (>= 1 kHz). Default 1 ms.
  double physics_dt_s = 1e-3;
  /// Seed of every random process of the plant (per-UAV streams are derived from it).
  std::uint64_t seed = 1;

  /// Validates every part (throws core::ParamError naming the key).
  void validate() const;
};

class Plant {
 public:
  explicit Plant(const PlantParams& params);
  ~Plant();
  Plant(const Plant&) = delete;
  Plant& operator=(const Plant&) = delete;

  int numUavs() const { return static_cast<int>(uavs_.size()); }
  /// Physics time [s] (stepPhysics count * physics_dt_s).
  double time_s() const;

  // ---- UAV side ----------------------------------------------------------------------------
  /// Rotor force commands of UAV i [N] (see BulletQuadrotor::setRotorCommands: clamped,
  /// non-finite rejected and counted). Returns false when rejected.
  bool setRotorCommands(int i, const core::Vec4& command_N);
  /// One physics step of physics_dt_s: wind, rotor lag and forces, Bullet step with contacts,
  /// then every UAV's pose is offered to its tracker.
  void stepPhysics();
  /// A sample of UAV i's IMU at the current time (call at the IMU rate).
  ImuSample sampleImu(int i);
  /// Newest motion-capture sample of UAV i delivered by now (MocapModel::poll).
  bool pollMocap(int i, MocapSample* out);
  /// Ground truth of UAV i.
  core::RigidBodyState truth(int i) const;
  /// The true attitude of UAV i alone (R body -> NED), as in truth(i).
  core::Mat3 trueAttitude(int i) const;
  /// True specific force of UAV i over the last physics step [m/s^2, body].
  core::Vec3 trueSpecificForceBody_mps2(int i) const;
  const ContactCounts& contacts() const;
  /// Physics steps the world took by its free-flight shortcut (BulletWorld::shortcutStepCount).
  std::uint64_t shortcutStepCount() const;
  /// The contact episodes that started in the last physics step.
  const std::vector<ContactEvent>& newContactEvents() const;
  const BulletQuadrotor& quadrotor(int i) const { return *uavs_[i].body; }
  const ImuModel& imu(int i) const { return uavs_[i].imu; }
  const MocapModel& mocap(int i) const { return uavs_[i].mocap; }

  // ---- device side -------------------------------------------------------------------------
  /// One device step (device.dt_s) with control force tau [N] (eq. (16); saturated by the
  /// device model) and the hand's force at the current device time, held over the step.
  /// Returns the exact work of the hand over the step, f^T (q(t+dt) - q(t)) [J].
  double stepDevice(const core::Vec3& tau_N);
  const core::HapticDeviceModel& device() const { return device_; }
  const HumanHand& hand() const { return hand_; }
  /// The operator's hand, for a live target override (sim_node's HAND_TARGET, SimBridge).
  HumanHand& hand() { return hand_; }
  /// The hand's force applied in the last stepDevice [N].
  const core::Vec3& handForce_N() const { return hand_force_N_; }

  const PlantParams& params() const { return p_; }

 private:
  struct Uav {
    std::unique_ptr<BulletQuadrotor> body;
    ImuModel imu;
    MocapModel mocap;
    WindModel wind;
  };
  PlantParams p_;
  std::unique_ptr<BulletWorld> world_;
  std::vector<Uav> uavs_;
  core::HapticDeviceModel device_;
  HumanHand hand_;
  core::Vec3 hand_force_N_ = core::Vec3::Zero();
  std::uint64_t steps_ = 0;
};

}  // namespace sim
}  // namespace swarm_teleop
