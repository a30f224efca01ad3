// Validation of the blind descent's parameters (blind_descent.hpp).
#include "swarm_teleop/core/blind_descent.hpp"

#include "swarm_teleop/core/common.hpp"

namespace swarm_teleop {
namespace core {

void BlindDescentParams::validate(const std::string& prefix) const {
  requireInRange(prefix + "thrust_fraction", thrust_fraction, 0.5, 1.0 - 1e-9);
  requireAbove(prefix + "max_s", max_s, 0.0, 60.0);
}

}  // namespace core
}  // namespace swarm_teleop
