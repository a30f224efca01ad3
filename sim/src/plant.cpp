#include "swarm_teleop/sim/plant.hpp"

#include <string>

namespace swarm_teleop {
namespace sim {

namespace {

const PlantParams& validated(const PlantParams& p) {
  p.validate();
  return p;
}

}  // namespace

void PlantParams::validate() const {
  world.validate();
  quadrotor.validate();
  imu.validate();
  mocap.validate();
  wind.validate();
  device.validate();
  hand.validate();
  core::requireInRange("plant.physics_dt_s", physics_dt_s, 1e-4, 1e-3);
  if (initial_states.empty() || initial_states.size() > 4096) {
    throw core::ParamError("plant.initial_states: " + std::to_string(initial_states.size()) +
                           " UAVs is out of range [1, 4096]");
  }
}

Plant::Plant(const PlantParams& params)
    : p_(validated(params)),
      world_(std::make_unique<BulletWorld>(p_.world)),
      device_(p_.device),
      hand_(p_.hand) {
  world_->addObstacles(p_.obstacles);
  uavs_.reserve(p_.initial_states.size());
  for (std::size_t i = 0; i < p_.initial_states.size(); ++i) {
    uavs_.push_back(Uav{std::make_unique<BulletQuadrotor>(*world_, p_.quadrotor, p_.initial_states[i]),
                        ImuModel(p_.imu, core::deriveSeed(p_.seed, core::kImuStream, i)),
                        MocapModel(p_.mocap, core::deriveSeed(p_.seed, core::kMocapStream, i)),
                        WindModel(p_.wind, core::deriveSeed(p_.seed, core::kWindStream, i))});
    uavs_.back().mocap.observe(0.0, p_.initial_states[i]);
  }
}

Plant::~Plant() {
  uavs_.clear();  // bodies leave the world before it is destroyed
  world_.reset();
}

double Plant::time_s() const { return static_cast<double>(steps_) * p_.physics_dt_s; }

bool Plant::setRotorCommands(int i, const core::Vec4& command_N) {
  return uavs_[i].body->setRotorCommands(command_N);
}

void Plant::stepPhysics() {
  const double dt = p_.physics_dt_s;
  for (auto& u : uavs_) {
    u.body->setWindForceNed_N(u.wind.step(dt));
    u.body->applyForcesForStep(dt);
  }
  world_->step(dt);
  ++steps_;
  const double t = time_s();
  for (auto& u : uavs_) {
    if (u.mocap.wantsOffer(t)) u.mocap.observe(t, u.body->state());
  }
}

ImuSample Plant::sampleImu(int i) {
  Uav& u = uavs_[i];
  return u.imu.measure(time_s(), u.body->specificForceBody_mps2(), u.body->rateBody_rps());
}

bool Plant::pollMocap(int i, MocapSample* out) { return uavs_[i].mocap.poll(time_s(), out); }

core::RigidBodyState Plant::truth(int i) const { return uavs_[i].body->state(); }

core::Mat3 Plant::trueAttitude(int i) const { return uavs_[i].body->attitude(); }

core::Vec3 Plant::trueSpecificForceBody_mps2(int i) const {
  return uavs_[i].body->specificForceBody_mps2();
}

const ContactCounts& Plant::contacts() const { return world_->contacts(); }

std::uint64_t Plant::shortcutStepCount() const { return world_->shortcutStepCount(); }

const std::vector<ContactEvent>& Plant::newContactEvents() const { return world_->newContactEventsLastStep(); }

double Plant::stepDevice(const core::Vec3& tau_N) {
  const core::Vec3 q0 = device_.q_m();
  hand_force_N_ = hand_.force_N(device_.time_s(), q0, device_.qdot_mps());
  device_.step(tau_N, hand_force_N_);
  return hand_force_N_.dot(device_.q_m() - q0);
}

}  // namespace sim
}  // namespace swarm_teleop
