// operator_node: fly it yourself (docs/operator.md). The simulated human on the haptic device
// (the simulator's human hand, a passive spring-damper on the Omega.3's tip) normally pulls towards the
// scenario's scripted target; this node sends a live target instead, on LCM "HAND_TARGET"
// (msg/hand_target_t.lcm, device link), at ~rate_hz (default 50 Hz, wall clock). sim_node's hand
// then pulls the tip there, the PSPM master reads the device as usual, and the swarm follows
// (q maps to the VPs' velocity, Section II-D). If this node stops sending, sim_node's hand holds
// the device centre after 0.5 s (zero velocity); an `active = 0` message hands the hand back to
// the script.
//
// Inputs (~input):
//   keyboard  the terminal on stdin in cbreak mode (no line buffering, no echo; Ctrl-C still
//             works; restored at every exit, including SIGINT / SIGTERM / an exception). Each key
//             press moves the target by ~step_m, clamped to the workspace:
//               w / s  +x / -x (North, "forward" / "back")     a / d  -y / +y (West / East)
//               r / f  up / down (-z / +z: the device frame's z points down)
//               space  centre (0, 0, 0)                         q      quit
//             A one-line status (target and the keys) is rewritten in place on stderr.
//   joy       sensor_msgs/Joy on `joy` (any joystick driver, e.g. the `joy` package's joy_node):
//             target_k = scale_m * sign_k * dz(axes[axis_k]), k = x, y, z, where dz() removes the
//             deadzone and rescales to [-1, 1]; an axis index of -1 leaves that component at 0.
//             Defaults for a gamepad under `joy`: left stick up = +x, left stick right = +y
//             (joy reports left as +1, hence sign -1), right stick up = up = -z. A spring-centred
//             stick released = centre = stop. No Joy for ~joy_timeout_s -> centre.
//   script    ~script = "T:X,Y,Z;T:X,Y,Z;..." (T seconds of wall time since start, target in m),
//             each target held from its T to the next (steps; before the first T the centre);
//             the words `release` (send active = 0: back to the scenario's script) and `quit`
//             (exit) may stand in place of a target. For tests and demos.
//
// Frame of every target: the device frame of the hand model, of HAPTIC_STATE and of the paper's
// master (x North, y East, z Down: NED-like, so "up" is -z). The keyboard's and the joystick's
// conventions are mapped to it in exactly one place, toDeviceFrame().
//
// Private parameters (all validated; a bad one refuses to start, naming the key):
//   ~input          keyboard | joy | script                        (default keyboard)
//   ~rate_hz        double [1, 500], send rate, wall clock           (default 50)
//   ~workspace_m    double (0, 0.2], |target component| limit        (default: the scenario's
//                   device.half_edge_m when ~scenario is given, else 0.06; must not exceed it)
//   ~step_m         double [1e-4, workspace_m], keyboard step          (default 0.01)
//   ~scale_m        double (0, workspace_m], joystick full deflection  (default workspace_m)
//   ~axis_x, ~axis_y, ~axis_z   int [-1, 63], Joy axis per component  (default 1, 0, 4)
//   ~axis_signs     list of 3 doubles in [-1, 1]                      (default [1, -1, -1])
//   ~deadzone       double [0, 0.9]                                   (default 0.1)
//   ~joy_timeout_s  double [0.05, 10]                                 (default 0.5)
//   ~script         string (required with input script)
//   ~release_on_exit bool: at exit send active = 0 (the scenario's script takes the hand) instead
//                   of the centre (default false: centre, then sim_node holds it); after a
//                   script's `release` the exit always releases
//   ~lcm_url, ~scenario, ~set and the other common ones (node_support.hpp).
// Time: wall clock only (ros::WallTime / steady clock); it never needs /clock.
#include <ros/ros.h>
#include <sensor_msgs/Joy.h>

#include <lcm/lcm-cpp.hpp>

#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "swarm_teleop/core/common.hpp"
#include "swarm_teleop/ros/node_support.hpp"
#include "swarm_teleop/ros/params.hpp"
#include "swarm_teleop/links/lcm_conversions.hpp"
#include "swarm_teleop/links/lcm_link.hpp"
#include "swarm_teleop_lcm/hand_target_t.hpp"

namespace st = swarm_teleop;
namespace ll = swarm_teleop::links;
using st::core::Vec3;
using st::ros_util::ParamLoadError;
using Clock = std::chrono::steady_clock;

namespace {

volatile std::sig_atomic_t g_stop = 0;
extern "C" void onStop(int sig) { g_stop = sig; }

// ---------------------------------------------------------------- the terminal

// cbreak mode on stdin, restored by the destructor and, should the process end another way, by
// atexit. ISIG stays on, so Ctrl-C is a SIGINT (handled: the main loop ends and restores).
class RawTerminal {
 public:
  RawTerminal() {
    if (tcgetattr(STDIN_FILENO, &saved_) != 0) throw std::runtime_error("tcgetattr(stdin) failed");
    termios raw = saved_;
    raw.c_lflag &= static_cast<tcflag_t>(~(ICANON | ECHO));
    raw.c_cc[VMIN] = 0;
    raw.c_cc[VTIME] = 0;
    if (tcsetattr(STDIN_FILENO, TCSANOW, &raw) != 0) throw std::runtime_error("tcsetattr(stdin) failed");
    s_saved = saved_;
    s_active = true;
    std::atexit(&RawTerminal::restoreAtExit);
  }
  ~RawTerminal() { restore(); }
  RawTerminal(const RawTerminal&) = delete;
  RawTerminal& operator=(const RawTerminal&) = delete;
  static void restore() {
    if (s_active) {
      tcsetattr(STDIN_FILENO, TCSANOW, &s_saved);
      s_active = false;
    }
  }

 private:
  static void restoreAtExit() { restore(); }
  termios saved_{};
  static termios s_saved;
  static bool s_active;
};
termios RawTerminal::s_saved{};
bool RawTerminal::s_active = false;

// ---------------------------------------------------------------- frames

// The one place where an input's convention meets the device frame (x North, y East, z Down).
// `forward_right_up` is what a person means: forward (= North, the device's +x), right (= East,
// +y) and up (= -z, since z points down).
Vec3 toDeviceFrame(const Vec3& forward_right_up) {
  return Vec3(forward_right_up.x(), forward_right_up.y(), -forward_right_up.z());
}

Vec3 clampToWorkspace(const Vec3& v, double w) { return v.cwiseMax(Vec3::Constant(-w)).cwiseMin(Vec3::Constant(w)); }

// ---------------------------------------------------------------- the script

struct ScriptEntry {
  double t_s = 0.0;
  enum Kind { kTarget, kRelease, kQuit } kind = kTarget;
  Vec3 target_m = Vec3::Zero();  // device frame
};

double parseScriptNumber(const std::string& key, std::size_t index, const std::string& what, const std::string& text) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || end == nullptr || *end != '\0' || !std::isfinite(v)) {
    std::ostringstream os;
    os << key << "[" << index << "]: " << what << " '" << text << "' is not a finite number";
    throw ParamLoadError(os.str());
  }
  return v;
}

std::string trim(const std::string& s) {
  const auto a = s.find_first_not_of(" \t\n");
  if (a == std::string::npos) return "";
  return s.substr(a, s.find_last_not_of(" \t\n") - a + 1);
}

// "T:X,Y,Z;T:release;T:quit" -> entries, times >= 0 strictly increasing, targets within +-w.
std::vector<ScriptEntry> parseScript(const std::string& key, const std::string& text, double w) {
  std::vector<ScriptEntry> out;
  std::stringstream ss(text);
  std::string item;
  std::size_t i = 0;
  while (std::getline(ss, item, ';')) {
    item = trim(item);
    if (item.empty()) continue;
    const auto colon = item.find(':');
    if (colon == std::string::npos) {
      throw ParamLoadError(key + "[" + std::to_string(i) + "] = '" + item +
                           "': expected T:X,Y,Z (seconds : metres), T:release or T:quit");
    }
    ScriptEntry e;
    e.t_s = parseScriptNumber(key, i, "time", trim(item.substr(0, colon)));
    const std::string rest = trim(item.substr(colon + 1));
    if (rest == "release") {
      e.kind = ScriptEntry::kRelease;
    } else if (rest == "quit") {
      e.kind = ScriptEntry::kQuit;
    } else {
      std::stringstream cs(rest);
      std::string c;
      std::vector<double> v;
      while (std::getline(cs, c, ',')) v.push_back(parseScriptNumber(key, i, "target component", trim(c)));
      if (v.size() != 3) {
        throw ParamLoadError(key + "[" + std::to_string(i) + "] = '" + item + "': expected 3 target components X,Y,Z [m]");
      }
      e.target_m = Vec3(v[0], v[1], v[2]);
      if (!(e.target_m.cwiseAbs().maxCoeff() <= w)) {
        std::ostringstream os;
        os << key << "[" << i << "]: target (" << v[0] << ", " << v[1] << ", " << v[2]
           << ") m is outside the workspace [-" << w << ", " << w << "] m per axis (~workspace_m)";
        throw ParamLoadError(os.str());
      }
    }
    if (e.t_s < 0.0 || (!out.empty() && !(e.t_s > out.back().t_s))) {
      std::ostringstream os;
      os << key << "[" << i << "]: time " << e.t_s << " s must be >= 0 and greater than the previous entry's";
      throw ParamLoadError(os.str());
    }
    out.push_back(e);
    ++i;
  }
  if (out.empty()) throw ParamLoadError(key + " is empty (expected e.g. \"0:0,0,0;2:0.03,0,0;5:0,0,0;6:quit\")");
  return out;
}

// ---------------------------------------------------------------- joystick

double deadzone(double v, double dz) {
  if (!std::isfinite(v)) return 0.0;
  v = std::clamp(v, -1.0, 1.0);
  const double a = std::fabs(v);
  if (a <= dz) return 0.0;
  return std::copysign((a - dz) / (1.0 - dz), v);
}

// ---------------------------------------------------------------- the node

/// operator_node's private parameters (defaults and ranges here, once; see the header).
struct OperatorParams {
  std::string input = "keyboard";
  double rate_hz = 50.0;
  double workspace_m = 0.06, step_m = 0.01, scale_m = 0.06;
  int axis[3] = {1, 0, 4};
  std::vector<double> signs{1.0, -1.0, -1.0};
  double deadzone = 0.1, joy_timeout_s = 0.5;
  bool release_on_exit = false;
  std::vector<ScriptEntry> script;

  static OperatorParams load(const ros::NodeHandle& pnh) {
    namespace ru = st::ros_util;
    OperatorParams p;
    p.input = ru::optionalStringParam(pnh, "input", p.input, {"keyboard", "joy", "script"});
    p.rate_hz = ru::optionalParam(pnh, "rate_hz", p.rate_hz, 1.0, 500.0);
    // The device workspace: from the system configuration when given (the same file sim_node flies).
    double device_half_edge_m = 0.2, workspace_def = 0.06;
    if (pnh.hasParam("scenario")) {
      device_half_edge_m = ru::loadNodeSystem(pnh).device.half_edge_m;
      workspace_def = std::min(device_half_edge_m, 0.2);
    }
    p.workspace_m = ru::optionalParam(pnh, "workspace_m", workspace_def, 1e-4, std::min(device_half_edge_m, 0.2));
    p.step_m = ru::optionalParam(pnh, "step_m", std::min(0.01, p.workspace_m), 1e-4, p.workspace_m);
    p.scale_m = ru::optionalParam(pnh, "scale_m", p.workspace_m, 1e-4, p.workspace_m);
    p.axis[0] = ru::optionalIntParam(pnh, "axis_x", p.axis[0], -1, 63);
    p.axis[1] = ru::optionalIntParam(pnh, "axis_y", p.axis[1], -1, 63);
    p.axis[2] = ru::optionalIntParam(pnh, "axis_z", p.axis[2], -1, 63);
    p.signs = ru::optionalVectorParam(pnh, "axis_signs", p.signs, 3, -1.0, 1.0);
    p.deadzone = ru::optionalParam(pnh, "deadzone", p.deadzone, 0.0, 0.9);
    p.joy_timeout_s = ru::optionalParam(pnh, "joy_timeout_s", p.joy_timeout_s, 0.05, 10.0);
    p.release_on_exit = ru::optionalBoolParam(pnh, "release_on_exit", p.release_on_exit);
    if (p.input == "script") {
      p.script = parseScript(pnh.resolveName("script"), ru::requireStringParam(pnh, "script"), p.workspace_m);
    } else if (pnh.hasParam("script")) {
      throw ParamLoadError(pnh.resolveName("script") + " is given but " + pnh.resolveName("input") + " = " + p.input +
                           " (set ~input script to use it)");
    }
    ru::rejectUnknownParams(pnh, ru::commonParams({"input", "rate_hz", "workspace_m", "step_m", "scale_m", "axis_x",
                                                   "axis_y", "axis_z", "axis_signs", "deadzone", "joy_timeout_s",
                                                   "script", "release_on_exit"}));
    if (p.input == "keyboard" && !isatty(STDIN_FILENO)) {
      throw ParamLoadError(pnh.resolveName("input") +
                           " = keyboard needs a terminal on stdin: run it with rosrun in a terminal (docs/operator.md), "
                           "or use input joy / script");
    }
    return p;
  }
};

/// The live operator: reads its input (keyboard, joystick or script) and sends HAND_TARGET at
/// rate_hz on the wall clock.
class OperatorNode {
 public:
  OperatorNode(ros::NodeHandle& nh, ros::NodeHandle& pnh)
      : nh_(nh), p_(OperatorParams::load(pnh)), lcm_(st::ros_util::openLcmTx(pnh, ll::Port::kDeviceUp, st::core::UavId())),  // write only
        channel_(ll::channelName(ll::Link::kHandTarget)),
        // seq from the wall clock in ms: a restarted operator continues above its predecessor's
        // seq (at <= 1 message per ms), so sim_node never takes it for a late duplicate.
        seq0_(std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::system_clock::now().time_since_epoch()).count()),
        seq_(seq0_) {
    if (p_.input == "joy")
      sub_joy_ = nh.subscribe<sensor_msgs::Joy>("joy", 4, [this](const sensor_msgs::Joy::ConstPtr& m) { onJoy(*m); });
    if (p_.input == "keyboard") term_ = std::make_unique<RawTerminal>();
  }

  int run() {
    t0_ = Clock::now();
    ROS_INFO("operator: input %s, %s on LCM at %.0f Hz (wall), workspace +-%.1f mm, step %.1f mm%s", p_.input.c_str(),
             channel_.c_str(), p_.rate_hz, 1e3 * p_.workspace_m, 1e3 * p_.step_m,
             p_.input == "joy" ? ", joystick on topic joy" : "");
    if (p_.input == "keyboard") status();
    const auto period = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / p_.rate_hz));
    auto next = Clock::now();
    while (ros::ok() && g_stop == 0 && quit_reason_ == nullptr) {
      next += period;
      waitReadingKeys(next);
      if (quit_reason_ != nullptr || g_stop != 0) break;
      updateTarget(std::chrono::duration<double>(Clock::now() - t0_).count());
      if (quit_reason_ != nullptr) break;
      send(target_, active_);
    }
    finish();
    return 0;
  }

 private:
  /// Joystick: the newest message, read between sends (single thread: no locking).
  void onJoy(const sensor_msgs::Joy& m) {
    ++joy_msgs_;
    Vec3 v = Vec3::Zero();
    for (int k = 0; k < 3; ++k) {
      if (p_.axis[k] < 0) continue;
      if (p_.axis[k] >= static_cast<int>(m.axes.size())) {
        ++joy_short_;  // the pad has fewer axes than configured: that component stays 0
        continue;
      }
      v(k) = p_.signs[static_cast<std::size_t>(k)] * deadzone(m.axes[static_cast<std::size_t>(p_.axis[k])], p_.deadzone);
    }
    joy_fru_ = Vec3(v.x(), v.y(), -v.z());  // the Joy axes are read as forward / right / up, like the keys
    joy_wall_s_ = ros::WallTime::now().toSec();
  }
  /// Waits for the next send on the wall clock; the keyboard is read meanwhile.
  void waitReadingKeys(Clock::time_point next) {
    for (;;) {
      const auto now = Clock::now();
      if (now >= next || g_stop != 0) return;
      const int ms = static_cast<int>(std::chrono::duration_cast<std::chrono::milliseconds>(next - now).count()) + 1;
      if (p_.input != "keyboard") {
        std::this_thread::sleep_until(next);
        return;
      }
      pollfd pfd{STDIN_FILENO, POLLIN, 0};
      if (::poll(&pfd, 1, ms) <= 0) continue;
      char buf[64];
      const ssize_t n = ::read(STDIN_FILENO, buf, sizeof buf);
      if (n == 0) {
        quit_reason_ = "end of input";
        return;
      }
      for (ssize_t k = 0; k < n; ++k) key(buf[k]);
      if (quit_reason_ != nullptr) return;
    }
  }
  void key(char c) {
    Vec3 fru = Vec3::Zero();
    switch (c) {
      case 'w': case 'W': fru.x() = 1; break;
      case 's': case 'S': fru.x() = -1; break;
      case 'd': case 'D': fru.y() = 1; break;
      case 'a': case 'A': fru.y() = -1; break;
      case 'r': case 'R': fru.z() = 1; break;
      case 'f': case 'F': fru.z() = -1; break;
      case ' ': target_ = Vec3::Zero(); break;
      case 'q': case 'Q': quit_reason_ = "q pressed"; break;
      default: return;
    }
    target_ = clampToWorkspace(target_ + p_.step_m * toDeviceFrame(fru), p_.workspace_m);
    status();
  }
  /// The joystick's or the script's target at t [s since start].
  void updateTarget(double t) {
    if (p_.input == "joy") {
      st::ros_util::drainRos(nh_);
      const bool fresh = ros::WallTime::now().toSec() - joy_wall_s_ <= p_.joy_timeout_s;
      target_ = clampToWorkspace(fresh ? Vec3(p_.scale_m * toDeviceFrame(joy_fru_)) : Vec3::Zero(), p_.workspace_m);
    } else if (p_.input == "script") {
      while (script_next_ < p_.script.size() && p_.script[script_next_].t_s <= t) {
        const ScriptEntry& e = p_.script[script_next_++];
        if (e.kind == ScriptEntry::kQuit) {
          quit_reason_ = "end of ~script";
          return;
        }
        active_ = e.kind == ScriptEntry::kTarget;
        if (active_) target_ = e.target_m;
        status();
      }
    }
  }
  void send(const Vec3& target_m, bool active) {
    swarm_teleop_lcm::hand_target_t m{};
    m.utime = std::chrono::duration_cast<std::chrono::microseconds>(Clock::now() - t0_).count();
    m.seq = ++seq_;
    for (int i = 0; i < 3; ++i) m.target_m[i] = target_m(i);
    m.active = active ? 1 : 0;
    if (lcm_->publish(channel_, &m) == 0) ++sent_;
    else ++send_errors_;
  }
  void status() const {
    if (p_.input == "keyboard") {
      std::fprintf(stderr, "\roperator: target x %+6.1f  y %+6.1f  z %+6.1f mm (x N, y E, z D) | w/s x  a/d y  r/f up/down  "
                   "space centre  q quit    ", 1e3 * target_.x(), 1e3 * target_.y(), 1e3 * target_.z());
      std::fflush(stderr);
    } else {
      ROS_INFO("operator: target (%.1f, %.1f, %.1f) mm, %s", 1e3 * target_.x(), 1e3 * target_.y(), 1e3 * target_.z(),
               active_ ? "active" : "released to the script");
    }
  }
  /// Leaves the device in a defined state: the centre (sim_node then holds it when we fall
  /// silent), or back to the scenario's script with ~release_on_exit or when the script's last
  /// word was `release`; then the summary.
  void finish() {
    const bool release_at_exit = p_.release_on_exit || !active_;
    for (int k = 0; k < 3; ++k) {
      send(Vec3::Zero(), !release_at_exit);
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    term_.reset();  // restore the terminal before the last lines
    if (p_.input == "keyboard") std::fprintf(stderr, "\n");
    if (quit_reason_ == nullptr) quit_reason_ = g_stop == SIGTERM ? "SIGTERM" : "SIGINT";
    const double span = std::chrono::duration<double>(Clock::now() - t0_).count();
    std::printf("operator: stopped (%s): %llu %s sent (%llu send errors) in %.1f s (%.1f Hz), seq %lld..%lld, "
                "last target (%.1f, %.1f, %.1f) mm; at exit: %s%s\n",
                quit_reason_, static_cast<unsigned long long>(sent_), channel_.c_str(),
                static_cast<unsigned long long>(send_errors_), span, span > 0 ? static_cast<double>(sent_) / span : 0.0,
                static_cast<long long>(seq0_ + 1), static_cast<long long>(seq_), 1e3 * target_.x(), 1e3 * target_.y(),
                1e3 * target_.z(), release_at_exit ? "released to the scenario's script" : "centre",
                p_.input == "joy" ? (" | joy msgs " + std::to_string(joy_msgs_) + ", missing axes " + std::to_string(joy_short_)).c_str()
                                  : "");
    std::fflush(stdout);
  }

  ros::NodeHandle nh_;
  const OperatorParams p_;
  std::unique_ptr<lcm::LCM> lcm_;
  const std::string channel_;
  const std::int64_t seq0_;
  std::int64_t seq_;
  ros::Subscriber sub_joy_;
  std::unique_ptr<RawTerminal> term_;
  Clock::time_point t0_;
  Vec3 target_ = Vec3::Zero();  // device frame
  bool active_ = true;
  std::size_t script_next_ = 0;
  const char* quit_reason_ = nullptr;
  Vec3 joy_fru_ = Vec3::Zero();  // forward, right, up in [-1, 1]
  double joy_wall_s_ = -1e300;
  std::uint64_t joy_msgs_ = 0, joy_short_ = 0, sent_ = 0, send_errors_ = 0;
};

int operatorMain(ros::NodeHandle& nh, ros::NodeHandle& pnh) { return OperatorNode(nh, pnh).run(); }

}  // namespace

int main(int argc, char** argv) {
  // Our own SIGINT / SIGTERM handling (roscpp's would end the process without restoring the
  // terminal): the loop ends, the terminal is restored, then ROS shuts down.
  ros::init(argc, argv, "operator", ros::init_options::NoSigintHandler);
  struct sigaction sa {};
  sa.sa_handler = onStop;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  int rc = 0;
  try {
    ros::NodeHandle nh, pnh("~");
    rc = operatorMain(nh, pnh);
  } catch (const std::exception& e) {
    RawTerminal::restore();
    ROS_FATAL("%s: %s", ros::this_node::getName().c_str(), e.what());
    rc = 2;
  }
  RawTerminal::restore();
  ros::shutdown();
  return rc;
}
