#include "swarm_teleop/core/haptic_feedback.hpp"

#include <sstream>

namespace swarm_teleop {
namespace core {

FeedbackMode parseFeedbackMode(const std::string& s) {
  if (s == "velocity_and_obstacle") return FeedbackMode::kVelocityAndObstacle;
  if (s == "velocity") return FeedbackMode::kVelocity;
  if (s == "obstacle") return FeedbackMode::kObstacle;
  if (s == "leader") return FeedbackMode::kLeader;
  throw ParamError("feedback.mode = '" + s +
                   "' is not one of velocity_and_obstacle, velocity, obstacle, leader");
}

const char* toString(FeedbackMode m) {
  switch (m) {
    case FeedbackMode::kVelocityAndObstacle: return "velocity_and_obstacle";
    case FeedbackMode::kVelocity: return "velocity";
    case FeedbackMode::kObstacle: return "obstacle";
    case FeedbackMode::kLeader: return "leader";
  }
  return "unknown";
}

Vec3 uavFeedbackSignal(FeedbackMode mode, const Vec3& vel, const Vec3& u_o, double g_o) {
  switch (mode) {
    case FeedbackMode::kVelocity: return vel;
    case FeedbackMode::kObstacle: return g_o * u_o;
    case FeedbackMode::kVelocityAndObstacle:
    case FeedbackMode::kLeader: break;
  }
  return vel + g_o * u_o;  // y_i of eq. (15)
}

void HapticFeedbackParams::validate() const {
  if (num_agents < 1 || num_agents > 100000) {
    std::ostringstream os;
    os << "feedback.num_agents = " << num_agents << " is out of range [1, 100000]";
    throw ParamError(os.str());
  }
  requireAbove("feedback.lambda", lambda, 0.0, 1e4);
  if (static_cast<int>(mode) > 3) {
    throw ParamError("feedback.mode is not a valid FeedbackMode");
  }
  if (!leader_id.inTeam(num_agents)) {
    std::ostringstream os;
    os << "feedback.leader_id = " << leader_id << " is out of range [1, " << num_agents << "]";
    throw ParamError(os.str());
  }
  requireInRange("feedback.obstacle_gain", obstacle_gain, 0.0, 1e3);
  requireInRange("feedback.stale_timeout_s", stale_timeout_s, 0.0, 1e4);
  requireAbove("feedback.max_abs_component_mps", max_abs_component_mps, 0.0, 1e6);
}

namespace {
const HapticFeedbackParams& validated(const HapticFeedbackParams& p) {
  p.validate();
  return p;
}
}  // namespace

HapticFeedbackAggregator::HapticFeedbackAggregator(const HapticFeedbackParams& params)
    : params_(validated(params)), sources_(static_cast<std::size_t>(params.num_agents)) {}

void HapticFeedbackAggregator::setLeader(UavId id) {
  HapticFeedbackParams p = params_;
  p.leader_id = id;
  p.validate();
  params_ = p;
}

void HapticFeedbackAggregator::resetSource(UavId id) {
  if (id.inTeam(params_.num_agents)) sources_[id.index()] = Source{};
}

const HapticFeedbackSample& HapticFeedbackAggregator::latest(UavId id) const {
  static const HapticFeedbackSample kNone{};
  return id.inTeam(params_.num_agents) ? sources_[id.index()].sample : kNone;
}

bool HapticFeedbackAggregator::heard(UavId id) const {
  return id.inTeam(params_.num_agents) && sources_[id.index()].heard;
}

ReceiveResult HapticFeedbackAggregator::receive(double t_s, const HapticFeedbackSample& s) {
  if (!s.id.inTeam(params_.num_agents) || !std::isfinite(t_s)) {
    health_.count(Rejection::kMalformed);
    return ReceiveResult::kRejected;
  }
  if (!allFinite(s.vel_ned_mps) || !allFinite(s.obstacle_ned_mps)) {
    health_.count(Rejection::kNonFinite);
    return ReceiveResult::kRejected;
  }
  const double lim = params_.max_abs_component_mps;
  if (s.vel_ned_mps.cwiseAbs().maxCoeff() > lim || s.obstacle_ned_mps.cwiseAbs().maxCoeff() > lim) {
    health_.count(Rejection::kOutOfRange);
    return ReceiveResult::kRejected;
  }
  Source& src = sources_[s.id.index()];
  if (src.heard) {
    if (s.seq == src.sample.seq) {
      ++duplicates_;
      return ReceiveResult::kDuplicate;
    }
    if (s.seq < src.sample.seq) {
      ++out_of_order_;
      return ReceiveResult::kOutOfOrder;
    }
  }
  src.sample = s;
  src.t_rx_s = t_s;
  src.heard = true;
  src.stale = false;
  new_data_ = true;
  health_.count(Rejection::kNone);
  return ReceiveResult::kAccepted;
}

bool HapticFeedbackAggregator::fresh(Source& s, double t_s) {
  if (!s.heard) return false;
  if (params_.stale_timeout_s > 0.0 && std::isfinite(t_s) &&
      t_s - s.t_rx_s > params_.stale_timeout_s) {
    if (!s.stale) health_.count(Rejection::kStale);
    s.stale = true;
    return false;
  }
  return true;
}

bool HapticFeedbackAggregator::compute(double t_s, const AgentSets& sets, Vec3* y_m) {
  new_data_ = false;
  if (sets.numAgents() != params_.num_agents || y_m == nullptr) {
    health_.count(Rejection::kMalformed);
    return false;
  }
  const double g_o = params_.obstacle_gain;
  Vec3 sum_v = Vec3::Zero();
  Vec3 sum_o = Vec3::Zero();
  int n = 0;
  for (int id : sets.sensing()) {
    Source& s = sources_[UavId(id).index()];
    if (!fresh(s, t_s)) continue;
    sum_v += s.sample.vel_ned_mps;
    sum_o += s.sample.obstacle_ned_mps;
    ++n;
  }
  const double inv_lambda = 1.0 / params_.lambda;
  Vec3 y = Vec3::Zero();
  if (params_.mode == FeedbackMode::kLeader) {
    Source& l = sources_[params_.leader_id.index()];
    if (!fresh(l, t_s)) return false;
    // (1/lambda)(x_dot_l + mean u^o): 1/lambda on x_dot_l too, see the header.
    y = inv_lambda * l.sample.vel_ned_mps;
    if (n > 0) y += (inv_lambda * g_o / n) * sum_o;
  } else {
    if (n == 0) return false;
    const double c = inv_lambda / n;  // 1/(lambda N_s) of eq. (15), N_s -> n_used
    switch (params_.mode) {
      case FeedbackMode::kVelocity: y = c * sum_v; break;
      case FeedbackMode::kObstacle: y = (c * g_o) * sum_o; break;
      default: y = c * (sum_v + g_o * sum_o); break;
    }
  }
  last_used_ = n;
  *y_m = y;
  return true;
}

}  // namespace core
}  // namespace swarm_teleop
