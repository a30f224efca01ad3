#include "swarm_teleop/core/setpoint_stream_monitor.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <sstream>

namespace swarm_teleop {
namespace core {

namespace {
constexpr double kLimitSlack = 1e-6;  // rounding slack on the setpoint limits

// The 1-based rank r = ceil(0.99 n) of the p99 among n samples (1e-9: 0.99 n is not exact).
std::size_t p99Rank(std::size_t n) {
  return static_cast<std::size_t>(std::ceil(0.99 * static_cast<double>(n) - 1e-9));
}

// Exceedances needed for the p99 of n samples to exceed the threshold: the r-th smallest
// exceeds it iff at least n - r + 1 samples do.
std::size_t exceedancesForP99(std::size_t n) { return n - p99Rank(n) + 1; }
}  // namespace

void SetpointStreamParams::validate() const {
  requireAbove("safe_module.setpoint_timeout_s", setpoint_timeout_s, 0.0, 10.0);
  requireAbove("safe_module.setpoint_nominal_rate_hz", setpoint_nominal_rate_hz, 0.0, 1e4);
  requireAbove("safe_module.min_rate_fraction", min_rate_fraction, 0.0, 1.0);
  requireAbove("safe_module.rate_window_s", rate_window_s, 0.0, 10.0);
  {
    // The window must hold a few setpoints and fit in the arrival ring (with 2x headroom so a
    // faster-than-nominal stream still fills the count).
    const double n = rate_window_s * setpoint_nominal_rate_hz;
    if (n < 4.0 || n > static_cast<double>(SetpointStreamMonitor::kMaxRing) / 2.0) {
      std::ostringstream os;
      os << "safe_module.rate_window_s * safe_module.setpoint_nominal_rate_hz = " << n
         << " is out of range [4, " << SetpointStreamMonitor::kMaxRing / 2 << "]";
      throw ParamError(os.str());
    }
  }
  requireAbove("safe_module.max_jitter_s", max_jitter_s, 0.0, 10.0);
  requireInRange("safe_module.jitter_window_samples", jitter_window_samples, 16.0,
                 static_cast<double>(SetpointStreamMonitor::kMaxRing));
}

SetpointStreamMonitor::SetpointStreamMonitor(const SetpointStreamParams& params)
    : p_((params.validate(), params)) {
  period_s_ = 1.0 / p_.setpoint_nominal_rate_hz;
  rate_threshold_ = p_.min_rate_fraction * p_.rate_window_s * p_.setpoint_nominal_rate_hz;
  reset();
}

void SetpointStreamMonitor::reset() {
  have_sp_ = false;
  last_sp_ = AttitudeSetpoint{};
  t_first_sp_ = t_last_sp_ = t_last_rx_any_sp_ = 0.0;
  have_rx_any_sp_ = false;
  arrivals_.clear();
  gaps_.clear();
  gap_exceed_ = 0;
  last_rate_count_ = 0;
}

SetpointInput SetpointStreamMonitor::classify(const AttitudeSetpoint& sp) const {
  if (!std::isfinite(sp.thrust_N) || !std::isfinite(sp.roll_rad) ||
      !std::isfinite(sp.pitch_rad) || !std::isfinite(sp.yaw_rad)) {
    return SetpointInput::kNonFinite;
  }
  const double tilt = std::acos(std::clamp(std::cos(sp.roll_rad) * std::cos(sp.pitch_rad), -1.0, 1.0));
  if (sp.thrust_N < p_.min_thrust_N - kLimitSlack || sp.thrust_N > p_.max_thrust_N + kLimitSlack ||
      tilt > p_.max_tilt_rad + kLimitSlack) {
    return SetpointInput::kOutOfRange;
  }
  return SetpointInput::kAccepted;
}

SetpointInput SetpointStreamMonitor::observe(double t_s, const AttitudeSetpoint& sp) {
  if (!std::isfinite(t_s)) {
    time_health_.count(Rejection::kNonFinite);
    return SetpointInput::kTimeNonFinite;
  }
  if (have_rx_any_sp_ && t_s < t_last_rx_any_sp_) {
    time_health_.count(Rejection::kMalformed);
    return SetpointInput::kTimeBackward;
  }
  have_rx_any_sp_ = true;
  t_last_rx_any_sp_ = t_s;

  const SetpointInput in = classify(sp);
  if (in != SetpointInput::kAccepted) {
    health_.count(in == SetpointInput::kNonFinite ? Rejection::kNonFinite : Rejection::kOutOfRange);
    return in;
  }
  health_.count(Rejection::kNone);
  if (have_sp_) {
    pushGap(t_s);
  } else {
    t_first_sp_ = t_s;
  }
  arrivals_.push(t_s);
  have_sp_ = true;
  last_sp_ = sp;
  t_last_sp_ = t_s;
  return SetpointInput::kAccepted;
}

// Jitter ring: gap since the previous good setpoint, minus the nominal period.
void SetpointStreamMonitor::pushGap(double t_s) {
  const auto cap = static_cast<std::size_t>(p_.jitter_window_samples);
  if (gaps_.size() == cap) {
    if (gaps_.oldest(0).excess_s > p_.max_jitter_s) --gap_exceed_;
    gaps_.popOldest();
  }
  const double excess = (t_s - t_last_sp_) - period_s_;
  gaps_.push(Gap{excess, t_last_sp_});
  if (excess > p_.max_jitter_s) ++gap_exceed_;
}

SetpointVerdicts SetpointStreamMonitor::verdicts(double t_s, double t_start_s) {
  SetpointVerdicts v;
  const bool after_grace = t_s - t_start_s > p_.startup_grace_s;
  v.stale = have_sp_ ? (t_s - t_last_sp_ > p_.setpoint_timeout_s) : after_grace;
  v.stale_since_s = have_sp_ ? t_last_sp_ : t_start_s;
  // The rate window ends at min(t, last reception + one period): it slides while the next
  // setpoint is merely due, then stops, so a stream that stops altogether is reported as stale
  // (by its own timeout) and not as "rate low" after a few missing periods; a hole of m missing
  // setpoints shows up as m missing in the window only once the stream resumes.
  const double t_end = std::min(t_s, t_last_sp_ + period_s_);
  v.rate_low = rateLow(t_end);
  v.rate_low_since_s = t_end - p_.rate_window_s;
  v.jitter = have_sp_ && t_s - t_first_sp_ >= p_.startup_grace_s && !gaps_.empty() &&
             gap_exceed_ >= exceedancesForP99(gaps_.size());
  if (v.jitter) v.jitter_since_s = jitterFaultStart();
  return v;
}

// The rate verdict of the window ending at t_end_s (none before the windows are full).
bool SetpointStreamMonitor::rateLow(double t_end_s) {
  if (!(have_sp_ && t_end_s - t_first_sp_ >= std::max(p_.startup_grace_s, p_.rate_window_s))) return false;
  int n = 0;
  const double since = t_end_s - p_.rate_window_s;
  for (std::size_t k = 0; k < arrivals_.size() && arrivals_.newest(k) > since; ++k) ++n;
  last_rate_count_ = n;
  return static_cast<double>(n) < rate_threshold_;
}

double SetpointStreamMonitor::jitterFaultStart() const {
  for (std::size_t k = 0; k < gaps_.size(); ++k)  // oldest first
    if (gaps_.oldest(k).excess_s > p_.max_jitter_s) return gaps_.oldest(k).start_s;
  return t_last_sp_;
}

double SetpointStreamMonitor::jitterP99_s() const {
  const std::size_t n = gaps_.size();
  if (n == 0) return 0.0;
  std::array<double, kMaxRing> tmp{};
  for (std::size_t k = 0; k < n; ++k) tmp[k] = gaps_.newest(k).excess_s;
  auto nth = tmp.begin() + static_cast<std::ptrdiff_t>(p99Rank(n) - 1);
  std::nth_element(tmp.begin(), nth, tmp.begin() + static_cast<std::ptrdiff_t>(n));
  return *nth;
}

}  // namespace core
}  // namespace swarm_teleop
