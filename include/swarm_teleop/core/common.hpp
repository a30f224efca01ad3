// Shared vocabulary of the swarm_teleop core library (ROS-free, LCM-free: Eigen + std only).
//
// Frames: every world quantity in the core is in the paper's inertial NED frame
// (e1 = North, e2 = East, e3 = Down; Section II-A). Body quantities are in the body
// NED-like frame (x forward, y right, z down). ENU appears only in the adapters.
// Units: SI throughout (m, s, rad, N, N m, kg). Names carry unit and frame suffixes
// where it matters: pos_ned_m, rate_body_rps, thrust_N.
#pragma once

#include <Eigen/Dense>

#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

namespace swarm_teleop {
namespace core {

using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;
using Vec4 = Eigen::Vector4d;
using Mat2 = Eigen::Matrix2d;
using Mat3 = Eigen::Matrix3d;
using Mat4 = Eigen::Matrix4d;

/// Standard gravity g [m/s^2]; +e3 (Down) in NED, eq. (1).
constexpr double kGravity_mps2 = 9.80665;
constexpr double kPi = 3.14159265358979323846;

/// Thrown by a parameter struct's validate(): the message names the key, the value and
/// the accepted range, e.g. "attitude.kp_A = -1 is out of range (0, 1e4]".
class ParamError : public std::invalid_argument {
 public:
  explicit ParamError(const std::string& what) : std::invalid_argument(what) {}
};

/// True when every coefficient is finite (no NaN, no +-Inf).
template <typename Derived>
inline bool allFinite(const Eigen::MatrixBase<Derived>& m) {
  return m.allFinite();
}
inline bool isFinite(double v) { return std::isfinite(v); }

/// Validation helpers for parameter structs. Each throws ParamError naming `key`.
/// Closed interval [lo, hi].
inline void requireInRange(const std::string& key, double v, double lo, double hi) {
  if (!std::isfinite(v) || v < lo || v > hi) {
    std::ostringstream os;
    os << key << " = " << v << " is out of range [" << lo << ", " << hi << "]";
    throw ParamError(os.str());
  }
}
/// Half-open interval (lo, hi]: strictly greater than lo.
inline void requireAbove(const std::string& key, double v, double lo,
                         double hi = std::numeric_limits<double>::max()) {
  if (!std::isfinite(v) || v <= lo || v > hi) {
    std::ostringstream os;
    os << key << " = " << v << " is out of range (" << lo << ", " << hi << "]";
    throw ParamError(os.str());
  }
}
/// Every component of a vector in [lo, hi].
template <typename Derived>
inline void requireAllInRange(const std::string& key, const Eigen::MatrixBase<Derived>& v,
                              double lo, double hi) {
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    requireInRange(key + "[" + std::to_string(i) + "]", v(i), lo, hi);
  }
}

/// Why a core unit refused an input. Every unit that takes runtime input counts its
/// rejections in an InputHealth, and on a rejected input either holds its last good output
/// (a "safe hold") or returns a documented safe value. A core unit never outputs NaN/Inf.
enum class Rejection : std::uint8_t { kNone = 0, kNonFinite, kOutOfRange, kStale, kMalformed };

const char* toString(Rejection r);

/// Counters of rejected inputs, one per reason; the node layer publishes them as diagnostics.
struct InputHealth {
  std::uint64_t accepted = 0;
  std::uint64_t non_finite = 0;
  std::uint64_t out_of_range = 0;
  std::uint64_t stale = 0;
  std::uint64_t malformed = 0;
  Rejection last = Rejection::kNone;

  /// Counts one input (inline: every sensor sample and message of every loop passes here).
  void count(Rejection r) {
    last = r;
    switch (r) {
      case Rejection::kNone: ++accepted; break;
      case Rejection::kNonFinite: ++non_finite; break;
      case Rejection::kOutOfRange: ++out_of_range; break;
      case Rejection::kStale: ++stale; break;
      case Rejection::kMalformed: ++malformed; break;
    }
  }
  std::uint64_t rejected() const { return non_finite + out_of_range + stale + malformed; }
};

/// Saturates each component to [-limit, limit].
inline Vec3 clampComponents(const Vec3& v, const Vec3& limit) {
  return v.cwiseMax(-limit).cwiseMin(limit);
}
/// Scales v down (direction kept) so that ||v|| <= max_norm. max_norm >= 0.
inline Vec3 clampNorm(const Vec3& v, double max_norm) {
  const double n = v.norm();
  return (n > max_norm && n > 0.0) ? Vec3(v * (max_norm / n)) : v;
}

}  // namespace core
}  // namespace swarm_teleop
