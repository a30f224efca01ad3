// swarm_teleop._sim: the simulator as a Python extension (pybind11), over the same units the
// scenario runner flies (sim/scenario_run.hpp). The Python package swarm_teleop (python/) wraps
// it; docs/python.md is the user's reference.
//
//   load_scenario(file, overrides, plant_files) -> Scenario   (ValueError naming the key)
//   Run(scenario, log_path=None, log_rate_hz=100.0)            (ValueError on a bad rate, OSError on the log)
//     .step(n_physics_steps) -> steps taken   .run_to_end()    (both release the GIL)
//     .set_hand_target(x, y, z) -> bool       .clear_hand_target()
//     .step_state(n_physics_steps, hand_target_m=None) -> State   (the hand's target, then step)
//     .state() -> State: NumPy arrays on access (NED world, device frame, SI; units in the names)
//     .finish() -> summary.json's text         (closes the log)
//
// The GIL is released inside a Run (a mutex keeps one caller at a time in it); distinct Runs
// share nothing, so several step in parallel threads.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <algorithm>
#include <functional>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

#include "swarm_teleop/sim/scenario.hpp"
#include "swarm_teleop/sim/scenario_run.hpp"

namespace py = pybind11;
using swarm_teleop::core::Vec3;
using swarm_teleop::sim::RunOptions;
using swarm_teleop::sim::RunState;
using swarm_teleop::sim::Scenario;
using swarm_teleop::sim::ScenarioRun;

namespace {

Scenario loadScenario(const std::string& file, const std::vector<std::string>& overrides,
                      const std::vector<std::string>& plant_files) {
  try {
    return swarm_teleop::sim::loadScenario(file, overrides, plant_files);
  } catch (const std::exception& e) {  // ScenarioError, core::ParamError: the message names the key
    throw py::value_error(e.what());
  }
}

/// (n, 3) array of vectors.
py::array_t<double> rows(const std::vector<Vec3>& v) {
  py::array_t<double> a({static_cast<py::ssize_t>(v.size()), static_cast<py::ssize_t>(3)});
  auto m = a.mutable_unchecked<2>();
  for (std::size_t i = 0; i < v.size(); ++i)
    for (int k = 0; k < 3; ++k) m(static_cast<py::ssize_t>(i), k) = v[i][k];
  return a;
}
py::array_t<double> vec(const Vec3& v) {
  py::array_t<double> a(3);
  auto m = a.mutable_unchecked<1>();
  for (int k = 0; k < 3; ++k) m(k) = v[k];
  return a;
}

/// The state's attributes, each with its name (frame and unit in it) and its conversion; the
/// one list behind both State's properties and State.as_dict().
using Field = std::pair<const char*, std::function<py::object(const RunState&)>>;
const std::vector<Field>& stateFields() {
  static const std::vector<Field> f = {
      {"t_s", [](const RunState& s) { return py::cast(s.t_s); }},
      {"physics_steps", [](const RunState& s) { return py::cast(s.physics_steps); }},
      {"done", [](const RunState& s) { return py::cast(s.done); }},
      {"uav_pos_ned_m", [](const RunState& s) { return py::object(rows(s.pos_ned_m)); }},
      {"uav_vel_ned_mps", [](const RunState& s) { return py::object(rows(s.vel_ned_mps)); }},
      {"uav_rpy_rad", [](const RunState& s) { return py::object(rows(s.rpy_rad)); }},
      {"est_pos_ned_m", [](const RunState& s) { return py::object(rows(s.est_pos_ned_m)); }},
      {"est_vel_ned_mps", [](const RunState& s) { return py::object(rows(s.est_vel_ned_mps)); }},
      {"est_rpy_rad", [](const RunState& s) { return py::object(rows(s.est_rpy_rad)); }},
      {"vp_pos_ned_m", [](const RunState& s) { return py::object(rows(s.vp_pos_ned_m)); }},
      {"vp_vel_ned_mps", [](const RunState& s) { return py::object(rows(s.vp_vel_ned_mps)); }},
      {"obstacle_distance_m",
       [](const RunState& s) {
         return py::object(py::array_t<double>(static_cast<py::ssize_t>(s.obstacle_distance_m.size()),
                                               s.obstacle_distance_m.data()));
       }},
      {"taken_over",
       [](const RunState& s) {
         py::array_t<bool> a(static_cast<py::ssize_t>(s.taken_over.size()));
         for (std::size_t i = 0; i < s.taken_over.size(); ++i) a.mutable_at(static_cast<py::ssize_t>(i)) = s.taken_over[i];
         return py::object(a);
       }},
      {"safe_modes", [](const RunState& s) { return py::cast(s.safe_mode); }},
      {"device_q_m", [](const RunState& s) { return py::object(vec(s.q_m)); }},
      {"device_qdot_mps", [](const RunState& s) { return py::object(vec(s.qdot_mps)); }},
      {"device_tau_N", [](const RunState& s) { return py::object(vec(s.tau_N)); }},
      {"hand_force_N", [](const RunState& s) { return py::object(vec(s.hand_force_N)); }},
      {"hand_target_m", [](const RunState& s) { return py::object(vec(s.hand_target_m)); }},
      {"E_J", [](const RunState& s) { return py::cast(s.E_J); }},
      {"centroid_ned_m", [](const RunState& s) { return py::object(vec(s.centroid_ned_m)); }},
      {"centroid_vel_ned_mps", [](const RunState& s) { return py::object(vec(s.centroid_vel_ned_mps)); }},
      {"min_obstacle_distance_m", [](const RunState& s) { return py::cast(s.min_obstacle_distance_m); }},
      {"min_north_m", [](const RunState& s) { return py::cast(s.min_north_m); }},
      {"contacts_uav_uav", [](const RunState& s) { return py::cast(s.uav_uav_contacts); }},
      {"contacts_uav_obstacle", [](const RunState& s) { return py::cast(s.uav_obstacle_contacts); }},
      {"separations", [](const RunState& s) { return py::cast(s.separations); }},
      {"max_edge_error_m", [](const RunState& s) { return py::cast(s.max_edge_error_m); }},
      {"takeovers", [](const RunState& s) { return py::cast(s.takeovers); }},
  };
  return f;
}

py::dict stateDict(const RunState& s) {
  py::dict d;
  for (const Field& f : stateFields()) d[f.first] = f.second(s);
  return d;
}

/// The operator's observation of swarm_teleop.envs (python/swarm_teleop/envs.py says what each
/// entry is): 17 float32 and the centroid's distance to the goal [m], without a Python temporary.
py::tuple operatorObservation(const RunState& s, const Vec3& goal_ned_m, double obstacle_cap_m) {
  py::array_t<float> a(17);
  auto m = a.mutable_unchecked<1>();
  const Vec3 c = s.centroid_ned_m - goal_ned_m;
  const Vec3* parts[] = {&s.q_m, &s.qdot_mps, &s.tau_N, &c, &s.centroid_vel_ned_mps};
  py::ssize_t k = 0;
  for (const Vec3* v : parts)
    for (int i = 0; i < 3; ++i) m(k++) = static_cast<float>((*v)[i]);
  m(k++) = static_cast<float>(std::min(s.min_obstacle_distance_m, obstacle_cap_m));
  m(k++) = static_cast<float>(s.max_edge_error_m);
  return py::make_tuple(a, c.norm());
}

/// A run with its log file (opened here, closed by finish() or on destruction).
class PyRun {
 public:
  PyRun(const Scenario& sc, const py::object& log_path, double log_rate_hz) : scenario_(sc) {
    if (!(log_rate_hz >= 0.0)) throw py::value_error("log_rate_hz must be >= 0 [Hz]");
    RunOptions opt;
    opt.log_rate_hz = log_rate_hz;
    if (!log_path.is_none() && log_rate_hz > 0) {
      path_ = py::str(log_path);
      log_ = std::fopen(path_.c_str(), "wb");
      if (!log_) {
        PyErr_SetFromErrnoWithFilename(PyExc_OSError, path_.c_str());
        throw py::error_already_set();
      }
      buffer_.resize(1 << 20);
      std::setvbuf(log_, buffer_.data(), _IOFBF, buffer_.size());
      opt.log = log_;
    }
    try {
      run_ = std::make_unique<ScenarioRun>(scenario_, opt);
    } catch (const std::exception& e) {
      closeLog();
      throw py::value_error(e.what());
    }
  }
  ~PyRun() { closeLog(); }

  long long step(long long n) {
    if (n < 1) throw py::value_error("n_physics_steps must be >= 1");
    return locked([&] { return running().step(n); });
  }
  /// step(n) and state() in one call, the hand's target set first (None: the script's).
  RunState stepState(long long n, const py::object& target) {
    if (n < 1) throw py::value_error("n_physics_steps must be >= 1");
    const bool scripted = target.is_none();
    Vec3 q = Vec3::Zero();
    if (!scripted) {
      std::vector<double> seq;
      try {
        seq = target.cast<std::vector<double>>();
      } catch (const py::cast_error&) {
        throw py::value_error("hand_target_m: expected 3 numbers (x, y, z) [m], device frame");
      }
      if (seq.size() != 3) throw py::value_error("hand_target_m: expected 3 values (x, y, z) [m], device frame");
      q = Vec3(seq[0], seq[1], seq[2]);
    }
    return locked([&] {
      ScenarioRun& run = running();
      if (run.done()) throw std::runtime_error("the run has reached its end (t = " + std::to_string(run.t_s()) + " s)");
      if (scripted) {
        run.clearHandTarget();
      } else if (!run.setHandTarget(q)) {
        throw py::value_error("hand_target_m: expected 3 finite values, each in [-0.2, 0.2] m (device frame)");
      }
      run.step(n);
      return run.state();
    });
  }
  void runToEnd() {
    locked([&] { running().runToEnd(); });
  }
  std::string finish() {
    const swarm_teleop::sim::RunSummary summary = locked([&] {
      auto s = running().finish();
      finished_ = true;
      return s;
    });
    if (!closeLog()) throw std::runtime_error("error writing " + path_);
    return swarm_teleop::sim::summaryJson(scenario_, summary);
  }
  bool setHandTarget(double x, double y, double z) {
    return locked([&] { return run_->setHandTarget(Vec3(x, y, z)); });
  }
  void clearHandTarget() {
    locked([&] { run_->clearHandTarget(); });
  }
  RunState state() {
    return locked([&] { return run_->state(); });
  }
  bool done() {
    return locked([&] { return run_->done(); });
  }
  double t_s() {
    return locked([&] { return run_->t_s(); });
  }
  double duration_s() const { return run_->duration_s(); }
  double physicsPeriod_s() const { return run_->physicsPeriod_s(); }

 private:
  /// f() with the GIL released (other Python threads run meanwhile) and this run's lock held
  /// (one caller at a time inside it).
  template <typename F>
  auto locked(F&& f) -> decltype(f()) {
    py::gil_scoped_release unlocked;
    std::lock_guard<std::mutex> lock(mutex_);
    return f();
  }
  /// The run, which may still be stepped (else std::runtime_error).
  ScenarioRun& running() {
    if (finished_) throw std::runtime_error("the run is finished (finish() was called)");
    return *run_;
  }
  bool closeLog() {
    if (!log_) return true;
    const bool ok = std::fclose(log_) == 0;
    log_ = nullptr;
    return ok;
  }
  const Scenario scenario_;
  std::string path_;
  std::FILE* log_ = nullptr;
  std::vector<char> buffer_;
  std::unique_ptr<ScenarioRun> run_;
  std::mutex mutex_;  ///< one caller at a time inside the run (the GIL is released while stepping)
  bool finished_ = false;
};

}  // namespace

PYBIND11_MODULE(_sim, m) {
  m.doc() = "swarm_teleop's simulator (the scenario runner's units); use the swarm_teleop package";
  py::class_<Scenario>(m, "Scenario")
      .def_property_readonly("name", [](const Scenario& s) { return s.name; })
      .def_property_readonly("num_uavs", [](const Scenario& s) { return s.numUavs(); })
      .def_property_readonly("duration_s", [](const Scenario& s) { return s.duration_s; })
      .def_property_readonly("physics_hz", [](const Scenario& s) { return s.rates.physics_hz; })
      .def_property_readonly("seed", [](const Scenario& s) { return s.seed; })
      .def_property_readonly("device_half_edge_m", [](const Scenario& s) { return s.device.half_edge_m; })
      .def_property_readonly("pass_line_north_m", [](const Scenario& s) { return s.report.pass_line_north_m; })
      .def_property_readonly("resolved_yaml", [](const Scenario& s) { return s.resolved_yaml; });
  m.def("load_scenario", &loadScenario, py::arg("file"), py::arg("overrides") = std::vector<std::string>{},
        py::arg("plant_files") = std::vector<std::string>{},
        "Loads and validates a scenario as scenario_runner does; ValueError naming the key.");
  auto state = py::class_<RunState>(m, "State",
                                    "The run's state between steps (a copy). Per-UAV arrays are (N, 3) or (N,) in id "
                                    "order; NED world frame, device frame as the master maps it; units in the names.");
  for (const Field& f : stateFields()) {
    const auto get = f.second;
    state.def_property_readonly(f.first, [get](const RunState& s) { return get(s); });
  }
  state.def("as_dict", &stateDict, "Every attribute in a dict.")
      .def("keys", [](const RunState&) {
        std::vector<std::string> k;
        for (const Field& f : stateFields()) k.emplace_back(f.first);
        return k;
      })
      .def("__getitem__", [](const RunState& s, const std::string& key) {
        for (const Field& f : stateFields())
          if (key == f.first) return f.second(s);
        throw py::key_error(key);
      });
  m.def("operator_observation", &operatorObservation, py::arg("state"), py::arg("goal_ned_m"),
        py::arg("obstacle_cap_m"), "(observation (17,) float32, centroid's distance to the goal [m]), swarm_teleop.envs");
  py::class_<PyRun>(m, "Run")
      .def(py::init<const Scenario&, const py::object&, double>(), py::arg("scenario"),
           py::arg("log_path") = py::none(), py::arg("log_rate_hz") = 100.0)
      .def("step", &PyRun::step, py::arg("n_physics_steps"))
      .def("step_state", &PyRun::stepState, py::arg("n_physics_steps"), py::arg("hand_target_m") = py::none())
      .def("run_to_end", &PyRun::runToEnd)
      .def("finish", &PyRun::finish)
      .def("set_hand_target", &PyRun::setHandTarget, py::arg("x_m"), py::arg("y_m"), py::arg("z_m"))
      .def("clear_hand_target", &PyRun::clearHandTarget)
      .def("state", &PyRun::state)
      .def_property_readonly("done", &PyRun::done)
      .def_property_readonly("t_s", &PyRun::t_s)
      .def_property_readonly("duration_s", &PyRun::duration_s)
      .def_property_readonly("physics_period_s", &PyRun::physicsPeriod_s);
}
