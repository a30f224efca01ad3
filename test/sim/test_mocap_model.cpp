// MocapModel (sim/mocap_model.hpp): the external motion-tracking system of Section III-A/C,
// a pose sampler at its own rate with fixed latency, Gaussian noise and optional dropouts.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include "core/test_support.hpp"
#include "swarm_teleop/core/rotation.hpp"
#include "swarm_teleop/sim/mocap_model.hpp"

using swarm_teleop::core::eulerFromRotation;
using swarm_teleop::core::Mat3;
using swarm_teleop::core::RigidBodyState;
using swarm_teleop::core::rotationFromEuler;
using swarm_teleop::core::Vec3;
using swarm_teleop::core::testing::expectParamError;
using swarm_teleop::sim::MocapModel;
using swarm_teleop::sim::MocapParams;
using swarm_teleop::sim::MocapSample;

namespace {

constexpr double kPhysDt = 1e-3;  // 1 kHz physics

RigidBodyState stateAt(double t) {
  RigidBodyState s;
  s.pos_ned_m = Vec3(std::sin(t), 0.5 * t, -1.0 - 0.1 * std::cos(2.0 * t));
  s.R_body_to_ned = rotationFromEuler(Vec3(0.1 * std::sin(t), -0.05, 0.3 * t));
  return s;
}

MocapParams noiseless() {
  MocapParams p;
  p.position_noise_std_m = 0.0;
  p.attitude_noise_std_rad = 0.0;
  return p;
}

}  // namespace

TEST(MocapModel, ParamValidationNamesTheKey) {
  EXPECT_NO_THROW(MocapParams{}.validate());
  auto bad = [](auto mutate, const char* key) {
    MocapParams p;
    mutate(p);
    expectParamError([&] { p.validate(); }, key);
    expectParamError([&] { MocapModel m(p, 1); }, key);
  };
  bad([](MocapParams& p) { p.rate_hz = 0.5; }, "mocap.rate_hz");
  bad([](MocapParams& p) { p.rate_hz = 2000.0; }, "mocap.rate_hz");
  bad([](MocapParams& p) { p.latency_s = -0.001; }, "mocap.latency_s");
  bad([](MocapParams& p) { p.position_noise_std_m = 0.2; }, "mocap.position_noise_std_m");
  bad([](MocapParams& p) { p.attitude_noise_std_rad = std::nan(""); },
      "mocap.attitude_noise_std_rad");
  bad([](MocapParams& p) { p.dropout = 1.0; }, "mocap.dropout");
  bad([](MocapParams& p) { p.dropout = -0.1; }, "mocap.dropout");
}

TEST(MocapModel, RateAndScheduleGridAt1kHz) {
  for (double rate : {120.0, 100.0, 250.0, 333.0, 1000.0, 7.3}) {
    MocapParams p = noiseless();
    p.rate_hz = rate;
    MocapModel m(p, 1);
    int delivered = 0;
    std::uint64_t last_seq = 0;
    double worst_offset = 0.0, min_offset = 1.0;
    const int n_end = 10000;  // 10 s
    for (int n = 0; n <= n_end + 200; ++n) {
      const double t = n * kPhysDt;
      if (n <= n_end) m.observe(t, stateAt(t));
      MocapSample s;
      if (m.poll(t, &s)) {
        ++delivered;
        EXPECT_EQ(s.seq, last_seq + 1);  // no drops, no misses at 1 kHz
        last_seq = s.seq;
        const double offset = s.stamp_s - static_cast<double>(s.seq - 1) / rate;
        worst_offset = std::max(worst_offset, offset);
        min_offset = std::min(min_offset, offset);
        EXPECT_LT((s.pos_ned_m - stateAt(s.stamp_s).pos_ned_m).norm(), 1e-12);
      }
    }
    EXPECT_NEAR(delivered, 10.0 * rate, 1.0) << "rate " << rate;
    EXPECT_EQ(static_cast<std::uint64_t>(delivered), m.samplesTaken());
    EXPECT_EQ(m.skipped(), 0u);
    EXPECT_GE(min_offset, -1e-9);
    EXPECT_LT(worst_offset, kPhysDt);
    std::printf("rate %.1f Hz: %d samples in 10 s (expected %.1f +- 1), stamp - k/rate in "
                "[%.2e, %.2e] s\n",
                rate, delivered, 10.0 * rate, min_offset, worst_offset);
  }
}

TEST(MocapModel, LatencyHonoured) {
  // Single sample: not due 1 us before stamp + latency, due at it.
  {
    MocapModel m(noiseless(), 2);
    m.observe(0.0, stateAt(0.0));
    MocapSample s;
    EXPECT_FALSE(m.poll(0.005 - 1e-6, &s));
    ASSERT_TRUE(m.poll(0.005, &s));
    EXPECT_EQ(s.stamp_s, 0.0);
    EXPECT_EQ(s.deliver_s, 0.005);
    EXPECT_FALSE(m.poll(0.006, &s));  // nothing new
  }
  // Streams at 1 kHz: every sample is delivered at the first poll at or after stamp + latency.
  for (double latency : {0.0, 0.005, 0.0123, 0.1}) {
    MocapParams p = noiseless();
    p.latency_s = latency;
    MocapModel m(p, 3);
    int delivered = 0;
    double worst_late = 0.0;
    for (int n = 0; n <= 3000; ++n) {
      const double t = n * kPhysDt;
      m.observe(t, stateAt(t));
      MocapSample s;
      if (m.poll(t, &s)) {
        ++delivered;
        EXPECT_NEAR(s.deliver_s - s.stamp_s, latency, 1e-12);
        EXPECT_GE(t, s.deliver_s - 1e-9);          // never early
        EXPECT_LT(t - s.deliver_s, kPhysDt - 1e-9);  // at the first poll after it is due
        worst_late = std::max(worst_late, t - s.deliver_s);
      }
    }
    EXPECT_EQ(m.skipped(), 0u);
    EXPECT_NEAR(delivered, (3.0 - latency) * p.rate_hz, 1.0);
    std::printf("latency %.4f s: %d delivered in 3 s, worst delivery after due %.2e s\n", latency,
                delivered, worst_late);
  }
}

TEST(MocapModel, NoiseStatistics) {
  constexpr int kN = 60000;
  MocapParams p;  // default noise 0.5 mm, 2 mrad
  p.rate_hz = 1000.0;
  p.latency_s = 0.0;
  MocapModel m(p, 4);
  RigidBodyState truth;
  truth.pos_ned_m = Vec3(1.0, -2.0, -1.5);
  truth.R_body_to_ned = rotationFromEuler(Vec3(0.1, -0.2, 0.5));
  const Vec3 rpy_true = eulerFromRotation(truth.R_body_to_ned);
  Vec3 sp = Vec3::Zero(), sp2 = Vec3::Zero(), sr = Vec3::Zero(), sr2 = Vec3::Zero();
  int count = 0;
  for (int n = 0; n < kN; ++n) {
    const double t = n * kPhysDt;
    m.observe(t, truth);
    MocapSample s;
    if (m.poll(t, &s)) {
      const Vec3 ep = s.pos_ned_m - truth.pos_ned_m, er = s.rpy_rad - rpy_true;
      sp += ep, sp2 += ep.cwiseProduct(ep), sr += er, sr2 += er.cwiseProduct(er);
      ++count;
    }
  }
  ASSERT_EQ(count, kN);
  for (int i = 0; i < 3; ++i) {
    const double mp = sp(i) / count, mr = sr(i) / count;
    const double stdp = std::sqrt(sp2(i) / count - mp * mp);
    const double stdr = std::sqrt(sr2(i) / count - mr * mr);
    EXPECT_NEAR(mp, 0.0, 5.0 * p.position_noise_std_m / std::sqrt(count));
    EXPECT_NEAR(mr, 0.0, 5.0 * p.attitude_noise_std_rad / std::sqrt(count));
    EXPECT_NEAR(stdp, p.position_noise_std_m,
                5.0 * p.position_noise_std_m / std::sqrt(2.0 * count));
    EXPECT_NEAR(stdr, p.attitude_noise_std_rad,
                5.0 * p.attitude_noise_std_rad / std::sqrt(2.0 * count));
    std::printf("axis %d: position noise std %.3e m (param %.1e), mean %+.1e; angle noise std "
                "%.3e rad (param %.1e), mean %+.1e\n",
                i, stdp, p.position_noise_std_m, mp, stdr, p.attitude_noise_std_rad, mr);
  }
}

TEST(MocapModel, DropoutFraction) {
  constexpr int kN = 100000;
  MocapParams p;
  p.rate_hz = 1000.0;
  p.dropout = 0.2;
  MocapParams p0 = p;
  p0.dropout = 0.0;
  MocapModel m(p, 5), m0(p0, 5);
  std::vector<MocapSample> with_drops, without;
  for (int n = 0; n < kN + 20; ++n) {
    const double t = n * kPhysDt;
    if (n < kN) m.observe(t, stateAt(t)), m0.observe(t, stateAt(t));
    MocapSample s;
    if (m.poll(t, &s)) with_drops.push_back(s);
    if (m0.poll(t, &s)) without.push_back(s);
  }
  ASSERT_EQ(m.samplesTaken(), static_cast<std::uint64_t>(kN));
  const double frac = static_cast<double>(m.samplesDropped()) / kN;
  EXPECT_NEAR(frac, p.dropout, 5.0 * std::sqrt(p.dropout * (1.0 - p.dropout) / kN));
  EXPECT_EQ(with_drops.size() + m.samplesDropped(), m.samplesTaken());
  EXPECT_EQ(m0.samplesDropped(), 0u);
  EXPECT_EQ(m.skipped(), 0u);
  // Seq has gaps where samples were dropped, and a delivered sample's noise does not depend on
  // the dropout probability (same seed): it equals the no-dropout sample with the same seq.
  ASSERT_EQ(without.size(), static_cast<size_t>(kN));
  std::uint64_t gaps = 0, prev = 0;
  int mismatched = 0;
  for (const MocapSample& s : with_drops) {
    EXPECT_GT(s.seq, prev);
    gaps += s.seq - prev - 1;
    prev = s.seq;
    const MocapSample& r = without[s.seq - 1];
    mismatched += (s.pos_ned_m != r.pos_ned_m) || (s.rpy_rad != r.rpy_rad);
  }
  EXPECT_EQ(mismatched, 0);
  EXPECT_EQ(gaps + (kN - prev), m.samplesDropped());
  std::printf("dropout %.2f: measured %.4f over %d samples (5 sigma = %.4f)\n", p.dropout, frac,
              kN, 5.0 * std::sqrt(p.dropout * (1.0 - p.dropout) / kN));
}

TEST(MocapModel, PollReturnsNewestDueAndCountsSkipped) {
  MocapModel m(noiseless(), 6);  // 120 Hz, 5 ms
  int n = 0;
  for (; m.samplesTaken() < 10; ++n) m.observe(n * kPhysDt, stateAt(n * kPhysDt));
  const double t_obs = (n - 1) * kPhysDt;
  MocapSample s;
  // At t_obs only the samples whose latency has elapsed are due: all but the newest.
  ASSERT_TRUE(m.poll(t_obs, &s));
  EXPECT_EQ(s.seq, 9u);
  EXPECT_EQ(m.skipped(), 8u);
  ASSERT_TRUE(m.poll(t_obs + 1.0, &s));
  EXPECT_EQ(s.seq, 10u);
  EXPECT_EQ(m.skipped(), 8u);
  EXPECT_FALSE(m.poll(t_obs + 2.0, &s));
  EXPECT_EQ(s.seq, 10u);  // out untouched on false
}

TEST(MocapModel, SlowOffersTakeOneSamplePerOffer) {
  // Offered at 50 Hz, a 120 Hz tracker can only sample what it is shown: one sample per offer,
  // seq = newest covered instant + 1.
  MocapModel m(noiseless(), 7);
  for (int n = 0; n < 50; ++n) m.observe(n * 0.02, stateAt(n * 0.02));
  EXPECT_EQ(m.samplesTaken(), 50u);
  MocapSample s;
  ASSERT_TRUE(m.poll(100.0, &s));
  EXPECT_EQ(s.seq, static_cast<std::uint64_t>(std::floor(49 * 0.02 * 120.0 + 1e-6)) + 1);
  EXPECT_EQ(m.skipped(), 49u);
}

TEST(MocapModel, NoiselessAttitudeMatchesTruth) {
  MocapModel m(noiseless(), 8);
  double worst = 0.0;
  for (int n = 0; n < 2000; ++n) {
    const double t = n * kPhysDt;
    m.observe(t, stateAt(t));
    MocapSample s;
    if (m.poll(t, &s)) {
      const Vec3 rpy = eulerFromRotation(stateAt(s.stamp_s).R_body_to_ned);
      worst = std::max(worst, (s.rpy_rad - rpy).cwiseAbs().maxCoeff());
    }
  }
  EXPECT_LT(worst, 1e-12);
}

TEST(MocapModel, DeterministicBySeed) {
  auto run = [](std::uint64_t seed) {
    MocapParams p;
    p.dropout = 0.1;
    MocapModel m(p, seed);
    std::vector<double> out;
    for (int n = 0; n < 3000; ++n) {
      const double t = n * kPhysDt;
      m.observe(t, stateAt(t));
      MocapSample s;
      if (m.poll(t, &s)) {
        out.push_back(static_cast<double>(s.seq));
        for (int i = 0; i < 3; ++i) out.push_back(s.pos_ned_m(i));
        for (int i = 0; i < 3; ++i) out.push_back(s.rpy_rad(i));
      }
    }
    return out;
  };
  const auto a = run(11), b = run(11), c = run(12);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
}

TEST(MocapModel, BadInputIsCountedAndIgnored) {
  MocapModel m(noiseless(), 9);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  RigidBodyState bad_pos = stateAt(0.0);
  bad_pos.pos_ned_m.x() = nan;
  RigidBodyState bad_R = stateAt(0.0);
  bad_R.R_body_to_ned(1, 1) = inf;
  RigidBodyState not_rotation = stateAt(0.0);
  not_rotation.R_body_to_ned *= 1.1;

  m.observe(0.0, bad_pos);
  m.observe(0.0, bad_R);
  m.observe(nan, stateAt(0.0));
  m.observe(0.0, not_rotation);
  EXPECT_EQ(m.samplesTaken(), 0u);  // the k = 0 instant is still pending
  m.observe(0.0, stateAt(0.0));
  EXPECT_EQ(m.samplesTaken(), 1u);
  m.observe(-0.001, stateAt(0.0));  // time going backwards
  m.observe(2e9, stateAt(0.0));     // beyond the supported clock
  EXPECT_EQ(m.samplesTaken(), 1u);
  MocapSample s;
  EXPECT_FALSE(m.poll(1.0, nullptr));
  EXPECT_FALSE(m.poll(nan, &s));
  ASSERT_TRUE(m.poll(1.0, &s));
  EXPECT_TRUE(s.pos_ned_m.allFinite());
  EXPECT_EQ(s.seq, 1u);
  const auto& h = m.health();
  EXPECT_EQ(h.non_finite, 4u);  // NaN pos, Inf R, NaN time, NaN poll time
  EXPECT_EQ(h.malformed, 2u);   // non-rotation R, null output
  EXPECT_EQ(h.stale, 1u);
  EXPECT_EQ(h.out_of_range, 1u);
  EXPECT_EQ(h.accepted, 1u);
}

// wantsOffer() is exact: a model offered only when it wants gives the same samples, bit for bit,
// as one offered at every physics step, for noisy samples with dropouts at several rates.
TEST(MocapModel, SkippingUnwantedOffersChangesNoSample) {
  for (double rate : {120.0, 100.0, 333.0, 1000.0, 7.3}) {
    MocapParams p;
    p.rate_hz = rate;
    p.dropout = 0.1;
    MocapModel every(p, 9), wanted(p, 9);
    int offers = 0, samples = 0;
    for (int n = 0; n <= 5000; ++n) {
      const double t = n * kPhysDt;
      every.observe(t, stateAt(t));
      if (wanted.wantsOffer(t)) {
        wanted.observe(t, stateAt(t));
        ++offers;
      }
      MocapSample a, b;
      const bool ga = every.poll(t, &a), gb = wanted.poll(t, &b);
      ASSERT_EQ(ga, gb) << "rate " << rate << " t " << t;
      if (!ga) continue;
      ++samples;
      ASSERT_EQ(a.seq, b.seq);
      ASSERT_EQ(a.stamp_s, b.stamp_s);
      for (int i = 0; i < 3; ++i) {
        ASSERT_EQ(a.pos_ned_m(i), b.pos_ned_m(i));
        ASSERT_EQ(a.rpy_rad(i), b.rpy_rad(i));
      }
    }
    EXPECT_EQ(every.samplesTaken(), wanted.samplesTaken());
    EXPECT_EQ(every.samplesDropped(), wanted.samplesDropped());
    EXPECT_GT(samples, 0);
    // At rate < 1 kHz most offers are not wanted: that is the saving.
    if (rate < 500.0) {
      EXPECT_LT(offers, 5001 * rate / 1000.0 + 2) << "rate " << rate;
    }
  }
  // Bad times are always wanted, so that observe() counts them.
  MocapModel m(MocapParams{}, 1);
  EXPECT_TRUE(m.wantsOffer(std::numeric_limits<double>::quiet_NaN()));
  m.observe(1.0, stateAt(1.0));
  EXPECT_FALSE(m.wantsOffer(1.0));
  EXPECT_TRUE(m.wantsOffer(0.5));  // earlier than the last offer: observe() counts it stale
}
