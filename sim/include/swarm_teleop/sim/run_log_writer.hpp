// log.csv of a run (docs/scenarios.md, the contract): the header, then one row per log tick.
// NED world frame, SI units (m, m/s, N, J, rad); the columns in the contract's order:
//   t, q_0..2 [m], dq_0..2 [m/s], tau_0..2 [N] (the master's command), f_0..2 [N] (the hand's
//   force), y_0..2 [m/s], ybar_0..2, E [J], then per UAV i = 1..N: x{i} [m], v{i} [m/s] (truth),
//   p{i} [m], dp{i}, ut{i}, uc{i}, uo{i} [m/s] (its VP), rpy{i} [rad] (true roll, pitch, yaw),
//   rpyhat{i}_0..1 [rad] (the filter's roll and pitch); after all of them the extension
//   up{i}_0..2 [m/s] (u^p of the proximity term (10')) for every UAV.
// Row format: t in fixed notation with 6 decimals, every other value after a comma in the
// shortest form of at most 9 significant digits (like %.9g; std::to_chars: exact and
// locale-free), a negative zero written as 0. Row k is written at the first base tick at or
// after k / rate_hz.
#pragma once

#include <cstdio>
#include <string>

#include "swarm_teleop/core/common.hpp"

namespace swarm_teleop {
namespace stack {
class Team;
class MasterSide;
}  // namespace stack
namespace sim {

class Plant;

/// The log.csv header for N UAVs, without the newline: the contract's columns, then the
/// extension up{i}_0..2 (u^p of the proximity term, (10')) for every UAV.
std::string logHeader(int num_uavs);

/// Appends the time column [s]: fixed, 6 decimals ("1.250000").
void appendLogTime(std::string* line, double t_s);
/// Appends ',' and v in the shortest %.9g-like form ("-0" written "0").
void appendLogValue(std::string* line, double v);
/// appendLogValue of v.x(), v.y(), v.z().
void appendLogVec3(std::string* line, const core::Vec3& v);

class RunLogWriter {
 public:
  /// Writes the header to `out` when enabled(): out != nullptr and rate_hz > 0 [Hz].
  RunLogWriter(std::FILE* out, double rate_hz, int num_uavs);
  bool enabled() const { return out_ != nullptr && rate_hz_ > 0.0; }
  /// True when the next row is due at `tick` of a base_hz [Hz] schedule: row k at tick
  /// ceil(k * base_hz / rate_hz).
  bool due(long long tick, long long base_hz) const {
    return enabled() && tick * rate_hz_ >= static_cast<double>(next_k_) * static_cast<double>(base_hz);
  }
  /// Writes the next row, of time t [s].
  void write(double t, const Plant& plant, const stack::Team& team, const stack::MasterSide& master);

 private:
  std::FILE* out_;
  double rate_hz_;
  int n_;
  long long next_k_ = 0;
  std::string line_;
};

}  // namespace sim
}  // namespace swarm_teleop
