// VP-UAV tracking error measured online from the published streams, without ROS (viz_node is
// the thin ROS host that publishes it on /viz/tracking; tested by
// test/adapters/test_tracking_probe.cpp).
//
// The measure is the observer's reading of eq. (7)'s goal, |p_i - x_i|: how far UAV i is from its
// virtual point, from what the flight publishes (the VP's state and the UAV's odometry), not
// from inside either loop. The pairing is by header stamp, so that no delivery delay of the
// observer counts:
//   * each odometry sample (stamp t_o) is paired with the VP sample of UAV i whose stamp is
//     nearest to t_o (the earlier one on a tie), if |t_vp - t_o| < max_gap_s (10 ms);
//   * odometry stamped within settle_s (1 s) of the first odometry of any UAV is not paired
//     (the take-off transient);
//   * error = |p_vp - p_odom| (Euclidean, metres, in the frame both are published in).
// It is the pairing of scripts/swarm_figures/flight_data.py on a bag and of flight_monitor.py
// when it reads the raw streams itself.
//
// Online: a pairing is final once no nearer VP can still arrive. VPs of one UAV arrive in stamp
// order (one publisher), so an odometry sample is final once a VP stamped at or after
// t_o + max_gap_s has arrived, or once the caller's clock is final_after_s (0.5 s) past t_o (a VP
// stream that stopped: the pairs it still has are used). A VP that arrives out of stamp order
// is inserted in order. VPs older than keep_s (2 s) before the newest are dropped, except those an
// odometry sample still waiting may need, so memory stays bounded (about 300 per UAV at 150 Hz,
// with process() called at least every final_after_s).
//
// Windows: takeWindow() returns, per UAV, the largest error, the number of pairs and the newest
// paired odometry stamp since the previous call (the caller publishes one window per period;
// an observer takes the maximum over the windows it wants).
//
// Units: seconds (any one time base for every stamp), metres. Non-finite samples are rejected
// by the caller (viz_node counts them) and must not be offered.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <vector>

#include "swarm_teleop/core/common.hpp"
#include "swarm_teleop/core/uav_id.hpp"

namespace swarm_teleop {
namespace adapters {

struct TrackingProbeParams {
  double max_gap_s = 0.01;      ///< largest |t_vp - t_o| of a pair (exclusive)
  double settle_s = 1.0;        ///< odometry within this of the first odometry is not paired
  double final_after_s = 0.5;   ///< an odometry sample is final this long after its stamp
  double keep_s = 2.0;          ///< VPs kept behind the newest one
  void validate() const;        ///< throws core::ParamError
};

/// One UAV's part of a window.
struct TrackingWindowUav {
  double max_error_m = 0.0;     ///< largest error of the window's pairs (0 without pairs)
  std::uint32_t pairs = 0;      ///< pairs in the window
  double last_odom_s = 0.0;     ///< stamp of the newest paired odometry (0 without pairs)
};

class TrackingProbe {
 public:
  TrackingProbe(int num_uavs, const TrackingProbeParams& p = {});

  /// Samples of UAV id; ids outside the team are ignored and counted.
  void addVp(core::UavId id, double stamp_s, const core::Vec3& p_m);
  void addOdom(core::UavId id, double stamp_s, const core::Vec3& p_m);
  /// Pairs every odometry sample that is final at the caller's time now_s (same time base).
  void process(double now_s);
  /// The window since the previous call (after process()), one entry per UAV; resets it.
  std::vector<TrackingWindowUav> takeWindow();

  bool hasFirstOdom() const { return have_first_; }
  double firstOdom_s() const { return first_odom_s_; }
  std::uint64_t totalPairs() const { return total_pairs_; }
  std::uint64_t badIds() const { return bad_ids_; }
  int numUavs() const { return static_cast<int>(uav_.size()); }

 private:
  struct Sample {
    double t_s;
    core::Vec3 p_m;
  };
  struct Uav {
    std::deque<Sample> vp;        ///< by stamp, ascending
    std::deque<Sample> pending;   ///< odometry not yet final, in arrival order
    TrackingWindowUav window;
  };
  bool validId(core::UavId id);
  void pairInto(Uav& u, const Sample& o);

  TrackingProbeParams p_;
  std::vector<Uav> uav_;
  bool have_first_ = false;
  double first_odom_s_ = 0.0;
  std::uint64_t total_pairs_ = 0;
  std::uint64_t bad_ids_ = 0;
};

}  // namespace adapters
}  // namespace swarm_teleop
