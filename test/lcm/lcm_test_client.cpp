// lcm_test_client: the other side of sim_node's hardware links for the integration test
// test_sim_node_netns (test/scripts/test_sim_node_netns.sh). It stands where the attitude loop
// and the master (PSPM) loop stand, but flies open loop:
//   - on every UAV{uav}_IMU sample it sends a UAV{uav}_ROTOR_CMD: hover thrust m g / 4 per rotor
//     for --hover-s simulated seconds, then --climb-factor times that for --climb-s;
//   - on every HAPTIC_STATE it sends a HAPTIC_FORCE: --force-N along +x during
//     [--force-at-s, --force-at-s + --force-s), zero otherwise.
// Times are simulated seconds since the first IMU sample (utime is sim_node's simulation clock),
// so the test does not depend on the real-time factor. It then checks
//   imu_rate          IMU messages per wall second within 10 % of imu_rate * rtf;
//   imu_values        every IMU value finite, on the sensor's quantisation grid, none rejected
//                     by the validation of lcm_conversions.hpp, stamps on the 1/imu_rate grid;
//   mocap_received    motion capture received (and valid) during the flight;
//   hover_holds       |z drift| < 0.2 m over the hover phase (hover thrust matches the plant);
//   climbs            mocap z (NED, down) decreases by > 25 % of the open-loop prediction
//                     (climb_factor - 1) g T^2 / 2 after the thrust increase, and the measured
//                     specific force z drops by ~ (climb_factor - 1) g;
//   haptic_responds   the device tip moves > 2 mm along +x under the force and the state
//                     reports the commanded force as applied;
// with --clock-hz HZ (sim_node's --clock-hz; 0 = not checked):
//   sim_clock         SIM_CLOCK (device link) at HZ x rtf per wall second within 10 %, strictly
//                     increasing, consecutive messages exactly 1/HZ apart, seq gaps <= 1 %;
// with --hand-target-m X (0 = off): HAND_TARGET (device link) at 50 Hz of simulated time, target
// (X, 0, 0) during [--hand-at-s, +--hand-s), then (0, 0, 0) for 1 s, then ONE NaN target
// (which sim_node must reject and count: test_sim_node_netns.sh reads its summary), then silence:
//   hand_follows      q_x rises above X / 2 within 1 s of the target's start;
//   hand_returns      q_x falls below X / 4 within 1 s of the target's return to the centre.
// writes a JUnit XML file (testsuite/testcase, errors="0") and exits 1 when a check fails
// (2 on bad arguments, 3 when LCM is unusable).
// Links as the nodes open them (lcm_urls.hpp, portUrl): it reads UAV{uav}'s IMU and mocap
// downlinks and the device downlink, and writes on UAV{uav}'s uplink and the device uplink; one
// LCM instance per port (a single one on memq://).
#include <lcm/lcm-cpp.hpp>

#include <poll.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "swarm_teleop/core/common.hpp"
#include "swarm_teleop/links/lcm_conversions.hpp"
#include "swarm_teleop/links/lcm_link.hpp"

using swarm_teleop::core::UavId;

namespace st = swarm_teleop;
namespace ll = swarm_teleop::links;
namespace wire = swarm_teleop::wire;
namespace msg = swarm_teleop_lcm;
using Clock = std::chrono::steady_clock;

namespace {

struct Options {
  std::string xml;
  std::string lcm_url;
  int uav = 1;
  double rtf = 1.0;
  double imu_rate_hz = 500.0;
  double mass_kg = 1.20;
  double hover_s = 3.0;
  double climb_s = 3.0;
  double climb_factor = 1.15;
  double force_N = 2.0;
  double force_at_s = 1.0;
  double force_s = 1.5;
  double accel_res = 0.0039 * st::core::kGravity_mps2;
  double gyro_res = 0.586 * st::core::kPi / 180.0;
  double wait_s = 15.0;
  int clock_hz = 0;            // SIM_CLOCK check (0 = off)
  double hand_target_m = 0.0;  // HAND_TARGET phase (0 = off)
  double hand_at_s = 3.0;
  double hand_s = 1.5;
};

const char* kUsage =
    "usage: lcm_test_client --xml FILE [--lcm-url URL] [--uav ID] [--rtf X] [--imu-rate HZ]\n"
    "        [--mass-kg M] [--hover-s S] [--climb-s S] [--climb-factor F] [--force-N F]\n"
    "        [--force-at-s S] [--force-s S] [--accel-res R] [--gyro-res R] [--wait-s S]\n"
    "        [--clock-hz HZ] [--hand-target-m X] [--hand-at-s S] [--hand-s S]\n";

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "-h" || a == "--help") {
      std::fputs(kUsage, stdout);
      std::exit(0);
    }
    if (i + 1 >= argc) {
      std::fprintf(stderr, "lcm_test_client: %s needs a value\n%s", a.c_str(), kUsage);
      std::exit(2);
    }
    const std::string v = argv[++i];
    char* end = nullptr;
    const double x = std::strtod(v.c_str(), &end);
    const bool num = end != nullptr && *end == '\0' && std::isfinite(x);
    auto need = [&](double lo, double hi) {
      if (!num || x < lo || x > hi) {
        std::fprintf(stderr, "lcm_test_client: %s %s: expected a number in [%g, %g]\n", a.c_str(), v.c_str(), lo, hi);
        std::exit(2);
      }
      return x;
    };
    if (a == "--xml") o.xml = v;
    else if (a == "--lcm-url") o.lcm_url = v;
    else if (a == "--uav") o.uav = static_cast<int>(need(1, 99999));
    else if (a == "--rtf") o.rtf = need(1e-3, 1e3);
    else if (a == "--imu-rate") o.imu_rate_hz = need(1, 1e4);
    else if (a == "--mass-kg") o.mass_kg = need(1e-3, 100);
    else if (a == "--hover-s") o.hover_s = need(0.5, 1e3);
    else if (a == "--climb-s") o.climb_s = need(0.5, 1e3);
    else if (a == "--climb-factor") o.climb_factor = need(1.01, 3);
    else if (a == "--force-N") o.force_N = need(0.1, 10);
    else if (a == "--force-at-s") o.force_at_s = need(0.3, 1e3);
    else if (a == "--force-s") o.force_s = need(0.3, 1e3);
    else if (a == "--accel-res") o.accel_res = need(1e-9, 1);
    else if (a == "--gyro-res") o.gyro_res = need(1e-9, 1);
    else if (a == "--wait-s") o.wait_s = need(0.1, 600);
    else if (a == "--clock-hz") o.clock_hz = static_cast<int>(need(0, 10000));
    else if (a == "--hand-target-m") o.hand_target_m = need(0, 0.06);
    else if (a == "--hand-at-s") o.hand_at_s = need(0.3, 1e3);
    else if (a == "--hand-s") o.hand_s = need(0.3, 1e3);
    else {
      std::fprintf(stderr, "lcm_test_client: unknown argument %s\n%s", a.c_str(), kUsage);
      std::exit(2);
    }
  }
  if (o.xml.empty()) {
    std::fprintf(stderr, "lcm_test_client: --xml FILE is required\n%s", kUsage);
    std::exit(2);
  }
  return o;
}

struct Check {
  std::string name;
  bool pass = false;
  std::string detail;
};

std::string xmlEscape(const std::string& s) {
  std::string o;
  for (char c : s) {
    switch (c) {
      case '&': o += "&amp;"; break;
      case '<': o += "&lt;"; break;
      case '>': o += "&gt;"; break;
      case '"': o += "&quot;"; break;
      default: o += c;
    }
  }
  return o;
}

void writeXml(const std::string& path, const std::vector<Check>& checks, double wall_s) {
  int failures = 0;
  for (const Check& c : checks) failures += c.pass ? 0 : 1;
  std::ofstream f(path);
  f << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
  f << "<testsuite name=\"sim_node_netns\" tests=\"" << checks.size() << "\" failures=\"" << failures
    << "\" errors=\"0\" time=\"" << wall_s << "\">\n";
  for (const Check& c : checks) {
    f << "  <testcase classname=\"sim_node_netns\" name=\"" << xmlEscape(c.name) << "\">\n";
    if (!c.pass) f << "    <failure message=\"" << xmlEscape(c.detail) << "\"/>\n";
    f << "    <system-out>" << xmlEscape(c.detail) << "</system-out>\n  </testcase>\n";
  }
  f << "</testsuite>\n";
}

bool onGrid(double v, double res) {
  const double code = v / res;
  return std::fabs(code - std::round(code)) <= 1e-6 * std::max(1.0, std::fabs(code));
}

struct Sample {
  double t;  // simulated seconds since the first IMU sample
  double v;
};

double meanOver(const std::vector<Sample>& s, double t0, double t1, int* n = nullptr) {
  double sum = 0.0;
  int k = 0;
  for (const Sample& x : s) {
    if (x.t >= t0 && x.t < t1) {
      sum += x.v;
      ++k;
    }
  }
  if (n) *n = k;
  return k > 0 ? sum / k : std::nan("");
}

class Client {
 public:
  struct Ports {
    lcm::LCM *imu, *mocap, *dev_down, *uav_up, *dev_up;
  };
  Client(const Options& o, const Ports& p) : o_(o), p_(p) {
    imu_ch_ = ll::channelName(ll::Link::kImu, UavId(o.uav));
    mocap_ch_ = ll::channelName(ll::Link::kMocap, UavId(o.uav));
    rotor_ch_ = ll::channelName(ll::Link::kRotorCommand, UavId(o.uav));
    force_ch_ = ll::channelName(ll::Link::kHapticForce);
    hover_N_ = o.mass_kg * st::core::kGravity_mps2 / 4.0;
    imu_limits_.accel_resolution_mps2 = o.accel_res;
    imu_limits_.gyro_resolution_rps = o.gyro_res;
    p_.imu->subscribe(imu_ch_, &Client::onImu, this);
    p_.mocap->subscribe(mocap_ch_, &Client::onMocap, this);
    p_.dev_down->subscribe(ll::channelName(ll::Link::kHapticState), &Client::onHaptic, this);
    hand_ch_ = ll::channelName(ll::Link::kHandTarget);
    if (o.clock_hz > 0) p_.dev_down->subscribe(ll::channelName(ll::Link::kSimClock), &Client::onClock, this);
  }

  void onClock(const lcm::ReceiveBuffer* rbuf, const std::string&) {
    const auto wall = Clock::now();
    msg::sim_clock_t m;
    ll::SimClockSample c;
    if (!ll::decodeLcm(rbuf->data, rbuf->data_size, &m) || ll::fromLcm(m, &c) != st::core::Rejection::kNone) {
      ++clock_bad_;
      return;
    }
    if (clock_n_ == 0) clock_wall0_ = wall;
    const double wall_s = std::chrono::duration<double>(wall - clock_wall0_).count();
    if (clock_n_ > 0) {
      if (c.sim_time_ns <= clock_last_ns_) ++clock_backwards_;
      if (c.seq == clock_last_seq_ + 1) {
        if (c.sim_time_ns - clock_last_ns_ != 1000000000LL / o_.clock_hz) ++clock_bad_step_;
      } else if (c.seq > clock_last_seq_) {
        clock_gaps_ += c.seq - clock_last_seq_ - 1;
      }
    }
    clock_last_ns_ = c.sim_time_ns;
    clock_last_seq_ = c.seq;
    ++clock_n_;
    // The rate over the wall clock, from 0.5 s after the first message on, during the flight.
    if (wall_s >= 0.5 && started_ && t_last_ < endTime_s()) {
      if (clock_rate_n_ == 0) clock_rate_w0_ = wall_s;
      clock_rate_w1_ = wall_s;
      ++clock_rate_n_;
    }
  }

  // The "operator": HAND_TARGET at 50 Hz of simulated time (every 0.02 s of device time).
  void sendHand(double t) {
    if (o_.hand_target_m <= 0.0 || t < o_.hand_at_s || nan_sent_) return;
    if (t < next_hand_s_) return;
    next_hand_s_ = t + 0.02;
    msg::hand_target_t h{};
    h.utime = 0;
    h.seq = ++hand_seq_;
    h.active = 1;
    const double t_back = o_.hand_at_s + o_.hand_s;
    if (t < t_back) {
      h.target_m[0] = o_.hand_target_m;
    } else if (t >= t_back + 1.0) {
      h.target_m[0] = std::nan("");  // must be rejected, counted, never applied
      nan_sent_ = true;
    }
    p_.dev_up->publish(hand_ch_, &h);
  }

  double endTime_s() const { return o_.hover_s + o_.climb_s; }
  bool started() const { return started_; }
  double simTime_s() const { return t_last_; }

  void onImu(const lcm::ReceiveBuffer* rbuf, const std::string&) {
    const auto wall = Clock::now();
    msg::imu_t m;
    if (!ll::decodeLcm(rbuf->data, rbuf->data_size, &m)) {
      ++imu_bad_;
      return;
    }
    st::wire::ImuSample s;
    if (ll::fromLcm(m, UavId(o_.uav), imu_limits_, &s) != st::core::Rejection::kNone) {
      ++imu_bad_;
      return;
    }
    if (!started_) {
      started_ = true;
      utime0_ = m.utime;
      wall0_ = wall;
    }
    const double t = ll::fromUtime(m.utime - utime0_);
    if (imu_n_ > 0) {
      const std::int64_t d = m.utime - last_imu_utime_;
      const std::int64_t want = std::llround(1e6 / o_.imu_rate_hz);
      if (d != want) ++imu_stamp_gaps_;
    }
    last_imu_utime_ = m.utime;
    t_last_ = t;
    ++imu_n_;
    // IMU rate over the wall clock, from 0.5 s after the first sample to the end of the flight.
    const double wall_s = std::chrono::duration<double>(wall - wall0_).count();
    if (wall_s >= 0.5 && t < endTime_s()) {
      if (rate_n_ == 0) rate_w0_ = wall_s;
      rate_w1_ = wall_s;
      ++rate_n_;
    }
    for (int i = 0; i < 3; ++i) {
      if (!onGrid(s.accel_body_mps2(i), o_.accel_res) || !onGrid(s.gyro_body_rps(i), o_.gyro_res)) ++off_grid_;
    }
    accel_z_.push_back({t, s.accel_body_mps2.z()});
    if (t >= endTime_s()) return;
    // The "attitude loop": one command per IMU sample.
    msg::rotor_command_t c{};
    c.utime = m.utime;
    c.uav_id = o_.uav;
    c.seq = ++rotor_seq_;
    const double f = t < o_.hover_s ? hover_N_ : o_.climb_factor * hover_N_;
    for (double& x : c.rotor_force_N) x = f;
    p_.uav_up->publish(rotor_ch_, &c);
  }

  void onMocap(const lcm::ReceiveBuffer* rbuf, const std::string&) {
    msg::mocap_t m;
    st::wire::MocapSample s;
    if (!ll::decodeLcm(rbuf->data, rbuf->data_size, &m) ||
        ll::fromLcm(m, UavId(o_.uav), wire::MocapLimits{}, &s) != st::core::Rejection::kNone) {
      ++mocap_bad_;
      return;
    }
    if (!started_) return;
    mocap_z_.push_back({ll::fromUtime(m.utime - utime0_), s.pos_ned_m.z()});
  }

  void onHaptic(const lcm::ReceiveBuffer* rbuf, const std::string&) {
    msg::haptic_state_t m;
    ll::HapticDeviceState s;
    if (!ll::decodeLcm(rbuf->data, rbuf->data_size, &m) ||
        ll::fromLcm(m, ll::HapticStateLimits{}, &s) != st::core::Rejection::kNone) {
      ++haptic_bad_;
      return;
    }
    if (!started_) return;
    const double t = ll::fromUtime(m.utime - utime0_);
    ++haptic_n_;
    q_x_.push_back({t, s.q_m.x()});
    sendHand(t);
    const bool on = t >= o_.force_at_s && t < o_.force_at_s + o_.force_s;
    // Applied force as reported, once the command had 50 ms to arrive.
    if (t >= o_.force_at_s + 0.05 && t < o_.force_at_s + o_.force_s) {
      ++applied_window_;
      if (std::fabs(s.applied_force_N.x() - o_.force_N) < 1e-9) ++applied_ok_;
    }
    if (t >= endTime_s()) return;
    // The "master loop": one command per device state.
    msg::haptic_force_t f{};
    f.utime = m.utime;
    f.seq = ++force_seq_;
    f.force_N[0] = on ? o_.force_N : 0.0;
    p_.dev_up->publish(force_ch_, &f);
  }

  std::vector<Check> evaluate() const {
    std::vector<Check> out;
    char buf[512];
    {  // imu_rate
      const double window = rate_w1_ - rate_w0_;
      const double achieved = window > 0 ? (rate_n_ - 1) / window : 0.0;
      const double expected = o_.imu_rate_hz * o_.rtf;
      const bool ok = rate_n_ > 10 && std::fabs(achieved - expected) <= 0.10 * expected;
      std::snprintf(buf, sizeof buf, "IMU %s: %.1f Hz over %.2f s wall (%d msgs), expected %.1f Hz (rate %.0f x rtf %.3f) +-10%%",
                    imu_ch_.c_str(), achieved, window, rate_n_, expected, o_.imu_rate_hz, o_.rtf);
      out.push_back({"imu_rate", ok, buf});
    }
    {  // imu_values
      const bool ok = imu_n_ > 0 && imu_bad_ == 0 && off_grid_ == 0 && imu_stamp_gaps_ == 0;
      std::snprintf(buf, sizeof buf, "%d IMU samples: %d rejected by validation, %d values off the quantisation grid "
                    "(accel %.6g, gyro %.6g), %d stamp steps != 1/rate",
                    imu_n_, imu_bad_, off_grid_, o_.accel_res, o_.gyro_res, imu_stamp_gaps_);
      out.push_back({"imu_values", ok, buf});
    }
    {  // mocap_received
      const double span = mocap_z_.empty() ? 0.0 : mocap_z_.back().t - mocap_z_.front().t;
      const bool ok = mocap_z_.size() > 10 && mocap_bad_ == 0;
      std::snprintf(buf, sizeof buf, "%zu mocap samples on %s over %.2f s sim (%.1f Hz), %d rejected", mocap_z_.size(),
                    mocap_ch_.c_str(), span, span > 0 ? (mocap_z_.size() - 1) / span : 0.0, mocap_bad_);
      out.push_back({"mocap_received", ok, buf});
    }
    const double z_start = meanOver(mocap_z_, 0.0, 0.2);
    const double z_hover = meanOver(mocap_z_, o_.hover_s - 0.2, o_.hover_s);
    const double z_end = meanOver(mocap_z_, endTime_s() - 0.2, endTime_s());
    {  // hover_holds
      const double drift = z_hover - z_start;
      const bool ok = std::isfinite(drift) && std::fabs(drift) < 0.2;
      std::snprintf(buf, sizeof buf, "hover thrust %.4f N/rotor (m = %.3f kg): z %.4f -> %.4f m over %.1f s (drift %.4f m, limit 0.2)",
                    hover_N_, o_.mass_kg, z_start, z_hover, o_.hover_s, drift);
      out.push_back({"hover_holds", ok, buf});
    }
    {  // climbs
      const double climb = z_hover - z_end;  // NED: up is -z
      const double a = (o_.climb_factor - 1.0) * st::core::kGravity_mps2;
      const double predicted = 0.5 * a * o_.climb_s * o_.climb_s;
      const double az_hover = meanOver(accel_z_, 0.5, o_.hover_s);
      const double az_climb = meanOver(accel_z_, o_.hover_s + 0.3, endTime_s());
      const double daz = az_hover - az_climb;
      const bool ok = std::isfinite(climb) && climb > 0.25 * predicted && std::isfinite(daz) && std::fabs(daz - a) < 0.3 * a;
      std::snprintf(buf, sizeof buf, "thrust x%.3f for %.1f s: climbed %.3f m (z %.3f -> %.3f, open-loop prediction %.3f m, need > 25%%); "
                    "IMU specific force z %.3f -> %.3f m/s^2 (change %.3f, expected %.3f +-30%%)",
                    o_.climb_factor, o_.climb_s, climb, z_hover, z_end, predicted, az_hover, az_climb, daz, a);
      out.push_back({"climbs", ok, buf});
    }
    {  // haptic_responds
      const double q_before = meanOver(q_x_, o_.force_at_s - 0.3, o_.force_at_s);
      const double q_during = meanOver(q_x_, o_.force_at_s + o_.force_s - 0.3, o_.force_at_s + o_.force_s);
      const double dq = q_during - q_before;
      const double frac = applied_window_ > 0 ? static_cast<double>(applied_ok_) / applied_window_ : 0.0;
      const bool ok = std::isfinite(dq) && dq > 2e-3 && frac >= 0.9 && haptic_bad_ == 0;
      std::snprintf(buf, sizeof buf, "%d HAPTIC_STATE msgs (%d rejected): %.2f N along +x moved q_x %.2f mm (%.2f -> %.2f mm, need > 2); "
                    "applied force reported in %.1f%% of the window's states (need >= 90%%)",
                    haptic_n_, haptic_bad_, o_.force_N, dq * 1e3, q_before * 1e3, q_during * 1e3, 100.0 * frac);
      out.push_back({"haptic_responds", ok, buf});
    }
    if (o_.clock_hz > 0) {  // sim_clock
      const double window = clock_rate_w1_ - clock_rate_w0_;
      const double achieved = window > 0 ? (clock_rate_n_ - 1) / window : 0.0;
      const double expected = o_.clock_hz * o_.rtf;
      const bool ok = clock_rate_n_ > 10 && std::fabs(achieved - expected) <= 0.10 * expected && clock_bad_ == 0 &&
                      clock_backwards_ == 0 && clock_bad_step_ == 0 && clock_gaps_ <= static_cast<std::uint64_t>(clock_n_ / 100);
      std::snprintf(buf, sizeof buf, "SIM_CLOCK: %d msgs, %.1f Hz over %.2f s wall, expected %.1f Hz (%d x rtf %.3f) +-10%%; "
                    "%d rejected, %d not increasing, %d consecutive steps != %lld ns, %lld lost by seq; last t = %.3f s",
                    clock_n_, achieved, window, expected, o_.clock_hz, o_.rtf, clock_bad_, clock_backwards_, clock_bad_step_,
                    1000000000LL / o_.clock_hz, static_cast<long long>(clock_gaps_), 1e-9 * static_cast<double>(clock_last_ns_));
      out.push_back({"sim_clock", ok, buf});
    }
    if (o_.hand_target_m > 0.0) {  // hand_follows, hand_returns
      const double x = o_.hand_target_m, t_on = o_.hand_at_s, t_back = o_.hand_at_s + o_.hand_s;
      const double q_before = meanOver(q_x_, t_on - 0.3, t_on);
      double t_up = -1.0, t_down = -1.0, q_max = -1.0;
      for (const Sample& q : q_x_) {
        if (q.t >= t_on && q.t < t_back) {
          q_max = std::max(q_max, q.v);
          if (t_up < 0 && q.v > 0.5 * x) t_up = q.t - t_on;
        }
        if (q.t >= t_back && t_down < 0 && q.v < 0.25 * x) t_down = q.t - t_back;
      }
      const double q_end = meanOver(q_x_, t_back + 0.7, t_back + 1.0);
      bool ok = t_up >= 0 && t_up < 1.0 && std::fabs(q_before) < 0.25 * x;
      std::snprintf(buf, sizeof buf, "HAND_TARGET x = %.1f mm from t = %.2f s: q_x %.2f mm before, above half (%.1f mm) after "
                    "%.3f s (need < 1 s), max %.2f mm", 1e3 * x, t_on, 1e3 * q_before, 0.5e3 * x, t_up, 1e3 * q_max);
      out.push_back({"hand_follows", ok, buf});
      ok = t_down >= 0 && t_down < 1.0 && std::fabs(q_end) < 0.25 * x;
      std::snprintf(buf, sizeof buf, "HAND_TARGET back to 0 at t = %.2f s: q_x below a quarter (%.1f mm) after %.3f s "
                    "(need < 1 s), %.2f mm at +0.7..1.0 s; %lld targets sent, then one NaN",
                    t_back, 0.25e3 * x, t_down, 1e3 * q_end, static_cast<long long>(hand_seq_));
      out.push_back({"hand_returns", ok, buf});
    }
    return out;
  }

 private:
  Options o_;
  Ports p_;
  std::string imu_ch_, mocap_ch_, rotor_ch_, force_ch_;
  double hover_N_ = 0.0;
  wire::ImuLimits imu_limits_;
  bool started_ = false;
  std::int64_t utime0_ = 0, last_imu_utime_ = 0, rotor_seq_ = 0, force_seq_ = 0;
  Clock::time_point wall0_;
  double t_last_ = 0.0, rate_w0_ = 0.0, rate_w1_ = 0.0;
  int imu_n_ = 0, imu_bad_ = 0, imu_stamp_gaps_ = 0, off_grid_ = 0, rate_n_ = 0;
  int mocap_bad_ = 0, haptic_bad_ = 0, haptic_n_ = 0, applied_window_ = 0, applied_ok_ = 0;
  std::vector<Sample> accel_z_, mocap_z_, q_x_;
  std::string hand_ch_;
  std::int64_t hand_seq_ = 0;
  double next_hand_s_ = 0.0;
  bool nan_sent_ = false;
  int clock_n_ = 0, clock_bad_ = 0, clock_backwards_ = 0, clock_bad_step_ = 0, clock_rate_n_ = 0;
  std::int64_t clock_last_ns_ = 0;
  std::uint64_t clock_last_seq_ = 0, clock_gaps_ = 0;
  Clock::time_point clock_wall0_;
  double clock_rate_w0_ = 0.0, clock_rate_w1_ = 0.0;
};

}  // namespace

int main(int argc, char** argv) {
  const Options o = parse(argc, argv);
  const auto t_start = Clock::now();
  const std::string base = ll::resolveLcmUrl(o.lcm_url);
  // One instance per distinct URL; the reading ones get the preflight (which subscribes).
  std::map<std::string, std::unique_ptr<lcm::LCM>> inst;
  std::vector<std::pair<lcm::LCM*, std::string>> readers;
  auto open = [&](ll::Port port, bool reads) -> lcm::LCM* {
    const std::string u = ll::portUrl(base, port, UavId(o.uav));
    auto& slot = inst[u];
    if (!slot) slot = std::make_unique<lcm::LCM>(u);
    if (reads && std::none_of(readers.begin(), readers.end(), [&](const auto& r) { return r.second == u; }))
      readers.emplace_back(slot.get(), u);
    return slot.get();
  };
  Client::Ports ports{};
  std::string url;  // named in the "no IMU" message
  try {
    ports = {open(ll::Port::kUavImu, true), open(ll::Port::kUavMocap, true), open(ll::Port::kDeviceDown, true),
             open(ll::Port::kUavUp, false), open(ll::Port::kDeviceUp, false)};
    url = ll::portUrl(base, ll::Port::kUavImu, UavId(o.uav));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "lcm_test_client: %s\n", e.what());
    return 2;
  }
  std::string err;
  for (const auto& r : readers) {
    if (!ll::lcmMulticastPreflight(*r.first, r.second, 2.0, &err)) {
      std::fprintf(stderr, "lcm_test_client: %s\n", err.c_str());
      writeXml(o.xml, {{"lcm_preflight", false, err}}, 0.0);
      return 3;
    }
  }
  std::printf("lcm_test_client: UAV%d reads %s (IMU), %s (mocap), %s (device); writes %s, %s\n", o.uav,
              url.c_str(), ll::portUrl(base, ll::Port::kUavMocap, UavId(o.uav)).c_str(),
              ll::portUrl(base, ll::Port::kDeviceDown).c_str(), ll::portUrl(base, ll::Port::kUavUp, UavId(o.uav)).c_str(),
              ll::portUrl(base, ll::Port::kDeviceUp).c_str());
  Client client(o, ports);
  const double sim_span = client.endTime_s() + 0.3;
  // Wall budget: waiting for the first sample, then the flight at the real-time factor, x2.
  const double budget_s = o.wait_s + 2.0 * sim_span / o.rtf + 2.0;
  while (true) {
    // Wait up to 20 ms for any reading port, then drain those with data.
    std::vector<pollfd> pfd;
    for (const auto& r : readers) pfd.push_back({r.first->getFileno(), POLLIN, 0});
    if (::poll(pfd.data(), pfd.size(), 20) > 0) {
      for (std::size_t k = 0; k < pfd.size(); ++k) {
        if (pfd[k].revents != 0) while (readers[k].first->handleTimeout(0) > 0) {}
      }
    }
    const double wall = std::chrono::duration<double>(Clock::now() - t_start).count();
    if (!client.started() && wall > o.wait_s) {
      const std::string m = "no message on " + ll::channelName(ll::Link::kImu, UavId(o.uav)) + " within " +
                            std::to_string(o.wait_s) + " s (is sim_node running on " + url + "?)";
      std::fprintf(stderr, "lcm_test_client: %s\n", m.c_str());
      writeXml(o.xml, {{"imu_received", false, m}}, wall);
      return 1;
    }
    if (client.started() && client.simTime_s() >= sim_span) break;
    if (wall > budget_s) {
      std::fprintf(stderr, "lcm_test_client: wall budget %.1f s exceeded at sim t = %.3f s\n", budget_s,
                   client.simTime_s());
      break;
    }
  }
  const double wall = std::chrono::duration<double>(Clock::now() - t_start).count();
  const std::vector<Check> checks = client.evaluate();
  int failed = 0;
  for (const Check& c : checks) {
    std::printf("[%s] %s: %s\n", c.pass ? " OK " : "FAIL", c.name.c_str(), c.detail.c_str());
    failed += c.pass ? 0 : 1;
  }
  writeXml(o.xml, checks, wall);
  std::printf("lcm_test_client: %zu checks, %d failed (%.1f s wall), XML %s\n", checks.size(), failed, wall,
              o.xml.c_str());
  return failed == 0 ? 0 : 1;
}
