// The scenario runner's schedule (docs/scenarios.md, "Schedule"): one integer base tick [Hz],
// the least common multiple of every loop's rate, and each loop's divider of it [base ticks per
// step], so that every rate is exact and a run is reproducible byte for byte. Loop k steps at
// the ticks where tick % div_k == 0; tick / base_hz is the simulated time [s].
#pragma once

#include "swarm_teleop/sim/scenario.hpp"

namespace swarm_teleop {
namespace sim {

struct RunSchedule {
  /// The rates' least common multiple above which a schedule is refused [Hz].
  static constexpr long long kMaxBase_Hz = 2000000;
  /// The figures' rate (summary.json's 100 Hz samples, whatever the log rate) [Hz].
  static constexpr long long kFigures_Hz = 100;

  long long base_hz = 1;  ///< base tick rate [Hz]
  /// Base ticks per step of each loop: physics, master (device), attitude, Safe Module, VP,
  /// position, and the 100 Hz figures.
  long long div_physics = 1, div_master = 1, div_attitude = 1, div_safe = 1, div_vp = 1, div_position = 1,
            div_figures = 1;
  long long ticks = 0;  ///< the run's last tick: round(duration_s * base_hz)

  /// The schedule of sc.rates, sc.safe.rate_hz and sc.duration_s. Throws ScenarioError (naming
  /// sc.file and the key) for a non-integer Safe Module rate or a least common multiple above
  /// kMaxBase_Hz.
  static RunSchedule of(const Scenario& sc);
};

}  // namespace sim
}  // namespace swarm_teleop
