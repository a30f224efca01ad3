// Tests of the master <-> UAV link (network_link.hpp, Section II-D): constant delay, jitter
// (FIFO kept), loss, explicit reordering, duplication, count bookkeeping, determinism by seed,
// validation and bad input. PSPM must stay passive whatever this link does; these tests pin
// down what the link does.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <utility>
#include <vector>

#include "core/test_support.hpp"
#include "swarm_teleop/wire/network_link.hpp"

using swarm_teleop::core::testing::expectParamError;
using swarm_teleop::wire::NetworkLink;
using swarm_teleop::wire::NetworkLinkParams;

namespace {

struct Msg {
  std::uint64_t id = 0;
  double sent_s = 0.0;
};

struct Delivery {
  std::uint64_t id;
  double sent_s;
  double polled_s;  // time of the poll that delivered it
  bool operator==(const Delivery& o) const {
    return id == o.id && sent_s == o.sent_s && polled_s == o.polled_s;
  }
};

// Sends n messages, one every send_every ticks of tick_s, polls at every tick, then drains.
// Times are k * tick_s (no accumulation). Returns the deliveries in order.
std::vector<Delivery> runLink(NetworkLink<Msg>& link, std::uint64_t n, long send_every,
                              double tick_s, bool drain = true) {
  std::vector<Delivery> out;
  out.reserve(static_cast<std::size_t>(n) * 2);
  std::uint64_t next = 0;
  for (long k = 0; next < n || (drain && link.inFlight() > 0); ++k) {
    const double t = k * tick_s;
    if (next < n && k % send_every == 0) {
      link.send(t, Msg{next, t});
      ++next;
    }
    link.poll(t, [&](const Msg& m) { out.push_back(Delivery{m.id, m.sent_s, t}); });
  }
  return out;
}

double fiveSigma(double n, double p) { return 5.0 * std::sqrt(n * p * (1.0 - p)); }

}  // namespace

TEST(NetworkLink, DelayOnlyDeliversExactlyDelayLaterInFifoOrder) {
  for (double delay : {0.0, 0.02, 0.137}) {
    NetworkLinkParams p;
    p.delay_s = delay;
    NetworkLink<Msg> link(p, 1);
    const int n = 5000;
    for (int i = 0; i < n; ++i) link.send(i * 0.001, Msg{std::uint64_t(i), i * 0.001});
    int early = 0, exact = 0, wrong = 0;
    for (int i = 0; i < n; ++i) {
      const double due = i * 0.001 + delay;
      early += link.poll(std::nextafter(due, -1.0), [](const Msg&) {});
      std::vector<std::uint64_t> got;
      link.poll(due, [&](const Msg& m) { got.push_back(m.id); });
      if (got.size() == 1 && got[0] == std::uint64_t(i)) {
        ++exact;
      } else {
        ++wrong;
      }
    }
    EXPECT_EQ(early, 0) << delay;
    EXPECT_EQ(exact, n) << delay;
    EXPECT_EQ(wrong, 0) << delay;
    EXPECT_EQ(link.inFlight(), 0u);
    EXPECT_EQ(link.counts().delivered, std::uint64_t(n));
    std::printf("[net] delay %.3f s: %d/%d delivered exactly at send + delay, in order, none "
                "one ulp early\n", delay, exact, n);
  }
}

TEST(NetworkLink, JitterWithoutReorderKeepsFifoAndBoundsLatency) {
  const double delay = 0.02, jitter = 0.03, tick = 1e-4;
  // Fast stream (1 ms << jitter): FIFO clamping is active; slow stream (100 ms): it is not.
  for (long every : {10L, 1000L}) {
    NetworkLinkParams p;
    p.delay_s = delay;
    p.jitter_s = jitter;
    NetworkLink<Msg> link(p, 7);
    const std::uint64_t n = every == 10 ? 100000 : 5000;
    const auto d = runLink(link, n, every, tick);
    ASSERT_EQ(d.size(), n);
    double lo = 1e9, hi = -1e9, mean = 0.0;
    long reordered = 0;
    for (std::size_t i = 0; i < d.size(); ++i) {
      if (i > 0 && d[i].id <= d[i - 1].id) ++reordered;
      const double lat = d[i].polled_s - d[i].sent_s;
      lo = std::min(lo, lat);
      hi = std::max(hi, lat);
      mean += lat / d.size();
    }
    std::printf("[net] jitter %.3f s, send every %.1f ms: %lu msgs, out of order %ld, latency "
                "[%.5f, %.5f] s (bounds [%.3f, %.3f] + poll tick %.4f), mean %.5f s\n",
                jitter, every * tick * 1e3, static_cast<unsigned long>(n), reordered, lo, hi,
                delay, delay + jitter, tick, mean);
    EXPECT_EQ(reordered, 0);
    EXPECT_GE(lo, delay - 1e-12);
    EXPECT_LE(hi, delay + jitter + tick + 1e-12);
    EXPECT_GT(hi, delay + 0.95 * jitter);
    if (every == 1000) {  // no clamping: mean = delay + jitter/2 (+ tick/2 quantisation)
      EXPECT_LT(lo, delay + 0.05 * jitter);  // the jitter really spans its range
      const double se = jitter / std::sqrt(12.0 * n);
      EXPECT_NEAR(mean, delay + jitter / 2 + tick / 2, 5 * se + tick / 2);
    } else {  // clamping raises the latency towards delay + jitter (TCP-like stream)
      EXPECT_GT(mean, delay + jitter / 2 + tick);
    }
  }
}

TEST(NetworkLink, LossFractionMatches) {
  for (double loss : {0.01, 0.1, 0.5}) {
    NetworkLinkParams p;
    p.delay_s = 0.01;
    p.jitter_s = 0.005;
    p.loss = loss;
    NetworkLink<Msg> link(p, 99);
    const std::uint64_t n = 100000;
    const auto d = runLink(link, n, 1, 1e-3);
    const double lost = static_cast<double>(link.counts().lost);
    std::printf("[net] loss %.2f: lost %.0f of %lu (%.4f, 5 sigma = %.0f msgs)\n", loss, lost,
                static_cast<unsigned long>(n), lost / n, fiveSigma(n, loss));
    EXPECT_NEAR(lost, n * loss, fiveSigma(n, loss));
    EXPECT_EQ(d.size(), n - link.counts().lost);
    EXPECT_EQ(link.counts().sent, n);
  }
}

TEST(NetworkLink, ReorderProbabilityGivesOutOfOrderDeliveriesAtTheExpectedRate) {
  const double reorder = 0.05, extra = 0.02, tick = 1e-4;
  NetworkLinkParams p;
  p.delay_s = 0.01;
  p.reorder = reorder;
  p.reorder_extra_s = extra;
  NetworkLink<Msg> link(p, 5);
  const std::uint64_t n = 100000;
  const auto d = runLink(link, n, 10, tick);  // one message per ms
  ASSERT_EQ(d.size(), n);
  // A delivery is out of order when a later-sent message was delivered before it; its depth
  // (how many later messages overtook it) is max id so far - id. With no jitter, a reordered
  // message is overtaken by every in-order message sent within extra (1 + u') after it, i.e.
  // 20-40 of them, 30 on average (depths measured away from the end of the stream, where
  // fewer later messages exist).
  std::uint64_t max_id = 0;
  long ooo = 0, n_depth = 0, depth_min = 1 << 30, depth_max = 0;
  double depth_mean = 0.0;
  for (std::size_t i = 0; i < d.size(); ++i) {
    if (i > 0 && d[i].id < max_id) {
      ++ooo;
      if (d[i].id + 50 <= n) {
        const long depth = static_cast<long>(max_id - d[i].id);
        depth_min = std::min(depth_min, depth);
        depth_max = std::max(depth_max, depth);
        depth_mean += depth;
        ++n_depth;
      }
    }
    max_id = std::max(max_id, d[i].id);
  }
  depth_mean /= std::max(1L, n_depth);
  const double rc = static_cast<double>(link.counts().reordered);
  std::printf("[net] reorder %.2f: reordered %.0f (expected %.0f +- %.0f), out-of-order "
              "deliveries %ld (%.4f of %lu), overtaken by %ld..%ld later msgs, mean %.2f "
              "(expected 20..40, mean 30)\n",
              reorder, rc, n * reorder, fiveSigma(n, reorder), ooo, double(ooo) / n,
              static_cast<unsigned long>(n), depth_min, depth_max, depth_mean);
  EXPECT_NEAR(rc, n * reorder, fiveSigma(n, reorder));
  EXPECT_NEAR(static_cast<double>(ooo), n * reorder, fiveSigma(n, reorder));
  EXPECT_LE(std::abs(static_cast<double>(ooo) - rc), 5.0);  // only the tail can differ
  EXPECT_GE(depth_min, 19);
  EXPECT_LE(depth_max, 40);
  EXPECT_NEAR(depth_mean, 30.0, 1.0);
  // Without reorder (and without jitter), nothing is ever out of order.
  NetworkLinkParams q = p;
  q.reorder = 0.0;
  NetworkLink<Msg> plain(q, 5);
  const auto e = runLink(plain, 10000, 10, tick);
  for (std::size_t i = 1; i < e.size(); ++i) ASSERT_GT(e[i].id, e[i - 1].id);
}

TEST(NetworkLink, DuplicatesCountedAndDeliveredTwice) {
  const double dup = 0.2, lag = 0.005, tick = 1e-5;
  NetworkLinkParams p;
  p.duplicate = dup;
  p.dup_lag_s = lag;
  p.delay_s = 0.003;
  NetworkLink<Msg> link(p, 11);
  const std::uint64_t n = 20000;
  const auto d = runLink(link, n, 100, tick);  // one per ms
  std::map<std::uint64_t, std::vector<double>> times;
  for (const Delivery& x : d) times[x.id].push_back(x.polled_s);
  long twice = 0, other = 0;
  double gap_lo = 1e9, gap_hi = 0.0;
  for (const auto& [id, t] : times) {
    if (t.size() == 2) {
      ++twice;
      gap_lo = std::min(gap_lo, t[1] - t[0]);
      gap_hi = std::max(gap_hi, t[1] - t[0]);
    } else if (t.size() != 1) {
      ++other;
    }
  }
  const double dc = static_cast<double>(link.counts().duplicated);
  std::printf("[net] duplicate %.2f: duplicated %.0f (expected %.0f +- %.0f), ids delivered "
              "twice %ld, other multiplicities %ld, copy lag [%.5f, %.5f] s (expected [%.3f, "
              "%.3f] + tick)\n",
              dup, dc, n * dup, fiveSigma(n, dup), twice, other, gap_lo, gap_hi, lag, 2 * lag);
  EXPECT_EQ(times.size(), n);  // every message delivered (no loss)
  EXPECT_EQ(static_cast<double>(twice), dc);
  EXPECT_EQ(other, 0);
  EXPECT_NEAR(dc, n * dup, fiveSigma(n, dup));
  EXPECT_GE(gap_lo, lag - tick - 1e-12);
  EXPECT_LE(gap_hi, 2 * lag + tick + 1e-12);
  EXPECT_EQ(link.counts().delivered, n + link.counts().duplicated);
}

TEST(NetworkLink, CountsConsistentUnderAllImpairments) {
  NetworkLinkParams p;
  p.delay_s = 0.02;
  p.jitter_s = 0.01;
  p.loss = 0.1;
  p.reorder = 0.1;
  p.reorder_extra_s = 0.015;
  p.duplicate = 0.1;
  p.dup_lag_s = 0.004;
  NetworkLink<Msg> link(p, 2024);
  const std::uint64_t n = 50000;
  std::map<std::uint64_t, int> seen;
  long inconsistent = 0;
  std::uint64_t next = 0;
  for (long k = 0; next < n; ++k) {
    const double t = k * 1e-3;
    link.send(t, Msg{next, t});
    ++next;
    link.poll(t, [&](const Msg& m) { ++seen[m.id]; });
    const auto& c = link.counts();
    if (c.delivered + link.inFlight() != c.sent - c.lost + c.duplicated) ++inconsistent;
  }
  link.poll(std::numeric_limits<double>::infinity(), [&](const Msg& m) { ++seen[m.id]; });
  const auto& c = link.counts();
  std::printf("[net] all impairments: sent %lu lost %lu reordered %lu duplicated %lu delivered "
              "%lu (unique %lu), in flight %lu, inconsistent ticks %ld\n",
              (unsigned long)c.sent, (unsigned long)c.lost, (unsigned long)c.reordered,
              (unsigned long)c.duplicated, (unsigned long)c.delivered,
              (unsigned long)seen.size(), (unsigned long)link.inFlight(), inconsistent);
  EXPECT_EQ(inconsistent, 0);
  EXPECT_EQ(link.inFlight(), 0u);
  EXPECT_EQ(c.sent, n);
  EXPECT_EQ(c.sent, c.lost + seen.size());  // sent = lost + delivered originals
  EXPECT_EQ(c.delivered, c.sent - c.lost + c.duplicated);
  std::uint64_t copies = 0;
  for (const auto& [id, k] : seen) copies += static_cast<std::uint64_t>(k - 1);
  EXPECT_EQ(copies, c.duplicated);
  EXPECT_NEAR(double(c.lost), n * p.loss, fiveSigma(n, p.loss));
  // reorder and duplicate are drawn for the non-lost messages only
  const double kept = double(n - c.lost);
  EXPECT_NEAR(double(c.reordered), kept * p.reorder, fiveSigma(kept, p.reorder));
  EXPECT_NEAR(double(c.duplicated), kept * p.duplicate, fiveSigma(kept, p.duplicate));
}

TEST(NetworkLink, DeterministicBySeed) {
  NetworkLinkParams p;
  p.delay_s = 0.01;
  p.jitter_s = 0.02;
  p.loss = 0.05;
  p.reorder = 0.1;
  p.duplicate = 0.05;
  NetworkLink<Msg> a(p, 42), b(p, 42), c(p, 43);
  const auto da = runLink(a, 20000, 1, 1e-3);
  const auto db = runLink(b, 20000, 1, 1e-3);
  const auto dc = runLink(c, 20000, 1, 1e-3);
  EXPECT_TRUE(da == db);
  EXPECT_FALSE(da == dc);
  std::size_t same_prefix = 0;
  while (same_prefix < std::min(da.size(), dc.size()) && da[same_prefix] == dc[same_prefix]) {
    ++same_prefix;
  }
  std::printf("[net] seed 42 twice: %zu vs %zu deliveries, identical: %s; seed 43: %zu "
              "deliveries, first difference at delivery %zu\n",
              da.size(), db.size(), da == db ? "yes" : "no", dc.size(), same_prefix);
}

// Gilbert's chain: the long-run loss is `loss`, the mean burst is burst_len messages, and the
// bursts are real (much longer than independent losses of the same rate would give).
TEST(NetworkLink, BurstLossKeepsTheRateAndTheMeanBurstLength) {
  for (const auto& [loss, burst] : std::vector<std::pair<double, double>>{{0.25, 10.0}, {0.5, 20.0}, {0.1, 3.0}}) {
    NetworkLinkParams p;
    p.loss = loss;
    p.burst_len = burst;
    NetworkLink<Msg> link(p, 7);
    const std::uint64_t n = 400000;
    const auto d = runLink(link, n, 1, 1e-3);
    std::vector<bool> got(n, false);
    for (const auto& x : d) got[x.id] = true;
    std::uint64_t bursts = 0, lost = 0;
    for (std::uint64_t k = 0; k < n; ++k) {
      if (got[k]) continue;
      ++lost;
      if (k == 0 || got[k - 1]) ++bursts;
    }
    const double rate = static_cast<double>(lost) / n, mean_burst = static_cast<double>(lost) / bursts;
    std::printf("[net] burst loss %.2f / %.0f: rate %.4f, mean burst %.2f messages (%lu bursts)\n", loss, burst, rate,
                mean_burst, static_cast<unsigned long>(bursts));
    EXPECT_EQ(lost, link.counts().lost);
    EXPECT_NEAR(rate, loss, 0.02 * std::max(1.0, burst / 5.0));  // correlated: wider than 5 sigma of iid
    EXPECT_NEAR(mean_burst, burst, 0.05 * burst);
    EXPECT_GT(mean_burst, 2.0 / (1.0 - loss));  // independent losses: mean run 1 / (1 - loss)
  }
  // burst_len 1 is the independent model, draw for draw (the same stream as before the key).
  NetworkLinkParams a, b;
  a.loss = b.loss = 0.3;
  b.burst_len = 1.0;
  NetworkLink<Msg> la(a, 5), lb(b, 5);
  EXPECT_EQ(runLink(la, 5000, 1, 1e-3), runLink(lb, 5000, 1, 1e-3));
}

// An outage loses exactly what is sent in [at, at + length), with no random draw for it.
TEST(NetworkLink, OutageLosesExactlyItsWindow) {
  NetworkLinkParams p;
  p.delay_s = 0.05;
  p.outage_at_s = 1.0;
  p.outage_s = 0.5;
  NetworkLink<Msg> link(p, 3);
  const auto d = runLink(link, 3000, 1, 1e-3);  // sent at k ms, k = 0..2999
  std::uint64_t in_window = 0;
  for (const auto& x : d) in_window += x.sent_s >= 1.0 - 1e-12 && x.sent_s < 1.5 - 1e-12;
  EXPECT_EQ(in_window, 0u);
  EXPECT_EQ(link.counts().outage_lost, 500u);
  EXPECT_EQ(link.counts().lost, 500u);
  EXPECT_EQ(d.size(), 2500u);
  for (const auto& x : d) {  // the others untouched: delivered at the first poll tick after the delay
    EXPECT_GE(x.polled_s - x.sent_s, 0.05 - 1e-9);
    EXPECT_LE(x.polled_s - x.sent_s, 0.05 + 1e-3 + 1e-9);
  }
}

TEST(NetworkLink, ValidationNamesTheKey) {
  const auto bad = [](auto edit, const char* key) {
    NetworkLinkParams p;
    edit(p);
    expectParamError([&] { p.validate(); }, key);
    expectParamError([&] { NetworkLink<Msg> l(p, 1); }, key);
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  bad([](NetworkLinkParams& p) { p.delay_s = -0.001; }, "network.delay_s");
  bad([](NetworkLinkParams& p) { p.delay_s = 10.5; }, "network.delay_s");
  bad([&](NetworkLinkParams& p) { p.delay_s = nan; }, "network.delay_s");
  bad([](NetworkLinkParams& p) { p.jitter_s = -1.0; }, "network.jitter_s");
  bad([](NetworkLinkParams& p) { p.jitter_s = 11.0; }, "network.jitter_s");
  bad([](NetworkLinkParams& p) { p.loss = -0.1; }, "network.loss");
  bad([](NetworkLinkParams& p) { p.loss = 1.0; }, "network.loss");
  bad([&](NetworkLinkParams& p) { p.loss = nan; }, "network.loss");
  bad([](NetworkLinkParams& p) { p.reorder = -0.1; }, "network.reorder");
  bad([](NetworkLinkParams& p) { p.reorder = 1.1; }, "network.reorder");
  bad([](NetworkLinkParams& p) { p.reorder_extra_s = 0.0; }, "network.reorder_extra_s");
  bad([](NetworkLinkParams& p) { p.reorder_extra_s = 10.5; }, "network.reorder_extra_s");
  bad([](NetworkLinkParams& p) { p.duplicate = -0.01; }, "network.duplicate");
  bad([&](NetworkLinkParams& p) { p.duplicate = nan; }, "network.duplicate");
  bad([](NetworkLinkParams& p) { p.duplicate = 1.01; }, "network.duplicate");
  bad([](NetworkLinkParams& p) { p.dup_lag_s = 0.0; }, "network.dup_lag_s");
  bad([](NetworkLinkParams& p) { p.dup_lag_s = 11.0; }, "network.dup_lag_s");
  bad([](NetworkLinkParams& p) { p.burst_len = 0.5; }, "network.burst_len");
  bad([&](NetworkLinkParams& p) { p.burst_len = nan; }, "network.burst_len");
  bad([](NetworkLinkParams& p) { p.burst_len = 5.0, p.loss = 0.6; }, "network.loss (with burst_len > 1)");
  bad([](NetworkLinkParams& p) { p.outage_at_s = -1.0; }, "network.outage_at_s");
  bad([&](NetworkLinkParams& p) { p.outage_s = nan; }, "network.outage_s");
  // Edges are accepted.
  NetworkLinkParams ok;
  ok.delay_s = 10.0;
  ok.jitter_s = 10.0;
  ok.loss = 0.99;
  ok.reorder = 1.0;
  ok.reorder_extra_s = 10.0;
  ok.duplicate = 1.0;
  ok.dup_lag_s = 10.0;
  EXPECT_NO_THROW(NetworkLink<Msg>(ok, 1));
}

TEST(NetworkLink, NonFiniteTimesRefusedAndCounted) {
  NetworkLinkParams p;
  p.delay_s = 0.01;
  NetworkLink<Msg> link(p, 3);
  link.send(0.0, Msg{0, 0.0});
  link.send(std::nan(""), Msg{1, 0.0});
  link.send(std::numeric_limits<double>::infinity(), Msg{2, 0.0});
  link.send(0.001, Msg{3, 0.001});
  EXPECT_EQ(link.counts().sent, 2u);
  EXPECT_EQ(link.inFlight(), 2u);
  EXPECT_EQ(link.poll(std::nan(""), [](const Msg&) {}), 0);
  EXPECT_EQ(link.health().non_finite, 3u);
  EXPECT_EQ(link.health().accepted, 2u);
  // The refused Inf did not block the in-order stream: both good messages arrive on time.
  std::vector<std::uint64_t> got;
  link.poll(0.011, [&](const Msg& m) { got.push_back(m.id); });
  EXPECT_EQ(got, (std::vector<std::uint64_t>{0, 3}));
}
