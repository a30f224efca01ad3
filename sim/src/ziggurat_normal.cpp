#include "swarm_teleop/sim/ziggurat_normal.hpp"

namespace swarm_teleop {
namespace sim {

namespace {

ZigguratNormal::Tables makeTables() {
  constexpr double r = ZigguratNormal::kR, v = ZigguratNormal::kV;
  const auto f = [](double x) { return std::exp(-0.5 * x * x); };
  ZigguratNormal::Tables t{};
  t.x[0] = v / f(r);  // the base layer's equivalent width: its area is v, tail included
  t.x[1] = r;
  // Equal areas: x_i (f(x_{i+1}) - f(x_i)) = v, so f(x_{i+1}) = v / x_i + f(x_i).
  for (int i = 1; i < 255; ++i) t.x[i + 1] = std::sqrt(-2.0 * std::log(v / t.x[i] + f(t.x[i])));
  t.x[256] = 0.0;
  for (int i = 0; i < 256; ++i) t.ratio[i] = t.x[i + 1] / t.x[i];
  return t;
}

}  // namespace

const ZigguratNormal::Tables& ZigguratNormal::tables() {
  static const Tables t = makeTables();
  return t;
}

}  // namespace sim
}  // namespace swarm_teleop
