#include "swarm_teleop/render/flight_frame.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

#include "swarm_teleop/core/rotation.hpp"

namespace swarm_teleop {
namespace render {

std::size_t FlightTrack::indexAt(double t_s) const {
  // upper_bound: the first sample after t; the one before it is the latest at or before t.
  const auto it = std::upper_bound(samples.begin(), samples.end(), t_s,
                                   [](double t, const TrackSample& s) { return t < s.t_s; });
  return it == samples.begin() ? 0 : static_cast<std::size_t>(it - samples.begin()) - 1;
}

SceneSpec makeScene(const core::Formation& formation, const std::vector<core::Obstacle>& obstacles,
                    double collision_distance_m, double separation_distance_m, double energy_max_J) {
  core::requireAbove("render.energy_max_J", energy_max_J, 0.0);
  SceneSpec s;
  s.obstacles = obstacles;
  s.energy_max_J = energy_max_J;
  for (const auto& e : formation.edges) {
    EdgeSpec es;
    es.i = e.i;
    es.j = e.j;
    es.limits = adapters::EdgeLimits{collision_distance_m, e.desired_m, separation_distance_m};
    es.limits.validate();
    s.edges.push_back(es);
  }
  return s;
}

void TrailParams::validate() const {
  core::requireInRange("render.trail.length_s", length_s, 0.0, 1e5);
  core::requireAbove("render.trail.spacing_s", spacing_s, 0.0, 10.0);
}

FlightFrame frameAt(const FlightTrack& track, const SceneSpec& scene, double t_s, const TrailParams& trail) {
  if (track.samples.empty()) throw std::invalid_argument("render::frameAt: empty flight track");
  trail.validate();
  const std::size_t k = track.indexAt(t_s);
  const TrackSample& s = track.samples[k];
  FlightFrame f;
  f.t_s = std::clamp(t_s, track.startTime(), track.endTime());
  f.edges = scene.edges;
  f.obstacles = scene.obstacles;
  f.device = s.device;
  f.energy_max_J = scene.energy_max_J;
  f.uavs.resize(static_cast<std::size_t>(track.num_uavs));
  for (std::size_t i = 0; i < f.uavs.size(); ++i) {
    const UavSample& u = s.uavs[i];
    UavFrame& o = f.uavs[i];
    o.valid = u.has_pos;
    o.pos_ned_m = u.pos_ned_m;
    o.R_ned_frd = core::rotationFromEuler(u.rpy_rad);
    o.has_vp = u.has_vp;
    o.vp_ned_m = u.vp_ned_m;
  }
  // Trails: walk back from k, one point per spacing_s (the log may be much denser), then
  // reverse to oldest-first; the current position always closes the trail.
  if (trail.length_s > 0.0) {
    const double t_from = s.t_s - trail.length_s;
    for (std::size_t i = 0; i < f.uavs.size(); ++i) {
      if (!f.uavs[i].valid) continue;
      std::vector<Vec3>& tr = f.uavs[i].trail_ned_m;
      double next_t = s.t_s;
      for (std::size_t j = k + 1; j-- > 0;) {
        const TrackSample& sj = track.samples[j];
        // 1e-9 s: times like 0.01 k are not exact; a sample on the grid point belongs to it.
        if (sj.t_s < t_from - 1e-9) break;
        if (sj.t_s > next_t + 1e-9 || !sj.uavs[i].has_pos) continue;
        tr.push_back(sj.uavs[i].pos_ned_m);
        next_t = sj.t_s - trail.spacing_s;
      }
      std::reverse(tr.begin(), tr.end());
    }
  }
  return f;
}

namespace {

std::vector<std::string> splitCsv(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream ss(line);
  while (std::getline(ss, cell, ',')) out.push_back(cell);
  if (!line.empty() && line.back() == ',') out.emplace_back();
  for (auto& c : out)
    if (!c.empty() && c.back() == '\r') c.pop_back();
  return out;
}

}  // namespace

FlightTrack loadRunnerLog(const std::string& csv_path, std::size_t* rejected_rows) {
  std::ifstream in(csv_path);
  if (!in) throw std::runtime_error(csv_path + ": cannot open");
  std::string line;
  if (!std::getline(in, line)) throw std::runtime_error(csv_path + ": empty file (no header)");
  const std::vector<std::string> header = splitCsv(line);
  std::map<std::string, std::size_t> col;
  for (std::size_t c = 0; c < header.size(); ++c) col[header[c]] = c;
  auto need = [&](const std::string& name) {
    const auto it = col.find(name);
    if (it == col.end()) throw std::runtime_error(csv_path + ": missing column '" + name + "'");
    return it->second;
  };
  auto need3 = [&](const std::string& stem) {
    return std::array<std::size_t, 3>{need(stem + "_0"), need(stem + "_1"), need(stem + "_2")};
  };
  int n = 0;
  while (col.count("x" + std::to_string(n + 1) + "_0")) ++n;
  if (n == 0) throw std::runtime_error(csv_path + ": no UAV columns (x1_0 ...)");
  const std::size_t c_t = need("t");
  const auto c_q = need3("q"), c_tau = need3("tau"), c_f = need3("f");
  const std::size_t c_E = need("E");
  std::vector<std::array<std::size_t, 3>> c_x, c_p, c_rpy;
  for (int i = 1; i <= n; ++i) {
    c_x.push_back(need3("x" + std::to_string(i)));
    c_p.push_back(need3("p" + std::to_string(i)));
    c_rpy.push_back(need3("rpy" + std::to_string(i)));
  }

  FlightTrack track;
  track.num_uavs = n;
  std::size_t rejected = 0;
  std::size_t line_no = 1;
  TrackSample prev;
  prev.uavs.resize(static_cast<std::size_t>(n));
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty() || line == "\r") continue;
    const std::vector<std::string> cells = splitCsv(line);
    if (cells.size() != header.size())
      throw std::runtime_error(csv_path + ":" + std::to_string(line_no) + ": " + std::to_string(cells.size()) +
                               " cells, the header has " + std::to_string(header.size()));
    auto num = [&](std::size_t c) {
      const char* s = cells[c].c_str();
      char* end = nullptr;
      const double v = std::strtod(s, &end);
      if (end == s || *end != '\0')
        throw std::runtime_error(csv_path + ":" + std::to_string(line_no) + ": column '" + header[c] +
                                 "': not a number: '" + cells[c] + "'");
      return v;
    };
    auto vec = [&](const std::array<std::size_t, 3>& c) { return Vec3(num(c[0]), num(c[1]), num(c[2])); };
    TrackSample s = prev;  // safe hold: a non-finite field keeps the previous value
    s.t_s = num(c_t);
    if (!std::isfinite(s.t_s) || (!track.samples.empty() && s.t_s <= track.samples.back().t_s))
      throw std::runtime_error(csv_path + ":" + std::to_string(line_no) + ": t does not increase");
    bool bad = false;
    DeviceSample d{true, vec(c_q), vec(c_tau), vec(c_f), num(c_E)};
    if (core::allFinite(d.q_m) && core::allFinite(d.tau_N) && core::allFinite(d.f_human_N) && std::isfinite(d.energy_J))
      s.device = d;
    else
      bad = true;
    for (int i = 0; i < n; ++i) {
      UavSample& u = s.uavs[static_cast<std::size_t>(i)];
      const Vec3 x = vec(c_x[static_cast<std::size_t>(i)]), rpy = vec(c_rpy[static_cast<std::size_t>(i)]);
      const Vec3 p = vec(c_p[static_cast<std::size_t>(i)]);
      if (core::allFinite(x) && core::allFinite(rpy)) {
        u.has_pos = true, u.pos_ned_m = x, u.rpy_rad = rpy;
      } else {
        bad = true;
      }
      if (core::allFinite(p)) {
        u.has_vp = true, u.vp_ned_m = p;
      } else {
        bad = true;
      }
    }
    if (bad) ++rejected;
    track.samples.push_back(s);
    prev = s;
  }
  if (track.samples.empty()) throw std::runtime_error(csv_path + ": no data rows");
  if (rejected_rows) *rejected_rows = rejected;
  return track;
}

}  // namespace render
}  // namespace swarm_teleop
