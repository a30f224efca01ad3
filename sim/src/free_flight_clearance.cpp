#include "swarm_teleop/sim/free_flight_clearance.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

namespace swarm_teleop {
namespace sim {

namespace {
constexpr double kFarOut_m = 1e6;
}  // namespace

FreeFlightClearance::FreeFlightClearance(double margin_m, double cell_m)
    : margin_m_(margin_m), cell_m_(cell_m) {
  core::requireInRange("bullet_world.shortcut_clearance_m", margin_m, 0.05, 10.0);
  core::requireInRange("free_flight_clearance.cell_m", cell_m, 0.5, 1e4);
}

void FreeFlightClearance::setObstacles(std::vector<core::Obstacle> obstacles) {
  obstacles_ = std::move(obstacles);
  invalidate();
}

void FreeFlightClearance::invalidate() {
  anchored_ = false;
  skip_ = 0;
}

bool FreeFlightClearance::clear(const std::vector<core::Vec3>& pos_m,
                                const std::vector<double>& radius_m) {
  if (pos_m.size() != radius_m.size()) return false;
  if (anchored_ && pos_m.size() == anchor_m_.size()) {
    bool within = true;
    for (std::size_t i = 0; i < pos_m.size() && within; ++i) {
      // NaN compares false, so a non-finite position ends the anchoring too.
      within = (pos_m[i] - anchor_m_[i]).squaredNorm() <= budget_m_[i] * budget_m_[i];
    }
    if (within) return true;
  }
  anchored_ = false;
  if (skip_ > 0) {
    --skip_;
    return false;
  }
  if (fullCheck(pos_m, radius_m)) {
    anchored_ = true;
    return true;
  }
  skip_ = kRetryAfterFailSteps;
  return false;
}

bool FreeFlightClearance::fullCheck(const std::vector<core::Vec3>& pos_m,
                                    const std::vector<double>& radius_m) {
  ++full_checks_;
  const std::size_t n = pos_m.size();
  double r_max = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!core::allFinite(pos_m[i]) || pos_m[i].cwiseAbs().maxCoeff() > kFarOut_m ||
        !(radius_m[i] >= 0.0 && radius_m[i] < 1e3)) {
      return false;
    }
    r_max = std::max(r_max, radius_m[i]);
  }
  const double cell = std::max(cell_m_, 4.0 * r_max + 2.0 * margin_m_);
  const double far_gap = cell - 2.0 * r_max;  // > margin: the cap of every clearance

  if (!hash_.build(pos_m, cell)) return false;

  anchor_m_ = pos_m;
  budget_m_.assign(n, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    const core::Vec3& p = pos_m[i];
    double gap = far_gap;
    hash_.forEachNear(i, [&](std::size_t j) {
      if (j != i) gap = std::min(gap, (p - pos_m[j]).norm() - radius_m[i] - radius_m[j]);
    });
    for (const core::Obstacle& o : obstacles_) gap = std::min(gap, o.distance_m(p) - radius_m[i]);
    const double budget = 0.5 * (gap - margin_m_);
    if (!(budget > 0.0)) return false;
    budget_m_[i] = budget;
  }
  return true;
}

}  // namespace sim
}  // namespace swarm_teleop
