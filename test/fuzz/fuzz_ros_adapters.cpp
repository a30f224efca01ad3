// Fuzz harness: the ROS message adapters (include/swarm_teleop/adapters/ros_conversions.hpp),
// the one place where ROS messages meet the core. Messages are filled field by field from the
// fuzzer's bytes (any double bit pattern: NaN, Inf, huge; any id; arrays up to 64 entries), the
// first byte picking the type: VpState, HapticFeedback, MasterCommand, AttitudeSetpoint,
// Odometry. (roscpp deserializes the wire format before any callback runs; this harness fuzzes
// what the project's code does with whatever roscpp hands it.) Invariant: what is accepted is
// finite, and an accepted y_i carries an id in [1, N].
#include "fuzz_common.hpp"
#include "swarm_teleop/adapters/ros_conversions.hpp"

namespace ad = swarm_teleop::adapters;
namespace core = swarm_teleop::core;
using core::Rejection;
using swarm_teleop::fuzz::Bytes;
using swarm_teleop::fuzz::require;
using swarm_teleop::fuzz::requireFinite;

namespace {

void fill(Bytes& b, geometry_msgs::Vector3* v) { v->x = b.number(), v->y = b.number(), v->z = b.number(); }
void fill(Bytes& b, geometry_msgs::Point* v) { v->x = b.number(), v->y = b.number(), v->z = b.number(); }
void fill(Bytes& b, std_msgs::Header* h) {
  h->seq = b.take<std::uint32_t>();
  h->stamp.sec = b.take<std::uint32_t>();
  h->stamp.nsec = b.take<std::uint32_t>() % 1000000000u;
}

}  // namespace

extern "C" int fuzz_ros_adapters(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  Bytes b(data + 1, size - 1);
  const int num_agents = 1 + static_cast<int>(b.take<std::uint8_t>() % 16);
  switch (data[0] % 5) {
    case 0: {
      swarm_teleop::VpState m;
      fill(b, &m.header);
      m.id = b.take<std::uint32_t>();
      m.seq = b.take<std::uint64_t>();
      fill(b, &m.position), fill(b, &m.velocity), fill(b, &m.acceleration), fill(b, &m.u_t), fill(b, &m.u_c), fill(b, &m.u_o);
      core::PositionReference r;
      if (ad::fromMsg(m, &r) == Rejection::kNone) {
        requireFinite(r.p_ned_m), requireFinite(r.dp_ned_mps), requireFinite(r.ddp_ned_mps2);
      }
      core::Vec3 p;
      if (ad::vpPositionFromMsg(m, &p) == Rejection::kNone) requireFinite(p);
      break;
    }
    case 1: {
      swarm_teleop::HapticFeedback m;
      fill(b, &m.header);
      m.id = b.take<std::uint32_t>();
      m.seq = b.take<std::uint64_t>();
      fill(b, &m.velocity), fill(b, &m.obstacle_action);
      core::HapticFeedbackSample y;
      if (ad::fromMsg(m, num_agents, &y) == Rejection::kNone) {
        requireFinite(y.vel_ned_mps), requireFinite(y.obstacle_ned_mps);
        require(y.id.inTeam(num_agents));
      }
      break;
    }
    case 2: {
      swarm_teleop::MasterCommand m;
      fill(b, &m.header);
      m.seq = b.take<std::uint64_t>();
      fill(b, &m.q);
      const int nc = b.take<std::uint8_t>() % 65, ns = b.take<std::uint8_t>() % 65;
      for (int k = 0; k < nc; ++k) m.control.push_back(b.take<std::int32_t>());
      for (int k = 0; k < ns; ++k) m.sensing.push_back(b.take<std::int32_t>());
      core::Vec3 q;
      if (ad::fromMsg(m, &q) == Rejection::kNone) requireFinite(q);
      break;
    }
    case 3: {
      swarm_teleop::AttitudeSetpoint m;
      fill(b, &m.header);
      m.thrust_N = b.number(), m.roll_rad = b.number(), m.pitch_rad = b.number(), m.yaw_rad = b.number();
      m.motors_enabled = b.take<std::uint8_t>() & 1;
      core::AttitudeSetpoint sp;
      bool motors = false;
      if (ad::fromMsg(m, &sp, &motors) == Rejection::kNone) {
        require(std::isfinite(sp.thrust_N) && std::isfinite(sp.roll_rad) && std::isfinite(sp.pitch_rad) &&
                std::isfinite(sp.yaw_rad));
      }
      break;
    }
    default: {
      nav_msgs::Odometry m;
      fill(b, &m.header);
      fill(b, &m.pose.pose.position);
      m.pose.pose.orientation.x = b.number(), m.pose.pose.orientation.y = b.number();
      m.pose.pose.orientation.z = b.number(), m.pose.pose.orientation.w = b.number();
      fill(b, &m.twist.twist.linear), fill(b, &m.twist.twist.angular);
      core::UavState s;
      if (ad::fromOdometry(m, &s) == Rejection::kNone) {
        requireFinite(s.pos_ned_m), requireFinite(s.vel_ned_mps);
        require(std::isfinite(s.roll_rad) && std::isfinite(s.pitch_rad) && std::isfinite(s.yaw_rad));
      }
      break;
    }
  }
  return 0;
}

#ifdef SWARM_FUZZ_ENTRY
extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) { return fuzz_ros_adapters(data, size); }
#endif
