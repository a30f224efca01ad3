// log.csv's header and rows (run_log_writer.hpp).
#include "swarm_teleop/sim/run_log_writer.hpp"

#include <charconv>

#include "swarm_teleop/core/rotation.hpp"
#include "swarm_teleop/sim/plant.hpp"
#include "swarm_teleop/stack/master_side.hpp"
#include "swarm_teleop/stack/team.hpp"

namespace swarm_teleop {
namespace sim {

std::string logHeader(int n) {
  std::string h = "t";
  auto cols = [&](const std::string& base, int k) {
    for (int c = 0; c < k; ++c) h += "," + base + "_" + std::to_string(c);
  };
  for (const char* b : {"q", "dq", "tau", "f", "y", "ybar"}) cols(b, 3);
  h += ",E";
  for (int i = 1; i <= n; ++i) {
    const std::string id = std::to_string(i);
    for (const char* b : {"x", "v", "p", "dp", "ut", "uc", "uo", "rpy"}) cols(b + id, 3);
    cols("rpyhat" + id, 2);
  }
  for (int i = 1; i <= n; ++i) cols("up" + std::to_string(i), 3);  // the extension: u^p of (10')
  return h;
}

void appendLogTime(std::string* line, double t_s) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, t_s, std::chars_format::fixed, 6);
  line->append(buf, r.ptr);
}

void appendLogValue(std::string* line, double v) {
  char buf[32];
  if (v == 0.0) v = 0.0;  // no "-0"
  const auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, 9);
  line->push_back(',');
  line->append(buf, r.ptr);
}

void appendLogVec3(std::string* line, const core::Vec3& v) {
  appendLogValue(line, v.x());
  appendLogValue(line, v.y());
  appendLogValue(line, v.z());
}

RunLogWriter::RunLogWriter(std::FILE* out, double rate_hz, int num_uavs) : out_(out), rate_hz_(rate_hz), n_(num_uavs) {
  if (!enabled()) return;
  line_.reserve(64 + static_cast<std::size_t>(n_) * 32 * 14);
  const std::string h = logHeader(n_) + "\n";
  std::fwrite(h.data(), 1, h.size(), out_);
}

void RunLogWriter::write(double t, const Plant& plant, const stack::Team& team, const stack::MasterSide& master) {
  const core::Pspm& pspm = master.pspm();
  ++next_k_;
  line_.clear();
  appendLogTime(&line_, t);
  appendLogVec3(&line_, plant.device().q_m());
  appendLogVec3(&line_, plant.device().qdot_mps());
  appendLogVec3(&line_, master.force_N());
  appendLogVec3(&line_, plant.handForce_N());
  appendLogVec3(&line_, master.lastY_m());
  appendLogVec3(&line_, pspm.ybar_m());
  appendLogValue(&line_, pspm.E_J());
  for (int i = 0; i < n_; ++i) {
    const core::RigidBodyState x = plant.truth(i);
    const stack::UavStack& k = team.uav(i);
    const core::VpState& v = k.vp.vp().state();
    appendLogVec3(&line_, x.pos_ned_m);
    appendLogVec3(&line_, x.vel_ned_mps);
    appendLogVec3(&line_, v.p_ned_m);
    appendLogVec3(&line_, v.dp_ned_mps);
    appendLogVec3(&line_, v.ut_ned_mps);
    appendLogVec3(&line_, v.uc_ned_mps);
    appendLogVec3(&line_, v.uo_ned_mps);
    appendLogVec3(&line_, core::eulerFromRotation(x.R_body_to_ned));
    appendLogValue(&line_, k.attitude.output().estimate.roll_rad);
    appendLogValue(&line_, k.attitude.output().estimate.pitch_rad);
  }
  for (int i = 0; i < n_; ++i) appendLogVec3(&line_, team.uav(i).vp.vp().state().up_ned_mps);  // the extension
  line_.push_back('\n');
  std::fwrite(line_.data(), 1, line_.size(), out_);
}

}  // namespace sim
}  // namespace swarm_teleop
