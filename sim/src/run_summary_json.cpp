// summary.json of a run (scenario_run.hpp's summaryJson; the fields: docs/scenarios.md).
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "swarm_teleop/core/uav_id.hpp"
#include "swarm_teleop/sim/scenario_run.hpp"

namespace swarm_teleop {
namespace sim {

namespace {

using core::Vec3;

void jnum(std::string* s, const char* key, double v, bool comma = true) {
  *s += "  \"";
  *s += key;
  *s += "\": ";
  if (std::isfinite(v)) {
    char buf[32];
    const auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, 10);
    s->append(buf, r.ptr);
  } else {
    *s += "null";
  }
  if (comma) *s += ",";
  *s += "\n";
}
void jint(std::string* s, const char* key, long long v) {
  *s += "  \"";
  *s += key;
  *s += "\": " + std::to_string(v) + ",\n";
}
std::string jvec(const Vec3& v) {
  std::string s = "[";
  for (int i = 0; i < 3; ++i) {
    char buf[32];
    const auto r = std::to_chars(buf, buf + sizeof buf, v(i), std::chars_format::general, 10);
    s.append(buf, r.ptr);
    if (i < 2) s += ", ";
  }
  return s + "]";
}
std::string jcounts(const NetworkLinkCounts& c) {
  return "{\"sent\": " + std::to_string(c.sent) + ", \"lost\": " + std::to_string(c.lost) +
         ", \"reordered\": " + std::to_string(c.reordered) + ", \"duplicated\": " +
         std::to_string(c.duplicated) + ", \"delivered\": " + std::to_string(c.delivered) +
         ", \"outage_lost\": " + std::to_string(c.outage_lost) + "}";
}

/// The Safe Module's takeovers (reaction from the UAV's first fault, simulated s), the final
/// modes and the rules' largest margins over the UAVs.
void jOutcomes(std::string* s, const std::vector<UavOutcome>& uavs) {
  std::string tk, modes;
  for (const UavOutcome& o : uavs) {
    const std::string id = core::to_string(o.uav);
    modes += std::string(modes.empty() ? "" : ", ") + "\"" + id + "\": \"" + o.final_mode + "\"";
    if (!o.taken_over) continue;
    tk += std::string(tk.empty() ? "" : ", ") + "{\"uav\": " + id + ", \"reason\": \"" + o.takeover_reason +
          "\", \"at_s\": " + std::to_string(o.takeover_s) + ", \"reaction_s\": " +
          (std::isfinite(o.reaction_s) ? std::to_string(o.reaction_s) : std::string("null")) +
          ", \"blind_reason\": \"" + o.blind_reason + "\"}";
  }
  *s += "  \"takeovers\": [" + tk + "],\n";
  *s += "  \"final_modes\": {" + modes + "},\n";
  double max_r = 0.0;
  for (const UavOutcome& o : uavs) max_r = std::max(max_r, o.max_rotor_residual_Nm);
  jnum(s, "max_rotor_fault_residual_Nm", max_r);
  double max_innov = 0.0, max_att = 0.0;  // the margins of the mocap jump and attitude rules
  for (const UavOutcome& o : uavs) {
    max_innov = std::max(max_innov, o.max_mocap_innovation_m);
    max_att = std::max(max_att, o.max_attitude_error_rad);
  }
  jnum(s, "max_mocap_innovation_m", max_innov);
  jnum(s, "max_attitude_error_deg", max_att * 180.0 / 3.14159265358979323846);
}

}  // namespace

std::string summaryJson(const Scenario& sc, const RunSummary& S) {
  std::string s = "{\n";
  s += "  \"scenario\": \"" + sc.name + "\",\n";
  jint(&s, "num_uavs", S.num_uavs);
  jnum(&s, "sim_time_s", S.sim_time_s);
  jnum(&s, "wall_time_s", S.wall_time_s);
  jnum(&s, "uav_seconds_per_wall_second", S.uav_seconds_per_wall_second);
  jint(&s, "collisions", static_cast<long long>(S.collisions));
  jint(&s, "uav_uav_contacts", static_cast<long long>(S.uav_uav_contacts));
  jint(&s, "uav_obstacle_contacts", static_cast<long long>(S.uav_obstacle_contacts));
  s += "  \"contacts_by_kind\": {\"uav_uav_in_g\": " + std::to_string(S.contacts_uav_uav_in_g) +
       ", \"uav_uav_not_in_g\": " + std::to_string(S.contacts_uav_uav_not_in_g) + ", \"floor\": " +
       std::to_string(S.contacts_floor) + ", \"obstacle\": " + std::to_string(S.contacts_obstacle) + "},\n";
  {
    std::string ev;
    for (const RunSummary::Contact& c : S.contact_events) {
      ev += std::string(ev.empty() ? "" : ", ") + "{\"t_s\": " + std::to_string(c.t_s) + ", \"uav\": " +
            core::to_string(c.uav) + ", \"" + (c.with_uav ? "other_uav" : "obstacle") + "\": " + std::to_string(c.other) +
            ", \"kind\": \"" + c.what + "\"}";
    }
    s += "  \"contact_events\": [" + ev + "],\n";
  }
  jnum(&s, "min_interdistance_m", S.min_interdistance_m);
  jint(&s, "non_g_pairs", static_cast<long long>(S.non_g_pairs));
  jnum(&s, "min_non_g_interdistance_m", S.min_non_g_interdistance_m);
  {
    std::string ap;
    for (const FlightFigures::PairApproach& a : S.non_g_approaches) {
      char buf[32];
      const auto r = std::to_chars(buf, buf + sizeof buf, a.m, std::chars_format::general, 6);
      ap += std::string(ap.empty() ? "" : ", ") + "{\"uavs\": [" + core::to_string(core::UavId::ofIndex(a.i)) + ", " + core::to_string(core::UavId::ofIndex(a.j)) +
            "], \"m\": " + std::string(buf, r.ptr) + ", \"t_s\": " + std::to_string(a.t_s) + "}";
    }
    s += "  \"non_g_approaches\": [" + ap + "],\n";
  }
  s += "  \"proximity\": {\"active_vp_steps\": " + std::to_string(S.proximity_active_vp_steps) +
       ", \"max_pairs\": " + std::to_string(S.proximity_max_pairs) + "},\n";
  jnum(&s, "max_edge_distance_m", S.max_edge_distance_m);
  jint(&s, "separations", static_cast<long long>(S.separations));
  jnum(&s, "min_obstacle_clearance_m", S.min_obstacle_clearance_m);
  jnum(&s, "max_tracking_error_m", S.max_tracking_error_m);
  jnum(&s, "min_energy_reservoir_J", S.min_energy_reservoir_J);
  jnum(&s, "master_energy_in_J", S.master_energy_in_J);
  s += "  \"master_passivity\": {\"bound_J\": " + std::to_string(S.master_bound_J) + ", \"min_energy_in_J\": " +
       std::to_string(S.min_master_energy_in_J) + ", \"margin_J\": " +
       std::to_string(S.min_master_energy_in_J - S.master_bound_J) + ", \"violations\": " +
       std::to_string(S.master_bound_violations) + "},\n";
  jnum(&s, "cf_rms_error_deg", S.cf_rms_error_deg);
  jnum(&s, "cf_max_error_deg", S.cf_max_error_deg);
  jnum(&s, "final_max_edge_error_m", S.final_max_edge_error_m);
  if (S.uavs_past_line >= 0) {
    jint(&s, "uavs_past_line", S.uavs_past_line);
    s += "  \"all_past_line_s\": " + (S.all_past_line_s >= 0.0 ? std::to_string(S.all_past_line_s) : std::string("null")) + ",\n";
  }
  jnum(&s, "min_uav_altitude_m", S.min_uav_altitude_m);
  if (S.steady.valid) {
    const SteadyState& t = S.steady;
    s += "  \"steady_state\": {\"from_s\": " + std::to_string(t.from_s) + ", \"q_m\": " + jvec(t.q_m) +
         ", \"f_N\": " + jvec(t.f_N) + ", \"sum_xdot_mps\": " + jvec(t.sum_xdot_mps) +
         ", \"sum_uo_mps\": " + jvec(t.sum_uo_mps) + ", \"max_speed_mps\": " +
         std::to_string(t.max_speed_mps) + ", \"max_qdot_mps\": " + std::to_string(t.max_qdot_mps) +
         ", \"min_E_J\": " + std::to_string(t.min_E_J) + "},\n";
  }
  jint(&s, "pspm_passthrough", static_cast<long long>(S.pspm_passthrough));
  jint(&s, "pspm_modulated", static_cast<long long>(S.pspm_modulated));
  jint(&s, "device_saturations", static_cast<long long>(S.device_saturations));
  s += "  \"network\": {\"downlink\": " + jcounts(S.downlink) + ", \"uplink\": " + jcounts(S.uplink) + "},\n";
  jint(&s, "rejected_inputs", static_cast<long long>(S.rejected_inputs));
  jOutcomes(&s, S.uavs);
  s += "  \"ticks\": {\"master\": " + std::to_string(S.ticks_master) + ", \"vp\": " + std::to_string(S.ticks_vp) +
       ", \"position\": " + std::to_string(S.ticks_position) + ", \"safe_module\": " + std::to_string(S.ticks_safe) +
       ", \"attitude\": " + std::to_string(S.ticks_attitude) +
       ", \"physics\": " + std::to_string(S.ticks_physics) +
       ", \"physics_shortcut\": " + std::to_string(S.ticks_physics_shortcut) + ", \"log_rows\": " + std::to_string(S.log_rows) + "},\n";
  s += "  \"wall_time_by_layer_s\": {\"master\": " + std::to_string(S.wall_master_s) + ", \"vp\": " +
       std::to_string(S.wall_vp_s) + ", \"position\": " + std::to_string(S.wall_position_s) +
       ", \"safe_module\": " + std::to_string(S.wall_safe_s) + ", \"attitude\": " + std::to_string(S.wall_attitude_s) + ", \"physics\": " +
       std::to_string(S.wall_physics_s) + ", \"log\": " + std::to_string(S.wall_log_s) +
       ", \"figures\": " + std::to_string(S.wall_figures_s) + "},\n";
  s += "  \"params\": " + resolvedParamsJson(sc) + "\n}\n";
  return s;
}

}  // namespace sim
}  // namespace swarm_teleop
