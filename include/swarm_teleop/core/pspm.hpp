// Passive set-position modulation (PSPM, [10]) and the master control (16) of Sec. II-D:
//
//   tau(t) = -B q_dot - K_f q - K (q - ybar(k)),   t in [t_k, t_{k+1}),            (16)
//
// with diagonal B > 0, K >= 0, K_f >= 0 (Vec3 of diagonal entries), and ybar(k), the PSPM of
// the received haptic signal y(k) (haptic_feedback.hpp), defined at each reception time t_k by
//
//   min_ybar ||y(k) - ybar||   subject to   E(k) = E(k-1) + D_min(k-1) - DeltaP(k) >= 0,
//
//   D_min(k-1) = 1/(t_k - t_{k-1}) sum_i b_i (qmax_i - qmin_i)^2   over [t_{k-1}, t_k],
//   DeltaP(k)  = ||q(t_k) - ybar(k)||_K^2 / 2 - ||q(t_k) - ybar(k-1)||_K^2 / 2.
//
// D_min is a conservative estimate of the energy dissipated by B over the interval
// (Cauchy-Schwarz: (qmax - qmin)^2 <= (t_k - t_{k-1}) int q_dot^2 dt), re-harvested into the
// virtual reservoir E. After the update E is capped at E_max (E-bar), the surplus discarded.
// With P = ||q - ybar||_K^2/2 + ||q||_{K_f}^2/2 this yields master passivity (17):
//   int_0^T f^T q_dot dt >= -(kappa(0) + P(0) + E(0)),
// because the only energy the controller can create is at the jumps of ybar, and every jump
// is paid from E, which is never negative. (The K_f term never jumps: q is continuous, so
// DeltaP involves K only.)
//
// Exact solution of the PSPM problem. With w = y(k) - q(t_k) and z = ybar - q(t_k), the
// constraint is the K-weighted ellipsoid ||z||_K^2/2 <= c := ||q - ybar(k-1)||_K^2/2 + E(k-1)
// + D_min(k-1), centred at q(t_k), which always contains ybar(k-1) (c >= its own term). If
// y(k) is inside, ybar = y(k) (bit-exact). Otherwise ybar is the Euclidean projection onto the
// ellipsoid: KKT gives z = (I + mu K)^-1 w, i.e. z_i = w_i / (1 + mu k_i), mu > 0 the unique
// root of phi(mu) = sum_i k_i w_i^2 / (2 (1 + mu k_i)^2) = c (phi strictly decreasing). It is
// solved by safeguarded Newton on 1/sqrt(phi) - 1/sqrt(c) (concave, nearly linear) inside a
// bracket [0, mu_hi], then refined to adjacent doubles, returning the FEASIBLE end, so E(k)
// >= 0 holds to rounding (the residue, at most a few ulps, is clamped and booked). Components
// with k_i = 0 are unconstrained: ybar_i = y_i. Valid for any diagonal K (non-isotropic).
//
// What the caller passes (master loop at 2.5 kHz):
//   every control step:        sample(t, q)            -> tracks qmax/qmin for D_min
//   on each new y(k):          update(t_k, q(t_k), y(k)) -> new ybar(k), E(k)
//   every control step:        force_N(q, q_dot)       -> tau of (16), held (ZOH) over the step
// PSPM passifies ANY sequence y(k) it is given (lost, duplicated, reordered, huge jumps): (17)
// holds regardless; the aggregator drops duplicate/older packets only so that y(k) is
// meaningful. Times must be non-decreasing over all calls (a call with an earlier time is
// rejected and counted as out_of_range). t_k == t_{k-1} (two updates in one control step) is
// allowed: a zero-length interval harvests D_min = 0 (no time, no dissipation; never 0/0).
// Non-finite or out-of-range y(k), q or t: rejected and counted, ybar and E held. Never NaN.
#pragma once

#include <cstdint>

#include "swarm_teleop/core/common.hpp"

namespace swarm_teleop {
namespace core {

struct PspmParams {
  /// Diagonal of B [N s/m], each in (0, 1e3]. Default 3 N s/m.
  Vec3 B_Nspm = Vec3::Constant(3.0);
  /// Diagonal of K [N/m], each in [0, 1e5]. Default 100 N/m.
  Vec3 K_Npm = Vec3::Constant(100.0);
  /// Diagonal of K_f [N/m], each in [0, 1e5]. Default 0 (as in the paper's experiments).
  Vec3 Kf_Npm = Vec3::Zero();
  /// Initial reservoir energy E(0) [J], in [0, E_max]. Default 0.5 J.
  double E0_J = 0.5;
  /// Reservoir cap E-bar [J], in (0, 1e6]. Default 1 J.
  double E_max_J = 1.0;
  /// Largest accepted |y_i(k)| [m], in (0, 1e9]. Default 1e6 m (only to reject corrupt data:
  /// large but finite jumps are passified, not rejected).
  double max_abs_y_m = 1e6;
  /// Sampled-data (ZOH) compensation, default false (the paper's PSPM exactly). The master
  /// applies tau of (16) held constant over each control step; over a step with displacement
  /// dq the held springs K, K_f then do ||dq||_{K+K_f}^2/2 MORE work on the device than the
  /// continuous law would (the classical sampled-data energy leak, exactly computable from
  /// consecutive samples). When true, this energy G is subtracted from the harvest:
  /// E(k) = E(k-1) + max(0, D_min(k-1) - G(k-1) - debt) - DeltaP(k), with any unpaid G carried
  /// as debt to the next interval, so (17) also holds for the SAMPLED controller up to a
  /// bounded (non-accumulating) damping term. Requires sample() at every control step.
  bool zoh_compensation = false;

  /// Throws ParamError naming the key ("pspm.B[0]", "pspm.E0", ...).
  void validate() const;
};

/// Cumulative energy bookkeeping since reset (all [J]):
///   E = E0 + harvested - jumps - discarded + rounding   (to rounding).
/// (with zoh_compensation, harvested = sum max(0, D_min - G - debt).)
struct PspmEnergyBook {
  double E0_J = 0.0;          ///< E(0)
  double harvested_J = 0.0;   ///< sum of the harvest (D_min(k-1), minus G if compensated)
  double zoh_J = 0.0;         ///< sum of the sampled-data energy G (zoh_compensation only)
  double jumps_J = 0.0;       ///< sum of DeltaP(k) (energy the jumps of ybar injected)
  double discarded_J = 0.0;   ///< energy dropped by the cap E_max
  double rounding_J = 0.0;    ///< negative rounding residues of E clamped to 0 (>= 0, tiny)
  double last_raw_E_J = 0.0;  ///< E(k) of the last update before clamping/capping
  double min_raw_E_J = 0.0;   ///< smallest last_raw_E_J seen (should be >= -1e-12 or so)
  double last_D_min_J = 0.0;  ///< D_min(k-1) of the last update (before compensation)
  double last_DeltaP_J = 0.0; ///< DeltaP(k) of the last update
};

enum class PspmUpdate : std::uint8_t {
  kPassThrough,  ///< y(k) satisfied the constraint: ybar(k) = y(k) exactly
  kModulated,    ///< ybar(k) = projection of y(k) onto the energy ellipsoid
  kRejected,     ///< bad input: nothing changed
};

class Pspm {
 public:
  explicit Pspm(const PspmParams& params);

  /// Restarts: E = E0, ybar = ybar0_m, bookkeeping cleared, first interval starts at
  /// (t_s, q_m). Non-finite arguments are rejected (counted) and ignored.
  void reset(double t_s, const Vec3& q_m, const Vec3& ybar0_m = Vec3::Zero());

  /// Master configuration sample q [m] at time t_s [s] (every control step): updates qmax/qmin
  /// of the current interval. Returns false if rejected (non-finite, time going backwards).
  /// Before the first reset()/update() the first sample starts the first interval.
  bool sample(double t_s, const Vec3& q_m);

  /// Reception of y(k) [m] at t_k [s] with the device configuration q(t_k) [m]. Computes
  /// D_min(k-1), ybar(k) (exact projection), E(k) (capped). See the header comment.
  PspmUpdate update(double t_k_s, const Vec3& q_tk_m, const Vec3& y_k_m);

  /// tau of eq. (16) [N] for configuration q [m] and velocity q_dot [m/s]. Non-finite input
  /// -> zero force (safe value), counted.
  Vec3 force_N(const Vec3& q_m, const Vec3& qdot_mps);

  /// Controller potential P = ||q - ybar||_K^2/2 + ||q||_{K_f}^2/2 [J] (storage of (16)).
  double potential_J(const Vec3& q_m) const;

  /// Exact PSPM projection (exposed for tests): the point of the ellipsoid
  /// {q + z : sum_i k_i z_i^2 / 2 <= c} closest to y (Euclidean). Returns y itself if inside.
  /// k_i >= 0, c >= 0. *mu_out (optional) receives the multiplier (0 if inside, +inf if c=0).
  static Vec3 project(const Vec3& q, const Vec3& y, const Vec3& k, double c,
                      double* mu_out = nullptr);

  double E_J() const { return E_; }
  const Vec3& ybar_m() const { return ybar_; }
  /// Last ACCEPTED y(k) [m].
  const Vec3& y_m() const { return y_; }
  std::uint64_t updates() const { return passthrough_ + modulated_; }
  std::uint64_t passThroughCount() const { return passthrough_; }
  std::uint64_t modulatedCount() const { return modulated_; }
  const PspmEnergyBook& energy() const { return book_; }
  const PspmParams& params() const { return params_; }
  const InputHealth& health() const { return health_; }

 private:
  bool checkTime(double t_s);
  void startInterval(double t_s, const Vec3& q_m);

  PspmParams params_;
  double E_ = 0.0;
  Vec3 ybar_ = Vec3::Zero();
  Vec3 y_ = Vec3::Zero();
  bool started_ = false;
  double t_prev_s_ = 0.0;   // t_{k-1}
  double t_latest_s_ = 0.0; // latest time seen by any call (monotonicity)
  Vec3 qmax_ = Vec3::Zero();
  Vec3 qmin_ = Vec3::Zero();
  Vec3 q_last_ = Vec3::Zero();  // last sample (ZOH compensation)
  double zoh_gen_J_ = 0.0;      // G of the current interval
  double zoh_debt_J_ = 0.0;     // unpaid G carried over
  std::uint64_t passthrough_ = 0;
  std::uint64_t modulated_ = 0;
  PspmEnergyBook book_;
  InputHealth health_;
};

}  // namespace core
}  // namespace swarm_teleop
