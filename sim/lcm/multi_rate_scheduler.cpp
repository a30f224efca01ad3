// The bridge's integer base tick and its physics / device events (multi_rate_scheduler.hpp).
#include "swarm_teleop/sim/lcm/multi_rate_scheduler.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <sstream>
#include <string>

#include "swarm_teleop/core/common.hpp"
#include "swarm_teleop/links/lcm_conversions.hpp"

namespace swarm_teleop {
namespace sim {

namespace {

void requireRate(const std::string& key, double period_s, int rate_hz, const std::string& rate_key) {
  // 1 / period must be the integer rate (relative 1e-9: 1e-3 and 4e-4 are not exact doubles).
  if (!(std::fabs(period_s * rate_hz - 1.0) <= 1e-9)) {
    std::ostringstream os;
    os << key << " = " << period_s << " s does not match " << rate_key << " = " << rate_hz
       << " Hz (needs " << key << " = 1 / " << rate_key << ")";
    throw core::ParamError(os.str());
  }
}

}  // namespace

MultiRateScheduler::MultiRateScheduler(int physics_hz, int master_hz, int clock_hz, double physics_dt_s,
                                       double device_dt_s, double imu_rate_hz) {
  requireRate("plant.physics_dt_s", physics_dt_s, physics_hz, "rates.physics_hz");
  requireRate("device.dt_s", device_dt_s, master_hz, "rates.master_hz");
  const long imu_hz_int = std::lround(imu_rate_hz);
  if (std::fabs(imu_rate_hz - static_cast<double>(imu_hz_int)) > 1e-9 || imu_hz_int < 1 ||
      physics_hz % imu_hz_int != 0) {
    std::ostringstream os;
    os << "imu.rate_hz = " << imu_rate_hz << " must be an integer dividing rates.physics_hz = " << physics_hz
       << " (the IMU samples the physics state)";
    throw core::ParamError(os.str());
  }
  imu_div_ = static_cast<int>(physics_hz / imu_hz_int);
  base_hz_ = std::lcm(static_cast<std::int64_t>(physics_hz), static_cast<std::int64_t>(master_hz));
  physics_period_ = base_hz_ / physics_hz;
  device_period_ = base_hz_ / master_hz;
  clock_div_ = clock_hz > 0 ? physics_hz / clock_hz : 0;
}

void MultiRateScheduler::begin() {
  tick_ = std::min(next_physics_, next_device_);
  begun_ = true;
  begun_physics_ = next_physics_ == tick_;
  begun_device_ = next_device_ == tick_;
}

void MultiRateScheduler::finish() {
  if (begun_physics_) {
    ++physics_index_;
    next_physics_ += physics_period_;
  }
  if (begun_device_) next_device_ += device_period_;
}

std::int64_t MultiRateScheduler::eventTime_ns() const { return begun_ ? tickTime_ns() : -1; }

std::int64_t MultiRateScheduler::tickTime_ns() const { return links::tickTime_ns(tick_, base_hz_); }

double MultiRateScheduler::nextEventTime_s() const {
  return static_cast<double>(std::min(next_physics_, next_device_)) / static_cast<double>(base_hz_);
}

}  // namespace sim
}  // namespace swarm_teleop
