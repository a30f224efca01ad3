// log.csv's writer (run_log_writer.hpp) against the documented contract (docs/scenarios.md,
// "DIR/log.csv"): the header's columns in the order the page lists them, the row format (t in
// fixed notation with 6 decimals [s], every value the shortest of at most 9 significant digits,
// no "-0"), no output when disabled, and in a short run every row as wide as the header, finite,
// at the first base tick at or after k / rate.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "swarm_teleop/sim/run_log_writer.hpp"
#include "swarm_teleop/sim/run_schedule.hpp"
#include "swarm_teleop/sim/scenario.hpp"
#include "swarm_teleop/sim/scenario_run.hpp"

namespace {

namespace sim = swarm_teleop::sim;
using swarm_teleop::core::Vec3;

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  for (std::string f; std::getline(ss, f, ',');) out.push_back(f);
  return out;
}

/// The column names as docs/scenarios.md lists them for N UAVs: its backquoted names from "t"
/// to the extension "up{i}_*", "_*" being the axes 0..2 and "{i}" each UAV.
std::vector<std::string> documentedColumns(int n) {
  std::ifstream in("docs/scenarios.md");
  std::stringstream page;
  page << in.rdbuf();
  const std::string text = page.str();
  const std::size_t from = text.find("* `DIR/log.csv`");
  const std::size_t to = text.find("* `DIR/summary.json`");
  EXPECT_NE(from, std::string::npos);
  EXPECT_NE(to, std::string::npos);
  const std::string bullet = text.substr(from, to - from);
  const std::regex name("`([A-Za-z]+)(\\{i\\})?(_\\*|_0\\.\\.1)?`");
  std::vector<std::string> shared, per_uav, extension;
  for (std::sregex_iterator it(bullet.begin(), bullet.end(), name), end; it != end; ++it) {
    const std::smatch& m = *it;
    const std::string axes = m[3].str() == "_*" ? "012" : m[3].str() == "_0..1" ? "01" : "";
    const std::string base = m[1].str() + (m[2].matched ? "{i}" : "");
    std::vector<std::string> cols;
    if (axes.empty()) cols.push_back(base);
    for (char a : axes) cols.push_back(base + "_" + a);
    if (base == "up{i}") {
      extension = cols;
      break;  // the last column group; later names are prose
    }
    (m[2].matched ? per_uav : shared).insert((m[2].matched ? per_uav : shared).end(), cols.begin(), cols.end());
  }
  std::vector<std::string> out = shared;
  auto forEachUav = [&](const std::vector<std::string>& group) {
    for (int i = 1; i <= n; ++i)
      for (std::string c : group) out.push_back(c.replace(c.find("{i}"), 3, std::to_string(i)));
  };
  forEachUav(per_uav);
  forEachUav(extension);
  return out;
}

std::string read(std::FILE* f) {
  std::fflush(f);
  std::rewind(f);
  std::string out;
  char buf[65536];
  for (std::size_t k; (k = std::fread(buf, 1, sizeof buf, f)) > 0;) out.append(buf, k);
  return out;
}

std::vector<std::string> runLog(double duration_s, double log_rate_hz) {
  const sim::Scenario sc =
      sim::loadScenario("config/scenarios/free_flight.yaml", {"duration_s=" + std::to_string(duration_s)});
  std::FILE* f = std::tmpfile();
  sim::RunOptions opt;
  opt.log = f;
  opt.log_rate_hz = log_rate_hz;
  sim::runScenario(sc, opt);
  std::vector<std::string> lines;
  std::stringstream ss(read(f));
  std::fclose(f);
  for (std::string l; std::getline(ss, l);) lines.push_back(l);
  return lines;
}

}  // namespace

TEST(RunLogWriter, HeaderIsTheDocumentedColumnsInOrder) {
  for (int n : {1, 3}) {
    const std::vector<std::string> doc = documentedColumns(n);
    EXPECT_EQ(doc.size(), static_cast<std::size_t>(20 + 29 * n));  // t, 6 x 3, E; 8 x 3 + 2 + 3 per UAV
    EXPECT_EQ(split(sim::logHeader(n)), doc) << "N = " << n;
  }
  EXPECT_EQ(split(sim::logHeader(2))[20], "x1_0");
  EXPECT_EQ(split(sim::logHeader(2)).back(), "up2_2");
}

TEST(RunLogWriter, RowFormatIsFixedTimeAndShortestNineDigits) {
  std::string line;
  sim::appendLogTime(&line, 1.25);
  EXPECT_EQ(line, "1.250000");
  line.clear();
  sim::appendLogTime(&line, 2.0 / 3.0);
  EXPECT_EQ(line, "0.666667");
  line.clear();
  for (double v : {-0.0, 0.1, 1.0 / 3.0, -2.5e-7, 123456789012.0, 42.0}) sim::appendLogValue(&line, v);
  EXPECT_EQ(line, ",0,0.1,0.333333333,-2.5e-07,1.23456789e+11,42");
  line.clear();
  sim::appendLogVec3(&line, Vec3(1.0, -0.0, -1.5));
  EXPECT_EQ(line, ",1,0,-1.5");
}

TEST(RunLogWriter, WritesNothingWhenDisabled) {
  std::FILE* f = std::tmpfile();
  {
    const sim::RunLogWriter off(f, 0.0, 2);  // rate 0: no log
    EXPECT_FALSE(off.enabled());
    EXPECT_FALSE(off.due(0, 15000));
    const sim::RunLogWriter none(nullptr, 100.0, 2);
    EXPECT_FALSE(none.enabled());
  }
  EXPECT_EQ(read(f), "");
  {
    const sim::RunLogWriter on(f, 100.0, 2);
    EXPECT_TRUE(on.enabled());
    EXPECT_TRUE(on.due(0, 15000));  // row 0 at tick 0
  }
  EXPECT_EQ(read(f), sim::logHeader(2) + "\n");
  std::fclose(f);
}

TEST(RunLogWriter, EveryRowOfARunIsCompleteFiniteAndOnItsTick) {
  const std::vector<std::string> lines = runLog(0.5, 100.0);
  ASSERT_EQ(lines.size(), 1u + 51u);  // header, t = 0, 0.01, ..., 0.5
  const std::size_t width = split(lines[0]).size();
  const std::regex time_format("^[0-9]+\\.[0-9]{6}$");
  for (std::size_t k = 1; k < lines.size(); ++k) {
    const std::vector<std::string> f = split(lines[k]);
    ASSERT_EQ(f.size(), width) << "row " << k;
    EXPECT_TRUE(std::regex_match(f[0], time_format)) << f[0];
    EXPECT_NEAR(std::atof(f[0].c_str()), 0.01 * static_cast<double>(k - 1), 1e-9);
    for (const std::string& v : f) {
      EXPECT_TRUE(std::isfinite(std::strtod(v.c_str(), nullptr))) << v;
      EXPECT_NE(v, "-0");
    }
  }
  // 7 Hz on the 15 kHz base tick: row k at tick ceil(k * 15000 / 7), row 7 at t = 1 s exactly.
  ASSERT_EQ(sim::RunSchedule::of(sim::loadScenario("config/scenarios/free_flight.yaml")).base_hz, 15000);
  const std::vector<std::string> slow = runLog(1.0, 7.0);
  ASSERT_EQ(slow.size(), 1u + 8u);  // k = 0..7
  for (std::size_t k = 1; k < slow.size(); ++k) {
    const long long tick = (static_cast<long long>(k - 1) * 15000 + 6) / 7;
    EXPECT_NEAR(std::atof(split(slow[k])[0].c_str()), static_cast<double>(tick) / 15000.0, 5e-7) << "row " << k;
  }
}
