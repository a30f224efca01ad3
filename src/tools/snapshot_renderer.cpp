// snapshot_renderer: PNG snapshots of a flight, rendered off-screen with OSMesa (no X server,
// no GPU; docs/pictures.md). The library is include/swarm_teleop/render/.
//
//   snapshot_renderer (--runner DIR | --bag FILE) [--scenario YAML] --out DIR
//                     [--times t1,t2,...] [--every S] [--width W --height H]
//                     [--camera ex,ey,ez,cx,cy,cz] [--fov DEG] [--trail S] [--supersample N]
//
// --runner DIR  a scenario_runner run: DIR/log.csv, and the scenario from DIR/summary.json's
//               "params" (the resolved scenario) unless --scenario is given.
// --bag FILE    a bag recorded by scripts/flight.sh --record; needs --scenario (obstacles, G,
//               N). ENU topics -> NED in adapters/ros_conversions.hpp.
// --times       flight times [s] (within the flight); --every S a frame every S seconds from
//               the start (both may be given: the union). Neither: 5 frames, start to end.
// --camera      eye and target, world NED [m] (default: render::defaultCamera frames the
//               trajectories and the obstacles near them); --fov vertical field of view [deg].
// Output: DIR/frame_<t>.png (t as %07.2f seconds), each path printed on stdout; progress on
// stderr. Exit: 0 done, 2 bad command line / missing input / bad scenario (the message says
// which), 1 rendering or I/O failure.
#include <yaml-cpp/yaml.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "swarm_teleop/render/bag_track.hpp"
#include "swarm_teleop/render/camera.hpp"
#include "swarm_teleop/render/snapshot_renderer.hpp"
#include "swarm_teleop/sim/scenario.hpp"

namespace fs = std::filesystem;
namespace st = swarm_teleop;
using st::core::Vec3;

namespace {

constexpr const char* kUsage =
    "usage: snapshot_renderer (--runner DIR | --bag FILE) [--scenario YAML] --out DIR\n"
    "                         [--times t1,t2,...] [--every S] [--width W --height H]\n"
    "                         [--camera ex,ey,ez,cx,cy,cz] [--fov DEG] [--trail S] [--supersample N]\n"
    "  --runner DIR   scenario_runner output (log.csv; scenario from summary.json unless --scenario)\n"
    "  --bag FILE     recorded ROS bag (/uav<i>/odom, /uav<i>/vp, /master/state); needs --scenario\n"
    "  --times        flight times [s]; --every S: one frame every S seconds (default: 5 frames)\n"
    "  --camera       eye and target in world NED [m]; --fov vertical field of view [deg] (45)\n"
    "  --width/--height image size [px] (1280 x 720); --trail S trail length [s] (10)\n"
    "  --supersample N  antialiasing factor 1..4 (2)\n";

struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

double parseNumber(const std::string& opt, const std::string& s) {
  const char* b = s.c_str();
  char* end = nullptr;
  const double v = std::strtod(b, &end);
  if (s.empty() || end == b || *end != '\0' || !std::isfinite(v))
    throw UsageError(opt + ": '" + s + "' is not a finite number");
  return v;
}
int parseInt(const std::string& opt, const std::string& s, int lo, int hi) {
  const double v = parseNumber(opt, s);
  if (v != std::floor(v) || v < lo || v > hi)
    throw UsageError(opt + ": '" + s + "' must be an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return static_cast<int>(v);
}
std::vector<double> parseList(const std::string& opt, const std::string& s) {
  std::vector<double> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) out.push_back(parseNumber(opt, item));
  if (out.empty() || (!s.empty() && s.back() == ',')) throw UsageError(opt + ": empty list item in '" + s + "'");
  return out;
}

// summary.json's "params" is the resolved scenario as JSON; JSON is YAML, but the schema takes an
// unset optional key as absent, not null: drop the nulls.
YAML::Node withoutNulls(const YAML::Node& n) {
  if (n.IsMap()) {
    YAML::Node out(YAML::NodeType::Map);
    for (const auto& kv : n)
      if (!kv.second.IsNull()) out[kv.first.as<std::string>()] = withoutNulls(kv.second);
    return out;
  }
  if (n.IsSequence()) {
    YAML::Node out(YAML::NodeType::Sequence);
    for (const auto& v : n) out.push_back(withoutNulls(v));
    return out;
  }
  return YAML::Clone(n);
}

st::sim::Scenario scenarioFromSummary(const fs::path& summary) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(summary.string());
  } catch (const std::exception& e) {
    throw UsageError(summary.string() + ": cannot parse: " + e.what());
  }
  if (!root.IsMap() || !root["params"] || !root["params"].IsMap())
    throw UsageError(summary.string() + ": no \"params\" object (give the scenario with --scenario)");
  // loadScenario reads a file: write the params next to nothing else, in the temp directory.
  const fs::path tmp = fs::temp_directory_path() / ("snapshot_params_" + std::to_string(::getpid()) + ".yaml");
  {
    std::ofstream o(tmp);
    YAML::Emitter em;
    em << withoutNulls(root["params"]);
    o << em.c_str() << "\n";
    if (!o) throw std::runtime_error(tmp.string() + ": cannot write");
  }
  try {
    st::sim::Scenario sc = st::sim::loadScenario(tmp.string());
    fs::remove(tmp);
    return sc;
  } catch (const st::sim::ScenarioError& e) {
    fs::remove(tmp);
    throw UsageError(summary.string() + " (params): " + e.what());
  }
}

std::string frameName(double t) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "frame_%07.2f.png", t);
  return buf;
}

/// The command line (kUsage).
struct Options {
  std::string runner, bag, scenario_file, out;
  std::vector<double> times;
  double every = 0.0, fov = 45.0, trail_s = 10.0;
  int width = 1280, height = 720, supersample = 2;
  bool have_camera = false;
  std::vector<double> camera;
  bool help = false;
};

Options parseOptions(int argc, char** argv) {
  Options o;
  for (int k = 1; k < argc; ++k) {
    const std::string a = argv[k];
    if (a == "-h" || a == "--help") {
      o.help = true;
      return o;
    }
    auto value = [&]() -> std::string {
      if (k + 1 >= argc) throw UsageError(a + " needs a value");
      return argv[++k];
    };
    if (a == "--runner") o.runner = value();
    else if (a == "--bag") o.bag = value();
    else if (a == "--scenario") o.scenario_file = value();
    else if (a == "--out") o.out = value();
    else if (a == "--times") {
      for (double t : parseList(a, value())) o.times.push_back(t);
    } else if (a == "--every") {
      o.every = parseNumber(a, value());
      if (!(o.every > 0.0)) throw UsageError("--every: must be > 0 seconds");
    } else if (a == "--width") o.width = parseInt(a, value(), 16, 8192);
    else if (a == "--height") o.height = parseInt(a, value(), 16, 8192);
    else if (a == "--supersample") o.supersample = parseInt(a, value(), 1, 4);
    else if (a == "--fov") {
      o.fov = parseNumber(a, value());
      if (o.fov < 1.0 || o.fov > 170.0) throw UsageError("--fov: must be in [1, 170] degrees");
    } else if (a == "--trail") {
      o.trail_s = parseNumber(a, value());
      if (o.trail_s < 0.0 || o.trail_s > 1e5) throw UsageError("--trail: must be in [0, 1e5] seconds");
    } else if (a == "--camera") {
      o.camera = parseList(a, value());
      if (o.camera.size() != 6) throw UsageError("--camera: expected 6 numbers ex,ey,ez,cx,cy,cz (NED, m)");
      o.have_camera = true;
    } else {
      throw UsageError("unknown option '" + a + "'");
    }
  }
  if (o.runner.empty() == o.bag.empty()) throw UsageError("give exactly one of --runner DIR and --bag FILE");
  if (o.out.empty()) throw UsageError("--out DIR is required");
  if (!o.bag.empty() && o.scenario_file.empty())
    throw UsageError("--bag needs --scenario YAML (the obstacles and the graph are not in the bag)");
  if (!o.scenario_file.empty() && !fs::is_regular_file(o.scenario_file))
    throw UsageError("--scenario: no such file: " + o.scenario_file);
  if (!o.runner.empty()) {
    if (!fs::is_directory(o.runner)) throw UsageError("--runner: no such directory: " + o.runner);
    if (!fs::is_regular_file(fs::path(o.runner) / "log.csv")) throw UsageError("--runner: no log.csv in " + o.runner);
    if (o.scenario_file.empty() && !fs::is_regular_file(fs::path(o.runner) / "summary.json"))
      throw UsageError("--runner: no summary.json in " + o.runner + " (give --scenario)");
  }
  if (!o.bag.empty() && !fs::is_regular_file(o.bag)) throw UsageError("--bag: no such file: " + o.bag);
  return o;
}

/// The flight to draw: the runner's log.csv or the bag's odometry, VPs and master state.
st::render::FlightTrack loadTrack(const Options& o, int num_uavs) {
  try {
    if (!o.runner.empty()) {
      const fs::path log = fs::path(o.runner) / "log.csv";
      std::size_t rejected = 0;
      st::render::FlightTrack track = st::render::loadRunnerLog(log.string(), &rejected);
      std::fprintf(stderr, "snapshot_renderer: %s: %zu rows, %.2f..%.2f s, %d UAVs (%zu rows with rejected values)\n",
                   log.c_str(), track.samples.size(), track.startTime(), track.endTime(), track.num_uavs, rejected);
      return track;
    }
    st::render::BagReadStats bs;
    st::render::FlightTrack track = st::render::loadBagTrack(o.bag, num_uavs, 50.0, &bs);
    std::fprintf(stderr, "snapshot_renderer: %s: %zu odom, %zu vp, %zu master state messages (%zu rejected), "
                 "%.2f s\n", o.bag.c_str(), bs.odom, bs.vp, bs.master, bs.rejected, track.endTime());
    return track;
  } catch (const std::runtime_error& e) {
    throw UsageError(e.what());
  }
}

/// The frames' times [s]: --times (inside the flight), every --every, or five spread over the
/// flight; sorted, one per frame file name.
std::vector<double> frameTimes(const Options& o, double t0, double t1) {
  std::vector<double> times = o.times;
  for (double t : times)
    if (t < t0 - 1e-9 || t > t1 + 1e-9) {
      char buf[160];
      std::snprintf(buf, sizeof(buf), "--times: %g s is outside the flight [%.2f, %.2f] s", t, t0, t1);
      throw UsageError(buf);
    }
  if (o.every > 0.0)
    for (double t = t0; t <= t1 + 1e-9; t += o.every) times.push_back(t);
  if (times.empty())
    for (int k = 0; k < 5; ++k) times.push_back(t0 + (t1 - t0) * k / 4.0);
  std::sort(times.begin(), times.end());
  std::vector<double> unique_times;
  std::set<std::string> names;
  for (double t : times)
    if (names.insert(frameName(t)).second) unique_times.push_back(t);
  return unique_times;
}

/// The default camera on the flight, or --camera's eye and target (NED, m).
st::render::Camera makeCamera(const Options& o, const st::render::FlightTrack& track,
                              const st::render::SceneSpec& scene) {
  st::render::Camera cam = st::render::defaultCamera(track, scene, o.width, o.height, o.fov);
  if (o.have_camera) {
    cam.eye_ned_m = Vec3(o.camera[0], o.camera[1], o.camera[2]);
    cam.target_ned_m = Vec3(o.camera[3], o.camera[4], o.camera[5]);
    const double d = (cam.eye_ned_m - cam.target_ned_m).norm();
    cam.near_m = std::clamp(0.02 * d, 0.05, 10.0);
    cam.far_m = d + 500.0;
  }
  try {
    cam.validate();
  } catch (const st::core::ParamError& e) {
    throw UsageError(std::string("--camera: ") + e.what());
  }
  std::fprintf(stderr, "snapshot_renderer: camera eye NED (%.2f, %.2f, %.2f) m -> target (%.2f, %.2f, %.2f) m, fov %.1f deg, %dx%d\n",
               cam.eye_ned_m.x(), cam.eye_ned_m.y(), cam.eye_ned_m.z(), cam.target_ned_m.x(), cam.target_ned_m.y(),
               cam.target_ned_m.z(), cam.fov_y_deg, cam.width, cam.height);
  return cam;
}

int run(int argc, char** argv) {
  const Options o = parseOptions(argc, argv);
  if (o.help) {
    std::fputs(kUsage, stdout);
    return 0;
  }
  // ---- scenario, track, scene
  st::sim::Scenario sc;
  try {
    sc = o.scenario_file.empty() ? scenarioFromSummary(fs::path(o.runner) / "summary.json")
                                 : st::sim::loadScenario(o.scenario_file);
  } catch (const st::sim::ScenarioError& e) {
    throw UsageError(e.what());
  }
  const int N = sc.formation.num_agents;
  const st::render::FlightTrack track = loadTrack(o, N);
  if (track.num_uavs != N)
    throw UsageError("the flight has " + std::to_string(track.num_uavs) + " UAVs, the scenario " + sc.name + " " +
                     std::to_string(N));
  const st::render::SceneSpec scene =
      st::render::makeScene(sc.formation, sc.obstacles, sc.vp.inter_vp.collision_distance_m,
                            sc.vp.inter_vp.separation_distance_m, sc.pspm.E_max_J);
  const std::vector<double> unique_times = frameTimes(o, track.startTime(), track.endTime());
  const st::render::Camera cam = makeCamera(o, track, scene);
  st::render::RenderStyle style;
  style.supersample = o.supersample;
  st::render::SnapshotRenderer renderer(style);
  st::render::TrailParams trail;
  trail.length_s = o.trail_s;

  std::error_code ec;
  fs::create_directories(o.out, ec);
  if (ec) {
    std::fprintf(stderr, "snapshot_renderer: cannot create %s: %s\n", o.out.c_str(), ec.message().c_str());
    return 1;
  }
  const std::size_t n = unique_times.size();
  for (std::size_t k = 0; k < n; ++k) {
    const double t = unique_times[k];
    const st::render::FlightFrame f = st::render::frameAt(track, scene, t, trail);
    const st::render::Image img = renderer.render(f, cam);
    const std::string path = (fs::path(o.out) / frameName(t)).string();
    st::render::writePng(path, img);
    std::printf("%s\n", path.c_str());
    std::fflush(stdout);
    if (n > 1) std::fprintf(stderr, "snapshot_renderer: [%zu/%zu] t = %.2f s\n", k + 1, n, t);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const UsageError& e) {
    std::fprintf(stderr, "snapshot_renderer: %s\n%s", e.what(), kUsage);
    return 2;
  } catch (const st::core::ParamError& e) {
    std::fprintf(stderr, "snapshot_renderer: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "snapshot_renderer: %s\n", e.what());
    return 1;
  }
}
