// The ROS half of the snapshot tool: bag -> FlightTrack (see render/bag_track.hpp).
#include "swarm_teleop/render/bag_track.hpp"

#include <rosbag/bag.h>
#include <rosbag/view.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "swarm_teleop/MasterState.h"
#include "swarm_teleop/VpState.h"
#include "swarm_teleop/adapters/ros_conversions.hpp"
#include "swarm_teleop/core/rigid_body_model.hpp"
#include "swarm_teleop/core/uav_id.hpp"

namespace swarm_teleop {
namespace render {

namespace {

struct Event {
  double t;          // [s] since epoch (made relative later)
  int uav;           // 0-based, -1 = master
  int kind;          // 0 odom, 1 vp, 2 master
  UavSample u;       // odom: pos + rpy; vp: vp
  DeviceSample d;
};

double stampOf(const std_msgs::Header& h, const ros::Time& bag_time) {
  return h.stamp.isZero() ? bag_time.toSec() : h.stamp.toSec();
}

/// Every usable message of the bag's /master/state, /uav<i>/odom and /uav<i>/vp as an event
/// (NED), counted in *st (the unusable ones as rejected).
std::vector<Event> readEvents(rosbag::Bag& bag, const std::vector<std::string>& topics, BagReadStats* stats) {
  BagReadStats& st = *stats;
  std::vector<Event> ev;
  rosbag::View view(bag, rosbag::TopicQuery(topics));
  for (const rosbag::MessageInstance& m : view) {
    const std::string& topic = m.getTopic();
    Event e{};
    if (topic == "/master/state") {
      const auto s = m.instantiate<swarm_teleop::MasterState>();
      if (!s) continue;
      e.t = stampOf(s->header, m.getTime());
      e.uav = -1, e.kind = 2;
      e.d.valid = true;
      e.d.q_m = adapters::fromEnu(s->q);
      e.d.tau_N = adapters::fromEnu(s->tau);
      e.d.f_human_N = adapters::fromEnu(s->f_human);
      e.d.energy_J = s->energy_J;
      if (!core::allFinite(e.d.q_m) || !core::allFinite(e.d.tau_N) || !core::allFinite(e.d.f_human_N) ||
          !std::isfinite(e.d.energy_J)) {
        ++st.rejected;
        continue;
      }
      ++st.master;
    } else {
      // "/uav<i>/odom" or "/uav<i>/vp"
      const std::size_t slash = topic.find('/', 1);
      const core::UavId id(std::stoi(topic.substr(4, slash - 4)));
      e.uav = id.indexInt();
      if (topic.compare(slash, std::string::npos, "/odom") == 0) {
        const auto o = m.instantiate<nav_msgs::Odometry>();
        if (!o) continue;
        core::UavState s;
        if (adapters::fromOdometry(*o, &s) != core::Rejection::kNone) {
          ++st.rejected;
          continue;
        }
        e.t = stampOf(o->header, m.getTime());
        e.kind = 0;
        e.u.has_pos = true;
        e.u.pos_ned_m = s.pos_ned_m;
        e.u.rpy_rad = Vec3(s.roll_rad, s.pitch_rad, s.yaw_rad);
        ++st.odom;
      } else {
        const auto v = m.instantiate<swarm_teleop::VpState>();
        if (!v) continue;
        Vec3 p;
        if (static_cast<int>(v->id) != id.value() || adapters::vpPositionFromMsg(*v, &p) != core::Rejection::kNone) {
          ++st.rejected;
          continue;
        }
        e.t = stampOf(v->header, m.getTime());
        e.kind = 1;
        e.u.has_vp = true;
        e.u.vp_ned_m = p;
        ++st.vp;
      }
    }
    ev.push_back(e);
  }
  return ev;
}

/// The events sampled at sample_hz from the first odometry to the last: each sample holds the
/// newest of each stream up to its time.
FlightTrack sampleTrack(const std::vector<Event>& ev, int num_uavs, double sample_hz) {
  double t0 = 0.0, t1 = 0.0;
  bool first = true;
  for (const Event& e : ev)
    if (e.kind == 0) {
      if (first) t0 = e.t, first = false;
      t1 = e.t;
    }

  FlightTrack track;
  track.num_uavs = num_uavs;
  TrackSample cur;
  cur.uavs.resize(static_cast<std::size_t>(num_uavs));
  std::size_t k = 0;
  const double dt = 1.0 / sample_hz;
  const long n = static_cast<long>(std::floor((t1 - t0) / dt + 1e-9)) + 1;
  for (long s = 0; s < n; ++s) {
    const double t = t0 + static_cast<double>(s) * dt;
    for (; k < ev.size() && ev[k].t <= t + 1e-9; ++k) {
      const Event& e = ev[k];
      if (e.kind == 2) {
        cur.device = e.d;
      } else {
        UavSample& u = cur.uavs[static_cast<std::size_t>(e.uav)];
        if (e.kind == 0) {
          u.has_pos = true, u.pos_ned_m = e.u.pos_ned_m, u.rpy_rad = e.u.rpy_rad;
        } else {
          u.has_vp = true, u.vp_ned_m = e.u.vp_ned_m;
        }
      }
    }
    cur.t_s = static_cast<double>(s) * dt;
    track.samples.push_back(cur);
  }
  return track;
}

}  // namespace


FlightTrack loadBagTrack(const std::string& bag_path, int num_uavs, double sample_hz, BagReadStats* stats) {
  core::requireInRange("bag.num_uavs", num_uavs, 1, 4096);
  core::requireInRange("bag.sample_hz", sample_hz, 1.0, 1000.0);
  rosbag::Bag bag;
  try {
    bag.open(bag_path, rosbag::bagmode::Read);
  } catch (const std::exception& e) {
    throw std::runtime_error(bag_path + ": cannot open as a ROS bag: " + e.what());
  }
  std::vector<std::string> topics = {"/master/state"};
  for (int i = 1; i <= num_uavs; ++i) {
    topics.push_back("/uav" + std::to_string(i) + "/odom");
    topics.push_back("/uav" + std::to_string(i) + "/vp");
  }
  BagReadStats st;
  std::vector<Event> ev = readEvents(bag, topics, &st);
  bag.close();
  if (st.odom == 0) throw std::runtime_error(bag_path + ": no /uav<i>/odom message (i = 1.." + std::to_string(num_uavs) + ")");
  std::stable_sort(ev.begin(), ev.end(), [](const Event& a, const Event& b) { return a.t < b.t; });
  if (stats) *stats = st;
  return sampleTrack(ev, num_uavs, sample_hz);
}

}  // namespace render
}  // namespace swarm_teleop
