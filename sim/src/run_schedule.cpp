// The runner's integer base tick and the loops' dividers (run_schedule.hpp).
#include "swarm_teleop/sim/run_schedule.hpp"

#include <cmath>
#include <string>

namespace swarm_teleop {
namespace sim {

namespace {

long long gcdll(long long a, long long b) { return b == 0 ? a : gcdll(b, a % b); }

}  // namespace

RunSchedule RunSchedule::of(const Scenario& sc) {
  const LoopRates& r = sc.rates;
  const double safe_rate = sc.safe.rate_hz;
  if (safe_rate != std::floor(safe_rate))
    throw ScenarioError(sc.file + ": safe_module.rate_hz: the runner needs an integer rate, got " + std::to_string(safe_rate));
  const int safe_hz = static_cast<int>(safe_rate);
  RunSchedule s;
  for (int hz : {r.physics_hz, r.master_hz, r.attitude_hz, r.vp_hz, r.position_hz, safe_hz}) {
    s.base_hz = s.base_hz / gcdll(s.base_hz, hz) * hz;
    if (s.base_hz > kMaxBase_Hz)
      throw ScenarioError(sc.file + ": rates: the rates' least common multiple exceeds 2 MHz; choose rates with common factors");
  }
  s.div_physics = s.base_hz / r.physics_hz;
  s.div_master = s.base_hz / r.master_hz;
  s.div_attitude = s.base_hz / r.attitude_hz;
  s.div_safe = s.base_hz / safe_hz;
  s.div_vp = s.base_hz / r.vp_hz;
  s.div_position = s.base_hz / r.position_hz;
  s.div_figures = s.base_hz / kFigures_Hz;  // figures at 100 Hz whatever the log rate
  s.ticks = std::llround(sc.duration_s * static_cast<double>(s.base_hz));
  return s;
}

}  // namespace sim
}  // namespace swarm_teleop
