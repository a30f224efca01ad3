// One kinematic virtual point (VP) of the VP control layer, eq. (10) (paper Section II-C):
//
//     p_dot_i = u^t_i + u^c_i + u^o_i                                              (10)
//     u^c_i = - sum_{j in N_i} d phi^c_ij(||p_i - p_j||^2) / d p_i                 (11)
//     u^o_i = - sum_{r in O_i} d phi^o_ir(||p_i - p^o_r||) / d p_i                 (12)
//
// and, beyond the paper, the proximity term between every pair of VPs within range
// (proximity_potential.hpp), added to the right-hand side of (10):
//
//     u^p_i = - sum_{j != i, ||p_i - p_j|| < R} d phi^p(||p_i - p_j||) / d p_i          (10')
//
// "Each UAV numerically integrates this kinematic evolution equation (10) over the sampling
// time (e.g. 150 Hz)": one VirtualPoint per UAV, fed its own u^t_i, the latest positions of
// its neighbours on G (eq. (11)), those of the other VPs near it (its peers, for u^p: every VP
// that may be within range R; the farther ones cost a distance each and add nothing), and the
// obstacle list (only obstacles closer than the influence distance d contribute: O_i).
//
// Integration (why not plain explicit Euler): near the barriers phi^c / phi^o are stiff
// (|d^2 psi| up to ~200 1/s with the defaults) and their gradients are large (up to g_max =
// 10 m/s = 6.7 cm per 150 Hz step), so one Euler step can jump over a barrier or chatter.
// Each step therefore integrates eq. (10) with adaptive explicit-Euler sub-steps, neighbours
// and obstacles frozen at their sampled values (as on the real system):
//   * a sub-step moves the VP at most min(max_substep_m, substep_clearance_fraction * c),
//     c = the smallest clearance to a barrier (edge: r - d_col and d_sep - r; peer within range:
//     r - d_p; obstacle: delta - r_c), floored at 1 mm; at most max_substeps sub-steps per step;
//   * the path length of one step is capped at max_speed_mps * dt (a hard per-step
//     displacement limit, which also bounds the "Jacobi" overshoot when two neighbours move
//     toward each other's previous positions in the same step).
// In nominal conditions (|p_dot| dt <= max_substep_m, away from barriers) this is exactly
// one explicit Euler step, p(k+1) = p(k) + dt p_dot(k), and the reported dp equals eq. (10)
// at p(k); then the Proposition 1 identity sum_i p_dot_i = N_t u^t holds for the realised
// velocities too. Effect on Proposition 1: sub-steps resolve the same ODE more accurately
// (same equilibria); the speed cap scales p_dot by a factor in (0, 1] (direction kept), which
// keeps every V_dot term's sign but breaks the exact sum identity while active; the cap is
// sized (6 m/s) above |u^t| + typical potential speeds so it only acts next to a barrier, and
// each activation is counted (speedCapCount()). The eq. (10) value itself (ut + uc + uo in
// VpState) always satisfies the identity to rounding.
//
// Obstacle braking (a departure from the paper, on by default with a_b = 1 m/s^2;
// obstacle_braking_mps2 = 0 is eq. (10) as it is): the VP is kinematic and eq. (12) can stop it
// within a few centimetres,
// which its UAV, a mass with a tilt limit tracking it through (7), cannot follow: at 2 m/s the
// UAV overshot its stopped VP by 0.4-0.6 m into the obstacle (the Monte Carlo campaign,
// docs/reliability.md). So the velocity of eq. (10) is limited toward each obstacle within
// braking range: its component along the obstacle's inward normal is at most
//     v_max(delta) = sqrt(2 a_b max(0, delta - r_c)),     a_b = obstacle_braking_mps2,
// the speed from which a body braking at a_b stops at the collision margin r_c. Only the
// approaching component is reduced (the rest of p_dot is kept), so the VP slows down along a
// braking curve its UAV can follow, from delta = r_c + v^2 / (2 a_b) on (beyond eq. (12)'s
// influence distance for a fast VP). Every limited step is counted (brakingCount()). Like the
// speed cap, it breaks the exact sum identity of Proposition 1 while it acts; it never adds
// speed, and it acts only on VPs approaching an obstacle faster than the braking curve: in the
// paper's gentle experiments (the five scenarios of config/scenarios) it never does, and their
// flights are the same with it as without. In the 1000-run Monte Carlo campaign it removed two of
// the three runs whose UAV hit an obstacle its VP had stopped in front of (docs/reliability.md).
//
// Smooth acceleration for the position controller (eq. 7 feed-forward): ddp is the finite
// difference of dp over the step, clamped to max_raw_accel_mps2, passed through a first-order
// low-pass with time constant accel_filter_tau_s, and clamped to max_accel_mps2 (NED, m/s^2).
//
// Bad input: non-finite u^t -> treated as zero (counted non_finite); |u^t| > max_ut_mps ->
// scaled to max_ut_mps (counted out_of_range); non-finite neighbour position -> that neighbour
// treated as absent this step (counted non_finite); likewise a peer (a peer carrying the VP's
// own id: counted malformed); non-finite / non-positive / too large dt
// -> the step is skipped and the last state held (counted). The state is never NaN/Inf.
#pragma once

#include "swarm_teleop/core/common.hpp"
#include "swarm_teleop/core/inter_vp_potential.hpp"
#include "swarm_teleop/core/obstacle_potential.hpp"
#include "swarm_teleop/core/obstacles.hpp"
#include "swarm_teleop/core/proximity_potential.hpp"

#include <cstddef>
#include <vector>

namespace swarm_teleop {
namespace core {

/// Parameters of one VP (same for all VPs of a team).
struct VpParams {
  InterVpParams inter_vp;      ///< phi^c of eq. (11)
  ObstacleParams obstacle;     ///< phi^o of eq. (12)
  ProximityParams proximity;   ///< phi^p between every pair within range (10')
  double dt_s = 1.0 / 150.0;   ///< nominal step [s], (0, 1]: the paper's 150 Hz
  /// Step sizes accepted by step() [s]: dt in (0, max_dt_s]; larger dt is rejected (hold).
  double max_dt_s = 0.1;
  /// Cap on the realised VP speed (path length per step / dt) [m/s], (0, 100]. Default 6.
  double max_speed_mps = 6.0;
  /// Largest displacement of one sub-step [m], (0, 1]. Default 0.02 (3 m/s at 150 Hz).
  double max_substep_m = 0.02;
  /// Sub-step displacement <= this fraction of the clearance to the nearest barrier, (0, 1].
  double substep_clearance_fraction = 0.25;
  /// Sub-steps per step, [1, 1000]; time left when reached is dropped (counted).
  int max_substeps = 64;
  /// |u^t| accepted [m/s], (0, 100]; larger commands are scaled down and counted.
  double max_ut_mps = 10.0;
  /// Time constant of the p_ddot low-pass [s], [0, 10] (0 = no filtering). Default 0.01 (the
  /// flight's: little lag on the feed-forward of eq. (7)).
  double accel_filter_tau_s = 0.01;
  /// Clamp of the raw finite-difference acceleration [m/s^2], (0, 1e4]. Default 50.
  double max_raw_accel_mps2 = 50.0;
  /// Bound of the output p_ddot [m/s^2], (0, 1e4]. Default 10.
  double max_accel_mps2 = 10.0;
  /// a_b of the obstacle braking curve [m/s^2], [0, 100]; 0 = off: eq. (10) as it is. Default
  /// 1: the UAV itself brakes at up to g tan 30 deg = 5.7 m/s^2 at the tilt limit, but it must
  /// also catch up with its VP's turns (2 m/s^2 let seed 336 of the campaign through, 1 did not).
  double obstacle_braking_mps2 = 1.0;

  /// Throws ParamError naming "vp.<key>" (or "inter_vp.<key>", "obstacle_potential.<key>").
  void validate() const;
  /// How far a VP looks for proximity peers [m]: the range R of (10') plus one step at the speed
  /// cap (a peer farther than this cannot come within R during the step).
  double peerReach_m() const { return proximity.range_m + max_speed_mps * dt_s; }
};

/// A neighbour j in N_i: its agent id (for the coincident-VP tie-break) and d_des of (i, j).
struct NeighbourSpec {
  int id = 0;              ///< neighbour's agent index (!= own id)
  double desired_m = 2.0;  ///< d_des [m] in (d_col, d_sep)
};

/// Another VP that may be within the proximity range: its agent index (for the coincident-VP
/// tie-break) and its latest known position.
struct VpPeer {
  int id = 0;                       ///< the peer's agent index (!= own id)
  Vec3 p_ned_m = Vec3::Zero();      ///< its VP position [m], NED
};

/// Output of one VP step. All NED, SI.
struct VpState {
  Vec3 p_ned_m = Vec3::Zero();       ///< VP position p_i(k+1) [m]
  /// VP velocity over the last step [m/s] = (p(k+1) - p(k)) / dt; equals eq. (10) at p(k)
  /// exactly when the step was a single unclamped Euler step and not braked. |.| <= max_speed_mps.
  Vec3 dp_ned_mps = Vec3::Zero();
  Vec3 ddp_ned_mps2 = Vec3::Zero();  ///< smoothed p_ddot [m/s^2], |.| <= max_accel_mps2
  Vec3 ut_ned_mps = Vec3::Zero();    ///< u^t_i used (after rejection/clamping) [m/s]
  Vec3 uc_ned_mps = Vec3::Zero();    ///< u^c_i of eq. (11) at p(k) [m/s]
  Vec3 uo_ned_mps = Vec3::Zero();    ///< u^o_i of eq. (12) at p(k) [m/s]
  Vec3 up_ned_mps = Vec3::Zero();    ///< u^p_i of (10'), the proximity term, at p(k) [m/s]
  int substeps = 0;                  ///< sub-steps of the last step (0 = held or at rest)
  bool speed_capped = false;         ///< the per-step displacement cap acted
  bool braked = false;               ///< the obstacle braking curve limited the last step
};

class VirtualPoint {
 public:
  /// `id`: own agent index; `p0_ned_m`: initial VP position (finite, else ParamError
  /// "vp.p0_ned_m[k]"); `neighbours`: N_i with desired distances (each validated against
  /// params.inter_vp: ParamError "inter_vp.desired_m" / "vp.neighbours[k].id").
  VirtualPoint(const VpParams& params, int id, const Vec3& p0_ned_m,
               std::vector<NeighbourSpec> neighbours);

  /// What one step reads besides u^t: the VPs around it and the obstacles. Pointers may be
  /// null when their count is 0.
  struct Surroundings {
    /// neighbours[k] is the latest position of neighbours()[k]; n_neighbours must equal
    /// neighbours().size() (missing entries are treated as absent and counted malformed).
    const Vec3* neighbours = nullptr;
    std::size_t n_neighbours = 0;
    /// The other VPs that may be within the proximity range (any order; G neighbours included
    /// or not: u^p acts on every pair within range either way).
    const VpPeer* peers = nullptr;
    std::size_t n_peers = 0;
    const Obstacle* obstacles = nullptr;
    std::size_t n_obstacles = 0;
  };

  /// One step of eq. (10) with (10'). Allocation-free. Returns the new state (also state()).
  const VpState& step(double dt_s, const Vec3& u_t_ned_mps, const Surroundings& around);
  /// The same with no peers (neighbours on G and obstacles only).
  const VpState& step(double dt_s, const Vec3& u_t_ned_mps,
                      const std::vector<Vec3>& neighbour_pos_ned_m,
                      const std::vector<Obstacle>& obstacles) {
    return step(dt_s, u_t_ned_mps,
                Surroundings{neighbour_pos_ned_m.data(), neighbour_pos_ned_m.size(), nullptr, 0,
                             obstacles.data(), obstacles.size()});
  }

  /// The terms of the right-hand side at one position, as field() computes them.
  struct Field {
    Vec3 velocity_ned_mps = Vec3::Zero();  ///< eq. (10) with (10'), braking applied
    Vec3 uc_ned_mps = Vec3::Zero();        ///< u^c of (11)
    Vec3 uo_ned_mps = Vec3::Zero();        ///< u^o of (12)
    Vec3 up_ned_mps = Vec3::Zero();        ///< u^p of (10')
    double clearance_m = 0.0;              ///< smallest barrier clearance [m] (+inf: none in range)
    bool braked = false;                   ///< the braking curve acted
  };
  /// Right-hand side of eq. (10) with (10') at position p with the given (finite) u^t. Entries
  /// of around.neighbours with valid[k] == 0 are skipped (valid may be null = all valid); peers
  /// that are not usable (usablePeer) are skipped. With obstacle braking on, the velocity is
  /// limited by the braking curve (header).
  Field field(const Vec3& p_ned_m, const Vec3& u_t_ned_mps, const Surroundings& around,
              const unsigned char* valid = nullptr) const;
  /// v_max(delta) of the braking curve [m/s] (+inf when braking is off).
  double brakingSpeed_mps(double delta_m) const;

  /// Re-initialises position, clears velocity/acceleration filter (health kept).
  void reset(const Vec3& p0_ned_m);

  const VpState& state() const { return state_; }
  const InputHealth& health() const { return health_; }
  const VpParams& params() const { return params_; }
  int id() const { return id_; }
  const std::vector<NeighbourSpec>& neighbours() const { return neighbours_; }
  const InterVpPotential& edgePotential(std::size_t k) const { return edge_pot_[k]; }
  const ObstaclePotential& obstaclePotential() const { return obs_pot_; }
  const ProximityPotential& proximityPotential() const { return prox_pot_; }
  /// Whether a peer's entry can be used (finite, not beyond 1e6 m, not the VP itself).
  bool usablePeer(const VpPeer& peer) const {
    return peer.id != id_ && peer.p_ned_m.allFinite() && peer.p_ned_m.cwiseAbs().maxCoeff() <= 1e6;
  }
  std::uint64_t speedCapCount() const { return speed_caps_; }
  std::uint64_t substepLimitCount() const { return substep_limits_; }
  std::uint64_t brakingCount() const { return brakings_; }

 private:
  /// The step's inputs screened and counted in health_: u^t non-finite -> 0, too large -> scaled
  /// to max_ut_mps (into *ut); each neighbour marked usable or not in valid_. True when any
  /// input was rejected.
  bool screenInputs(const Vec3& u_t_ned_mps, const Surroundings& around, Vec3* ut_ned_mps);
  /// The sub-stepped explicit Euler of eq. (10) over dt from the current position, starting on
  /// the field f0 at it (header: the path-length cap, the clearance-limited sub-step).
  struct Integration {
    Vec3 p_ned_m;    ///< the position after dt [m, NED]
    double t_rem_s;  ///< time not integrated (at rest, or capped) [s]
    int substeps;
    bool capped, braked;  ///< the path-length cap / the braking curve acted
  };
  Integration integrate(double dt, const Vec3& ut_ned_mps, const Surroundings& around, const Field& f0);
  /// p_ddot: the clamped finite difference of p_dot through a first-order low-pass [m/s^2].
  Vec3 smoothedAcceleration(const Vec3& dp_ned_mps, double dt) const;

  VpParams params_;
  int id_;
  std::vector<NeighbourSpec> neighbours_;
  std::vector<InterVpPotential> edge_pot_;
  std::vector<unsigned char> valid_;  // per-step neighbour validity (preallocated)
  static constexpr int kMaxBraking = 16;  // the nearest obstacles within braking reach, per evaluation
  mutable ObstacleQuery near_[kMaxBraking];  // scratch of field() (a VirtualPoint is not shared)
  ObstaclePotential obs_pot_;
  ProximityPotential prox_pot_;
  VpState state_;
  InputHealth health_;
  std::uint64_t speed_caps_ = 0, substep_limits_ = 0, brakings_ = 0;
  double braking_range_m_ = 0.0;  // delta beyond which no obstacle can limit (fastest VP)
  bool have_prev_dp_ = false;
};

}  // namespace core
}  // namespace swarm_teleop
