#include "swarm_teleop/core/lowpass_filter.hpp"

#include <cmath>

namespace swarm_teleop {
namespace core {

void LowPassFilterParams::validate(const std::string& prefix) const {
  requireInRange(prefix + ".time_constant_s", time_constant_s, 1e-4, 100.0);
  requireInRange(prefix + ".damping", damping, 0.05, 20.0);
  requireAbove(prefix + ".dt_s", dt_s, 0.0, 10.0);
}

Mat2 LowPassFilter3::transition(double wn, double zeta, double t) {
  // A = [[0, 1], [-wn^2, -2 zeta wn]]: trace/2 = s = -zeta wn, discriminant
  // d2 = s^2 - det(A) = wn^2 (zeta^2 - 1). exp(A t) = e^{s t} [c I + sh (A - s I)] with
  // c = cosh(sqrt(d2) t), sh = sinh(sqrt(d2) t)/sqrt(d2) (cos/sin when d2 < 0). A series is
  // used near critical damping so that zeta = 1 is exact and continuous in zeta.
  Mat2 a;
  a << 0.0, 1.0, -wn * wn, -2.0 * zeta * wn;
  const Mat2 a_shift = a - (-zeta * wn) * Mat2::Identity();
  const double s = -zeta * wn;
  const double d2 = wn * wn * (zeta * zeta - 1.0);
  const double x2 = d2 * t * t;  // (delta t)^2, signed
  double ec = 0.0;   // e^{st} c
  double esh = 0.0;  // e^{st} sh
  if (std::abs(x2) < 1e-6) {
    const double es = std::exp(s * t);
    ec = es * (1.0 + x2 / 2.0 + x2 * x2 / 24.0);
    esh = es * t * (1.0 + x2 / 6.0 + x2 * x2 / 120.0);
  } else if (d2 > 0.0) {
    // Overdamped: e^{st} cosh(d t) = (e^{(s+d)t} + e^{(s-d)t}) / 2 cannot overflow (s+d < 0).
    const double d = std::sqrt(d2);
    const double ep = std::exp((s + d) * t);
    const double em = std::exp((s - d) * t);
    ec = 0.5 * (ep + em);
    esh = 0.5 * (ep - em) / d;
  } else {
    const double d = std::sqrt(-d2);
    const double es = std::exp(s * t);
    ec = es * std::cos(d * t);
    esh = es * std::sin(d * t) / d;
  }
  return ec * Mat2::Identity() + esh * a_shift;
}

LowPassFilter3::LowPassFilter3(const LowPassFilterParams& params) : params_(params) {
  params_.validate();
  const double wn = 1.0 / params_.time_constant_s;
  phi_ = transition(wn, params_.damping, params_.dt_s);
  // Gamma = (I - Phi) e1: exact ZOH input matrix, exact unity DC gain (see header).
  gamma_ = Vec2(1.0 - phi_(0, 0), -phi_(1, 0));
}

void LowPassFilter3::reset(const Vec3& value) {
  if (!allFinite(value)) {
    health_.count(Rejection::kNonFinite);
    u_.setZero();
    input_.setZero();
  } else {
    u_ = value;
    input_ = value;
  }
  du_.setZero();
}

void LowPassFilter3::step(const Vec3& input) {
  if (allFinite(input)) {
    input_ = input;
    health_.count(Rejection::kNone);
  } else {
    health_.count(Rejection::kNonFinite);  // hold the last good input
  }
  const Vec3 u = phi_(0, 0) * u_ + phi_(0, 1) * du_ + gamma_(0) * input_;
  const Vec3 du = phi_(1, 0) * u_ + phi_(1, 1) * du_ + gamma_(1) * input_;
  u_ = u;
  du_ = du;
}

}  // namespace core
}  // namespace swarm_teleop
