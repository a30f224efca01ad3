// swarm_teleop._sim: the simulator as a Python extension (pybind11), over the same units the
// scenario runner flies (sim/scenario_run.hpp). The Python package swarm_teleop (python/) wraps
// it; docs/python.md is the user's reference.
//
//   load_scenario(file, overrides, plant_files) -> Scenario   (ValueError naming the key)
//   Run(scenario, log_path=None, log_rate_hz=100.0)            (ValueError on a bad rate, OSError on the log)
//     .step(n_physics_steps) -> steps taken   .run_to_end()    (both release the GIL)
//     .set_hand_target(x, y, z) -> bool       .clear_hand_target()
//     .state() -> dict of NumPy arrays (NED world, device frame, SI; units in the names)
//     .finish() -> summary.json's text         (closes the log)
//
// The GIL is released inside a Run (a mutex keeps one caller at a time in it); distinct Runs
// share nothing, so several step in parallel threads.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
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

py::dict stateDict(const RunState& s) {
  py::dict d;
  d["t_s"] = s.t_s;
  d["physics_steps"] = s.physics_steps;
  d["done"] = s.done;
  d["uav_pos_ned_m"] = rows(s.pos_ned_m);
  d["uav_vel_ned_mps"] = rows(s.vel_ned_mps);
  d["uav_rpy_rad"] = rows(s.rpy_rad);
  d["est_pos_ned_m"] = rows(s.est_pos_ned_m);
  d["est_vel_ned_mps"] = rows(s.est_vel_ned_mps);
  d["est_rpy_rad"] = rows(s.est_rpy_rad);
  d["vp_pos_ned_m"] = rows(s.vp_pos_ned_m);
  d["vp_vel_ned_mps"] = rows(s.vp_vel_ned_mps);
  d["obstacle_distance_m"] = py::array_t<double>(static_cast<py::ssize_t>(s.obstacle_distance_m.size()),
                                                 s.obstacle_distance_m.data());
  py::array_t<bool> taken(static_cast<py::ssize_t>(s.taken_over.size()));
  for (std::size_t i = 0; i < s.taken_over.size(); ++i) taken.mutable_at(static_cast<py::ssize_t>(i)) = s.taken_over[i];
  d["taken_over"] = taken;
  d["safe_modes"] = s.safe_mode;
  d["device_q_m"] = vec(s.q_m);
  d["device_qdot_mps"] = vec(s.qdot_mps);
  d["device_tau_N"] = vec(s.tau_N);
  d["hand_force_N"] = vec(s.hand_force_N);
  d["hand_target_m"] = vec(s.hand_target_m);
  d["E_J"] = s.E_J;
  d["contacts_uav_uav"] = s.uav_uav_contacts;
  d["contacts_uav_obstacle"] = s.uav_obstacle_contacts;
  d["separations"] = s.separations;
  d["max_edge_error_m"] = s.max_edge_error_m;
  d["takeovers"] = s.takeovers;
  return d;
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
    py::gil_scoped_release unlocked;  // other Python threads run meanwhile
    std::lock_guard<std::mutex> lock(mutex_);
    if (finished_) throw std::runtime_error("the run is finished (finish() was called)");
    return run_->step(n);
  }
  void runToEnd() {
    py::gil_scoped_release unlocked;
    std::lock_guard<std::mutex> lock(mutex_);
    if (finished_) throw std::runtime_error("the run is finished (finish() was called)");
    run_->runToEnd();
  }
  std::string finish() {
    swarm_teleop::sim::RunSummary summary;
    {
      py::gil_scoped_release unlocked;
      std::lock_guard<std::mutex> lock(mutex_);
      if (finished_) throw std::runtime_error("finish() was already called");
      finished_ = true;
      summary = run_->finish();
    }
    const bool log_ok = closeLog();
    if (!log_ok) throw std::runtime_error("error writing " + path_);
    return swarm_teleop::sim::summaryJson(scenario_, summary);
  }
  bool setHandTarget(double x, double y, double z) {
    py::gil_scoped_release unlocked;
    std::lock_guard<std::mutex> lock(mutex_);
    return run_->setHandTarget(Vec3(x, y, z));
  }
  void clearHandTarget() {
    py::gil_scoped_release unlocked;
    std::lock_guard<std::mutex> lock(mutex_);
    run_->clearHandTarget();
  }
  py::dict state() {
    RunState s;
    {
      py::gil_scoped_release unlocked;
      std::lock_guard<std::mutex> lock(mutex_);
      s = run_->state();
    }
    return stateDict(s);
  }
  bool done() {
    py::gil_scoped_release unlocked;
    std::lock_guard<std::mutex> lock(mutex_);
    return run_->done();
  }
  double t_s() {
    py::gil_scoped_release unlocked;
    std::lock_guard<std::mutex> lock(mutex_);
    return run_->t_s();
  }
  double duration_s() const { return run_->duration_s(); }
  double physicsPeriod_s() const { return run_->physicsPeriod_s(); }

 private:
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
  py::class_<PyRun>(m, "Run")
      .def(py::init<const Scenario&, const py::object&, double>(), py::arg("scenario"),
           py::arg("log_path") = py::none(), py::arg("log_rate_hz") = 100.0)
      .def("step", &PyRun::step, py::arg("n_physics_steps"))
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
