// TrackingProbe: the online pairing gives exactly what the offline rule gives on the whole
// streams (nearest VP stamp within 10 ms, earlier on a tie, 1 s settling), whatever the window
// period, with bounded memory, and each edge of the rule holds on both sides.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "swarm_teleop/adapters/tracking_probe.hpp"

using swarm_teleop::core::UavId;

namespace {

using swarm_teleop::adapters::TrackingProbe;
using swarm_teleop::adapters::TrackingProbeParams;
using swarm_teleop::adapters::TrackingWindowUav;
using swarm_teleop::core::Vec3;

struct Stamped {
  double t;
  Vec3 p;
};

// The offline rule, written out directly (as scripts/swarm_figures/flight_data.py does it).
struct Reference {
  double max_error = 0.0;
  unsigned pairs = 0;
};
Reference offline(const std::vector<Stamped>& vps, const std::vector<Stamped>& odoms, double first_odom) {
  Reference r;
  for (const Stamped& o : odoms) {
    if (o.t - first_odom <= 1.0 || vps.empty()) continue;
    const Stamped* best = nullptr;
    for (const Stamped& v : vps) {  // brute force; ties: the earlier (smaller stamp) wins
      if (best == nullptr || std::abs(v.t - o.t) < std::abs(best->t - o.t) ||
          (std::abs(v.t - o.t) == std::abs(best->t - o.t) && v.t < best->t))
        best = &v;
    }
    if (std::abs(best->t - o.t) >= 0.01) continue;
    r.max_error = std::max(r.max_error, (best->p - o.p).norm());
    ++r.pairs;
  }
  return r;
}

struct Flight {
  std::vector<std::vector<Stamped>> vp, odom;  // per UAV
};

// Two streams per UAV at 150 Hz and 120 Hz with stamp jitter, positions a smooth path plus an
// error of a few cm; both start at slightly different times.
Flight makeFlight(int n, double duration, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> jitter(-0.002, 0.002), err(-0.05, 0.05);
  Flight f;
  f.vp.resize(n);
  f.odom.resize(n);
  for (int i = 0; i < n; ++i) {
    auto path = [i](double t) { return Vec3(std::sin(0.3 * t + i), 0.5 * t, -1.0 - 0.1 * i); };
    for (double t = 0.013 * i; t < duration; t += 1.0 / 150) f.vp[i].push_back({t + jitter(rng), path(t)});
    for (double t = 0.007 + 0.011 * i; t < duration; t += 1.0 / 120) {
      const double ts = t + jitter(rng);
      f.odom[i].push_back({ts, path(ts) + Vec3(err(rng), err(rng), err(rng))});
    }
  }
  return f;
}

// Delivers every sample at its stamp plus a random delay (in order per stream, as one TCPROS
// connection delivers), calling process() and takeWindow() every `period` of receipt time.
std::vector<std::vector<TrackingWindowUav>> replay(const Flight& f, TrackingProbe* probe, double period, unsigned seed,
                                                   double max_delay) {
  struct Event {
    double rx;
    int uav;
    bool is_vp;
    Stamped s;
  };
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> delay(0.0, max_delay);
  std::vector<Event> ev;
  for (std::size_t i = 0; i < f.vp.size(); ++i) {
    for (int k = 0; k < 2; ++k) {
      const auto& stream = k == 0 ? f.vp[i] : f.odom[i];
      double last_rx = -1e9;
      for (const Stamped& s : stream) {
        last_rx = std::max(last_rx, s.t + delay(rng));  // per connection: in order
        ev.push_back({last_rx, static_cast<int>(i) + 1, k == 0, s});
      }
    }
  }
  std::stable_sort(ev.begin(), ev.end(), [](const Event& a, const Event& b) { return a.rx < b.rx; });
  std::vector<std::vector<TrackingWindowUav>> windows;
  double next = period;
  for (const Event& e : ev) {
    while (e.rx >= next) {
      probe->process(next);
      windows.push_back(probe->takeWindow());
      next += period;
    }
    if (e.is_vp) {
      probe->addVp(UavId(e.uav), e.s.t, e.s.p);
    } else {
      probe->addOdom(UavId(e.uav), e.s.t, e.s.p);
    }
  }
  for (const double end = next + 1.0; next < end; next += period) {  // the streams stop: all final
    probe->process(next);
    windows.push_back(probe->takeWindow());
  }
  return windows;
}

TEST(TrackingProbe, OnlineWindowsEqualTheOfflineRule) {
  for (unsigned seed : {1u, 2u, 3u}) {
    for (double period : {0.1, 0.013, 1.0}) {
      for (double max_delay : {0.0, 0.03, 0.2}) {
        const int n = 4;
        const Flight f = makeFlight(n, 8.0, seed);
        TrackingProbe probe(n);
        const auto windows = replay(f, &probe, period, seed + 100, max_delay);
        double first = 1e9;
        for (const auto& o : f.odom) first = std::min(first, o.front().t);
        // The probe's first odometry is the first to arrive: without delays the earliest stamp
        // (up to the jitter); the reference settles from the same instant.
        ASSERT_TRUE(probe.hasFirstOdom());
        if (max_delay == 0.0) {
          EXPECT_NEAR(probe.firstOdom_s(), first, 0.005);
        }
        unsigned total = 0;
        for (int i = 0; i < n; ++i) {
          const Reference ref = offline(f.vp[i], f.odom[i], probe.firstOdom_s());
          double mx = 0.0;
          unsigned pairs = 0;
          for (const auto& w : windows) {
            mx = std::max(mx, w[i].max_error_m);
            pairs += w[i].pairs;
          }
          EXPECT_EQ(pairs, ref.pairs) << "seed " << seed << " period " << period << " delay " << max_delay << " uav " << i + 1;
          EXPECT_DOUBLE_EQ(mx, ref.max_error) << "seed " << seed << " period " << period << " uav " << i + 1;
          EXPECT_GT(ref.pairs, 500u);  // the comparison is not vacuous
          total += pairs;
        }
        EXPECT_EQ(probe.totalPairs(), total);
      }
    }
  }
}

TEST(TrackingProbe, GapSettleAndTieEdges) {
  TrackingProbe probe(1);
  probe.addOdom(UavId(1), 0.0, Vec3::Zero());  // first odometry: t = 0
  probe.addVp(UavId(1), 1.0, Vec3(1, 0, 0));
  probe.addOdom(UavId(1), 1.0, Vec3::Zero());  // within the settling (<= 1 s): not paired
  probe.addVp(UavId(1), 2.0, Vec3(2, 0, 0));
  probe.addOdom(UavId(1), 2.0099, Vec3::Zero());  // 9.9 ms from the VP: paired (error 2)
  probe.addVp(UavId(1), 3.0, Vec3(3, 0, 0));
  probe.addOdom(UavId(1), 3.0101, Vec3::Zero());  // 10.1 ms: not paired
  probe.addVp(UavId(1), 4.0, Vec3(4, 0, 0));
  probe.addVp(UavId(1), 4.008, Vec3(40, 0, 0));
  probe.addOdom(UavId(1), 4.004, Vec3::Zero());  // exactly between two VPs: the earlier (error 4)
  probe.addVp(UavId(1), 9.0, Vec3::Zero());
  probe.process(9.0);
  const auto w = probe.takeWindow();
  ASSERT_EQ(w.size(), 1u);
  EXPECT_EQ(w[0].pairs, 2u);
  EXPECT_DOUBLE_EQ(w[0].max_error_m, 4.0);
  EXPECT_DOUBLE_EQ(w[0].last_odom_s, 4.004);
  const auto empty = probe.takeWindow();  // the window was reset
  EXPECT_EQ(empty[0].pairs, 0u);
  EXPECT_EQ(empty[0].max_error_m, 0.0);
}

TEST(TrackingProbe, WaitsForANearerVpThenGivesUpWhenTheStreamStops) {
  TrackingProbe probe(1);
  probe.addOdom(UavId(1), 0.0, Vec3::Zero());
  probe.addVp(UavId(1), 4.995, Vec3(1, 0, 0));
  probe.addOdom(UavId(1), 5.0, Vec3::Zero());
  probe.process(5.1);  // a VP nearer than 5 ms may still arrive: not final yet
  EXPECT_EQ(probe.takeWindow()[0].pairs, 0u);
  probe.addVp(UavId(1), 5.001, Vec3(7, 0, 0));  // it does, out of nothing but its own order
  probe.process(5.2);
  EXPECT_EQ(probe.takeWindow()[0].pairs, 0u);  // still before 5.0 + 10 ms and before 0.5 s
  probe.process(5.51);                         // the VP stream stopped: final after 0.5 s
  const auto w = probe.takeWindow();
  EXPECT_EQ(w[0].pairs, 1u);
  EXPECT_DOUBLE_EQ(w[0].max_error_m, 7.0);
}

TEST(TrackingProbe, OutOfOrderVpIsInsertedInOrder) {
  TrackingProbe probe(1);
  probe.addOdom(UavId(1), 0.0, Vec3::Zero());
  probe.addVp(UavId(1), 2.02, Vec3(5, 0, 0));
  probe.addVp(UavId(1), 2.00, Vec3(1, 0, 0));  // late delivery of an older VP
  probe.addOdom(UavId(1), 2.001, Vec3::Zero());
  probe.addVp(UavId(1), 3.0, Vec3::Zero());
  probe.process(3.0);
  const auto w = probe.takeWindow();
  EXPECT_EQ(w[0].pairs, 1u);
  EXPECT_DOUBLE_EQ(w[0].max_error_m, 1.0);
}

TEST(TrackingProbe, MemoryStaysBoundedAndBadIdsAreCounted) {
  TrackingProbe probe(2);
  for (int k = 0; k < 100000; ++k) probe.addVp(UavId(1), k / 150.0, Vec3::Zero());
  probe.addVp(UavId(0), 1.0, Vec3::Zero());
  probe.addOdom(UavId(3), 1.0, Vec3::Zero());
  EXPECT_EQ(probe.badIds(), 2u);
  EXPECT_FALSE(probe.hasFirstOdom());  // the bad id's odometry is not the first odometry
  // Bounded: a pair far in the past finds no VP (dropped beyond keep_s), none near the end.
  probe.addOdom(UavId(1), 0.0, Vec3::Zero());
  probe.addOdom(UavId(1), 10.0, Vec3::Zero());                  // its VPs were dropped long ago
  probe.addOdom(UavId(1), 100000 / 150.0 - 0.5, Vec3::Zero());  // within keep_s of the newest VP
  probe.process(1e6);
  const auto w = probe.takeWindow();
  EXPECT_EQ(w[0].pairs, 1u);
}

TEST(TrackingProbe, RejectsBadParameters) {
  TrackingProbeParams p;
  p.max_gap_s = 0.0;
  EXPECT_THROW(TrackingProbe(1, p), swarm_teleop::core::ParamError);
  p = {};
  p.final_after_s = 0.005;  // not above the gap: a pair could be final before its nearer VP
  EXPECT_THROW(TrackingProbe(1, p), swarm_teleop::core::ParamError);
  EXPECT_THROW(TrackingProbe(-1), swarm_teleop::core::ParamError);
}

}  // namespace
