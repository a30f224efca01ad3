// Eq. (15): the haptic feedback signal y of the PSPM-based teleoperation layer (Sec. II-D),
//
//   y(t) = 1/(lambda N_s) sum_{i in N_s} y_i(t),    y_i := x_dot_i + u^o_i,
//
// and its variants discussed after Theorem 1. Two sides:
//
// UAV side: each UAV i sends BOTH components of y_i separately (x_dot_i, its velocity (1), and
// u^o_i, its VP's obstacle-avoidance control (12)) with a per-source sequence number
// (HapticFeedbackSample). Sending the components rather than their sum lets the master switch
// the feedback form at runtime without any change on the UAVs. uavFeedbackSignal() gives the
// per-agent y_i of a mode (for logging / the paper's notation).
//
// Master side: HapticFeedbackAggregator keeps the latest sample of each source and forms y(k)
// at the reception time t_k from the sources in N_s (AgentSets). Network imperfections:
// - a sample whose seq is EQUAL to the latest accepted seq of that source is a duplicate,
//   OLDER (smaller) seq is out of order: both are dropped and counted (duplicates(),
//   outOfOrder()); so only newer data ever replaces older data. (A UAV that restarts its
//   sequence numbers must be re-admitted with resetSource(id).)
// - optional staleness timeout per source (stale_timeout_s > 0): a source whose latest sample
//   was received more than stale_timeout_s ago is EXCLUDED from y(k) (its old velocity is not
//   fed back as if current); counted once per stale episode in health().stale.
// - sources of N_s that are stale or were never heard from are excluded, and the mean is taken
//   over the n_used fresh sources: y(k) = 1/(lambda n_used) sum_{fresh i in N_s} y_i(k), which
//   IS eq. (15) whenever all of N_s is fresh (n_used = N_s). If n_used = 0, no y(k) is formed
//   (compute() returns false) and the caller simply does not give PSPM a new y(k): ybar is held.
// Whatever the aggregator outputs, the PSPM (pspm.hpp) passifies it (Theorem 1 holds for any
// sequence y(k)); the aggregator's job is only to make y(k) meaningful.
//
// Feedback forms (FeedbackMode; mode strings for YAML/--set feedback.mode):
//   "velocity_and_obstacle": y = 1/(lambda n) sum (x_dot_i + g_o u^o_i)     (= eq. (15), g_o = 1)
//   "velocity":              y = 1/(lambda n) sum x_dot_i                   ([27], after Thm 1)
//   "obstacle":              y = 1/(lambda n) sum g_o u^o_i                 ([27], after Thm 1)
//   "leader":                y = (1/lambda) (x_dot_l + (1/n) sum g_o u^o_i), leader id l.
// The paper writes the leader form as y = x_dot_l + 1/(lambda N) sum u^o_i, i.e. WITHOUT 1/lambda
// on x_dot_l. That is dimensionally inconsistent with (16), where y is compared with the
// device position q [m] (x_dot_l is in m/s; 1/lambda converts m/s to m, as in (15)), so we
// scale x_dot_l by 1/lambda too; the obstacle mean is over the fresh members of N_s.
// g_o = obstacle_gain (default 1) implements the paper's remark (end of Sec. II-D) that the
// obstacle part may be scaled "much larger/steeper" than the velocity part.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "swarm_teleop/core/agent_sets.hpp"
#include "swarm_teleop/core/common.hpp"
#include "swarm_teleop/core/uav_id.hpp"

namespace swarm_teleop {
namespace core {

enum class FeedbackMode : std::uint8_t {
  kVelocityAndObstacle = 0,  ///< eq. (15)
  kVelocity,                 ///< y_i = x_dot_i
  kObstacle,                 ///< y_i = u^o_i
  kLeader,                   ///< y = (1/lambda)(x_dot_l + mean u^o_i)
};

/// "velocity_and_obstacle" | "velocity" | "obstacle" | "leader"; anything else throws
/// ParamError naming "feedback.mode".
FeedbackMode parseFeedbackMode(const std::string& s);
const char* toString(FeedbackMode m);

/// What UAV i sends to the master (both components of y_i, eq. (15)).
struct HapticFeedbackSample {
  UavId id;                                ///< sender, in [1, N]
  std::uint64_t seq = 0;                   ///< per-source sequence number, strictly increasing
  Vec3 vel_ned_mps = Vec3::Zero();         ///< x_dot_i [m/s, NED], eq. (1)
  Vec3 obstacle_ned_mps = Vec3::Zero();    ///< u^o_i [m/s, NED], eq. (12)
};

/// Per-agent y_i of eq. (15) for a mode [m/s, NED]: velocity_and_obstacle -> x_dot + g_o u^o,
/// velocity -> x_dot, obstacle -> g_o u^o, leader -> x_dot + g_o u^o (the leader form is not a
/// per-agent sum; see the aggregator). Non-finite input is the caller's problem here: the
/// aggregator validates what it receives.
Vec3 uavFeedbackSignal(FeedbackMode mode, const Vec3& vel_ned_mps, const Vec3& obstacle_ned_mps,
                       double obstacle_gain = 1.0);

struct HapticFeedbackParams {
  /// N, number of UAVs, [1, 100000]; must equal AgentSets::numAgents().
  int num_agents = 1;
  /// lambda of (14)/(15) [(m/s)/m], (0, 1e4]. Default 20 (same as VelocityCommandParams).
  double lambda = 20.0;
  /// Feedback form, default eq. (15).
  FeedbackMode mode = FeedbackMode::kVelocityAndObstacle;
  /// Leader l for FeedbackMode::kLeader, in [1, N].
  UavId leader_id{1};
  /// g_o, gain on u^o_i [-], [0, 1e3]. Default 1 (eq. (15) exactly).
  double obstacle_gain = 1.0;
  /// Per-source staleness timeout [s], [0, 1e4]; 0 disables. Default 0.5 s.
  double stale_timeout_s = 0.5;
  /// Largest accepted |component| of x_dot_i or u^o_i [m/s], (0, 1e6]. Default 100 m/s.
  double max_abs_component_mps = 100.0;

  /// Throws ParamError naming the key ("feedback.lambda", "feedback.leader_id", ...).
  void validate() const;
};

enum class ReceiveResult : std::uint8_t { kAccepted, kDuplicate, kOutOfOrder, kRejected };

class HapticFeedbackAggregator {
 public:
  explicit HapticFeedbackAggregator(const HapticFeedbackParams& params);

  /// A sample received at local time t_s [s]. Accepted only if finite, in range, id in [1, N]
  /// and seq newer than the latest accepted seq of that source.
  ReceiveResult receive(double t_s, const HapticFeedbackSample& sample);

  /// Forms y(k) [m] at time t_s from the latest fresh samples of the sources in sets.sensing()
  /// (see the header comment). Returns false, leaving *y untouched, if no source is usable
  /// (or sets.numAgents() != N, counted as malformed). Clears hasNewData().
  bool compute(double t_s, const AgentSets& sets, Vec3* y_m);

  /// True when a sample was accepted since the last compute(): the master forms a new y(k)
  /// (a new reception time t_k for PSPM) only then.
  bool hasNewData() const { return new_data_; }

  /// Runtime switches (take effect at the next compute()).
  void setMode(FeedbackMode mode) { params_.mode = mode; }
  /// Throws ParamError naming "feedback.leader_id" if not in [1, N].
  void setLeader(UavId id);
  FeedbackMode mode() const { return params_.mode; }

  /// Forgets source id's latest sample and sequence number (e.g. after that UAV restarted).
  void resetSource(UavId id);

  /// Number of sources used in the last successful compute() (n_used).
  int lastNumUsed() const { return last_used_; }
  std::uint64_t duplicates() const { return duplicates_; }
  std::uint64_t outOfOrder() const { return out_of_order_; }
  /// Latest accepted sample of source id (an empty sample for an id outside [1, N]).
  const HapticFeedbackSample& latest(UavId id) const;
  bool heard(UavId id) const;

  const HapticFeedbackParams& params() const { return params_; }
  const InputHealth& health() const { return health_; }

 private:
  struct Source {
    HapticFeedbackSample sample;
    double t_rx_s = 0.0;
    bool heard = false;
    bool stale = false;
  };
  bool fresh(Source& s, double t_s);

  HapticFeedbackParams params_;
  std::vector<Source> sources_;  // by UavId::index(), sized once
  bool new_data_ = false;
  int last_used_ = 0;
  std::uint64_t duplicates_ = 0;
  std::uint64_t out_of_order_ = 0;
  InputHealth health_;
};

}  // namespace core
}  // namespace swarm_teleop
