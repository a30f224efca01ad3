#include "swarm_teleop/core/pspm.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace swarm_teleop {
namespace core {

void PspmParams::validate() const {
  for (int i = 0; i < 3; ++i) {
    requireAbove("pspm.B[" + std::to_string(i) + "]", B_Nspm(i), 0.0, 1e3);  // b_i > 0
  }
  requireAllInRange("pspm.K", K_Npm, 0.0, 1e5);
  requireAllInRange("pspm.K_f", Kf_Npm, 0.0, 1e5);
  requireAbove("pspm.E_max", E_max_J, 0.0, 1e6);
  requireInRange("pspm.E0", E0_J, 0.0, E_max_J);
  requireAbove("pspm.max_abs_y_m", max_abs_y_m, 0.0, 1e9);
}

namespace {
const PspmParams& validated(const PspmParams& p) {
  p.validate();
  return p;
}

double halfNormSq(const Vec3& v, const Vec3& k) {  // ||v||_K^2 / 2
  return 0.5 * (k.array() * v.array().square()).sum();
}
}  // namespace

Pspm::Pspm(const PspmParams& params) : params_(validated(params)) {
  E_ = params_.E0_J;
  book_.E0_J = E_;
  book_.last_raw_E_J = E_;
  book_.min_raw_E_J = E_;
}

void Pspm::startInterval(double t_s, const Vec3& q_m) {
  started_ = true;
  t_prev_s_ = t_s;
  t_latest_s_ = t_s;
  qmax_ = q_m;
  qmin_ = q_m;
  q_last_ = q_m;
  zoh_gen_J_ = 0.0;
}

void Pspm::reset(double t_s, const Vec3& q_m, const Vec3& ybar0_m) {
  if (!std::isfinite(t_s) || !allFinite(q_m) || !allFinite(ybar0_m)) {
    health_.count(Rejection::kNonFinite);
    return;
  }
  E_ = params_.E0_J;
  ybar_ = ybar0_m;
  y_ = ybar0_m;
  passthrough_ = modulated_ = 0;
  zoh_debt_J_ = 0.0;
  book_ = PspmEnergyBook{};
  book_.E0_J = E_;
  book_.last_raw_E_J = E_;
  book_.min_raw_E_J = E_;
  startInterval(t_s, q_m);
}

bool Pspm::checkTime(double t_s) {
  if (!std::isfinite(t_s)) {
    health_.count(Rejection::kMalformed);
    return false;
  }
  if (started_ && t_s < t_latest_s_) {
    health_.count(Rejection::kOutOfRange);  // time going backwards would corrupt D_min
    return false;
  }
  return true;
}

bool Pspm::sample(double t_s, const Vec3& q_m) {
  if (!checkTime(t_s)) return false;
  if (!allFinite(q_m)) {
    health_.count(Rejection::kNonFinite);
    return false;
  }
  if (!started_) {
    startInterval(t_s, q_m);
    return true;
  }
  qmax_ = qmax_.cwiseMax(q_m);
  qmin_ = qmin_.cwiseMin(q_m);
  if (params_.zoh_compensation) {
    zoh_gen_J_ += halfNormSq(q_m - q_last_, params_.K_Npm + params_.Kf_Npm);
  }
  q_last_ = q_m;
  t_latest_s_ = t_s;
  return true;
}

Vec3 Pspm::project(const Vec3& q, const Vec3& y, const Vec3& k, double c, double* mu_out) {
  const Vec3 w = y - q;
  auto phi = [&](double mu) {
    double s = 0.0;
    for (int i = 0; i < 3; ++i) {
      if (k(i) > 0.0) {
        const double zi = w(i) / (1.0 + mu * k(i));
        s += k(i) * zi * zi;
      }
    }
    return 0.5 * s;
  };
  auto pointAt = [&](double mu) {
    Vec3 ybar = y;  // k_i = 0: unconstrained, ybar_i = y_i exactly
    for (int i = 0; i < 3; ++i) {
      if (k(i) > 0.0) ybar(i) = q(i) + w(i) / (1.0 + mu * k(i));
    }
    return ybar;
  };
  auto setMu = [&](double mu) {
    if (mu_out != nullptr) *mu_out = mu;
  };

  if (!(phi(0.0) > c)) {  // y inside the ellipsoid: the constraint is inactive
    setMu(0.0);
    return y;
  }
  // Degenerate ellipsoid (no budget): z_i = 0 on every constrained axis.
  double sum_w2_over_k = 0.0;
  for (int i = 0; i < 3; ++i) {
    if (k(i) > 0.0) sum_w2_over_k += w(i) * w(i) / k(i);
  }
  double hi = (c > 1e-300) ? std::sqrt(sum_w2_over_k / (2.0 * c)) : 0.0;
  if (!(c > 1e-300) || !std::isfinite(hi) || !(hi > 0.0)) {
    setMu(std::numeric_limits<double>::infinity());
    Vec3 ybar = y;
    for (int i = 0; i < 3; ++i) {
      if (k(i) > 0.0) ybar(i) = q(i);
    }
    return ybar;
  }
  // Bracket: phi(hi) <= sum w_i^2/(2 k_i hi^2) = c in exact arithmetic; enlarge for rounding.
  for (int it = 0; it < 64 && phi(hi) > c; ++it) hi *= 2.0;
  double lo = 0.0;  // phi(lo) > c (infeasible side), phi(hi) <= c (feasible side)

  // Safeguarded Newton on h(mu) = 1/sqrt(phi(mu)) - 1/sqrt(c): h is increasing and concave
  // (the trust-region secular equation, More & Sorensen), nearly linear, so Newton from the
  // left converges fast and monotonically; the bracket catches any rounding overshoot.
  const double inv_sqrt_c = 1.0 / std::sqrt(c);
  double mu = 0.0;
  for (int it = 0; it < 100; ++it) {
    double p = 0.0;
    double dp = 0.0;  // d phi / d mu
    for (int i = 0; i < 3; ++i) {
      if (k(i) > 0.0) {
        const double d = 1.0 + mu * k(i);
        const double zi = w(i) / d;
        p += k(i) * zi * zi;
        dp -= 2.0 * k(i) * k(i) * zi * zi / d;
      }
    }
    p *= 0.5;
    dp *= 0.5;
    if (p > c) {
      lo = std::max(lo, mu);
    } else {
      hi = std::min(hi, mu);
      if (p == c) break;
    }
    const double h = 1.0 / std::sqrt(p) - inv_sqrt_c;
    const double dh = -0.5 * dp / (p * std::sqrt(p));
    double next = (dh > 0.0 && std::isfinite(h / dh)) ? mu - h / dh : 0.5 * (lo + hi);
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    if (std::abs(next - mu) <= 4.0 * std::numeric_limits<double>::epsilon() * next) {
      mu = next;
      break;
    }
    mu = next;
  }
  // Newton approaches from the infeasible side: probe just above the root so that the bracket
  // is tight, then bisect to adjacent doubles and return the FEASIBLE end (E(k) >= 0).
  if (phi(mu) > c) lo = std::max(lo, mu);
  const double probe = lo * (1.0 + 1e-13) + std::numeric_limits<double>::min();
  if (probe < hi && !(phi(probe) > c)) hi = probe;
  for (int it = 0; it < 2200; ++it) {
    const double mid = lo + 0.5 * (hi - lo);
    if (!(mid > lo && mid < hi)) break;
    if (phi(mid) > c) {
      lo = mid;
    } else {
      hi = mid;
    }
  }
  setMu(hi);
  return pointAt(hi);
}

PspmUpdate Pspm::update(double t_k_s, const Vec3& q_tk_m, const Vec3& y_k_m) {
  if (!checkTime(t_k_s)) return PspmUpdate::kRejected;
  if (!allFinite(q_tk_m) || !allFinite(y_k_m)) {
    health_.count(Rejection::kNonFinite);
    return PspmUpdate::kRejected;
  }
  if (y_k_m.cwiseAbs().maxCoeff() > params_.max_abs_y_m) {
    health_.count(Rejection::kOutOfRange);
    return PspmUpdate::kRejected;
  }
  health_.count(Rejection::kNone);
  if (!started_) startInterval(t_k_s, q_tk_m);
  // Close the interval [t_{k-1}, t_k]: q(t_k) belongs to it (q is continuous).
  qmax_ = qmax_.cwiseMax(q_tk_m);
  qmin_ = qmin_.cwiseMin(q_tk_m);
  const double dt = t_k_s - t_prev_s_;
  double d_min = 0.0;  // zero-length interval: no time elapsed, no dissipation harvested
  if (dt > 0.0) {
    d_min = (params_.B_Nspm.array() * (qmax_ - qmin_).array().square()).sum() / dt;
    if (!std::isfinite(d_min)) d_min = 0.0;  // dt denormal: harvesting 0 is conservative
  }
  const double d_min_raw = d_min;
  if (params_.zoh_compensation) {
    const double g = zoh_gen_J_ + halfNormSq(q_tk_m - q_last_, params_.K_Npm + params_.Kf_Npm);
    book_.zoh_J += g;
    const double net = d_min - g - zoh_debt_J_;
    zoh_debt_J_ = net < 0.0 ? -net : 0.0;
    d_min = net < 0.0 ? 0.0 : net;
  }

  const double p_old = halfNormSq(q_tk_m - ybar_, params_.K_Npm);
  const double budget = p_old + E_ + d_min;  // c: the ellipsoid "radius" (energy)
  double mu = 0.0;
  const Vec3 ybar_new = project(q_tk_m, y_k_m, params_.K_Npm, budget, &mu);
  const bool passthrough = (mu == 0.0);
  const double p_new = halfNormSq(q_tk_m - ybar_new, params_.K_Npm);
  const double delta_p = p_new - p_old;
  double e_raw = budget - p_new;  // = E(k-1) + D_min(k-1) - DeltaP(k)

  book_.harvested_J += d_min;
  book_.jumps_J += delta_p;
  book_.last_D_min_J = d_min_raw;
  book_.last_DeltaP_J = delta_p;
  book_.last_raw_E_J = e_raw;
  book_.min_raw_E_J = std::min(book_.min_raw_E_J, e_raw);
  if (e_raw < 0.0) {  // only rounding can get here (projection returns the feasible end)
    book_.rounding_J += -e_raw;
    e_raw = 0.0;
  }
  if (e_raw > params_.E_max_J) {  // ceil off E (Sec. II-D): discard the surplus
    book_.discarded_J += e_raw - params_.E_max_J;
    e_raw = params_.E_max_J;
  }
  E_ = e_raw;
  ybar_ = ybar_new;
  y_ = y_k_m;
  if (passthrough) {
    ++passthrough_;
  } else {
    ++modulated_;
  }
  startInterval(t_k_s, q_tk_m);
  return passthrough ? PspmUpdate::kPassThrough : PspmUpdate::kModulated;
}

Vec3 Pspm::force_N(const Vec3& q_m, const Vec3& qdot_mps) {
  if (!allFinite(q_m) || !allFinite(qdot_mps)) {
    health_.count(Rejection::kNonFinite);
    return Vec3::Zero();
  }
  // eq. (16): tau = -B q_dot - K_f q - K (q - ybar(k)), diagonal gains.
  return -(params_.B_Nspm.cwiseProduct(qdot_mps)) - params_.Kf_Npm.cwiseProduct(q_m) -
         params_.K_Npm.cwiseProduct(q_m - ybar_);
}

double Pspm::potential_J(const Vec3& q_m) const {
  return halfNormSq(q_m - ybar_, params_.K_Npm) + halfNormSq(q_m, params_.Kf_Npm);
}

}  // namespace core
}  // namespace swarm_teleop
