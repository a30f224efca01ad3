// The connectivity graph G (Section II-C) as data: validation errors name the problem,
// factories produce connected graphs whose nominal positions realise the desired distances,
// and ring/grid graphs are (infinitesimally) rigid in the plane.
#include "swarm_teleop/core/formation.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <functional>
#include <random>

using namespace swarm_teleop::core;

namespace {

std::string errorOf(const std::function<void()>& f) {
  try { f(); } catch (const ParamError& e) { return e.what(); }
  return "";
}

/// Rank of the planar rigidity matrix (rows = edges, columns = 2N): 2N - 3 <=> the framework
/// at the nominal positions is infinitesimally rigid in the plane.
int planarRigidityRank(const Formation& f) {
  Eigen::MatrixXd R = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(f.edges.size()),
                                            2 * f.num_agents);
  for (std::size_t k = 0; k < f.edges.size(); ++k) {
    const Edge& e = f.edges[k];
    const Vec3 d = f.nominal_positions_ned_m[static_cast<std::size_t>(e.i)] -
                   f.nominal_positions_ned_m[static_cast<std::size_t>(e.j)];
    const auto row = static_cast<Eigen::Index>(k);
    R(row, 2 * e.i) = d.x();
    R(row, 2 * e.i + 1) = d.y();
    R(row, 2 * e.j) = -d.x();
    R(row, 2 * e.j + 1) = -d.y();
  }
  Eigen::FullPivLU<Eigen::MatrixXd> lu(R);
  lu.setThreshold(1e-9);
  return static_cast<int>(lu.rank());
}

void expectNominalConsistent(const Formation& f) {
  ASSERT_EQ(static_cast<int>(f.nominal_positions_ned_m.size()), f.num_agents);
  for (const Edge& e : f.edges) {
    const double d = (f.nominal_positions_ned_m[static_cast<std::size_t>(e.i)] -
                      f.nominal_positions_ned_m[static_cast<std::size_t>(e.j)]).norm();
    EXPECT_NEAR(d, e.desired_m, 1e-12);
  }
}

}  // namespace

TEST(Formation, SquareIsExperimentOne) {
  const Formation f = Formation::square(2.0);
  EXPECT_NO_THROW(f.validate());
  EXPECT_EQ(f.num_agents, 4);
  ASSERT_EQ(f.edges.size(), 6u);
  expectNominalConsistent(f);
  int sides = 0, diagonals = 0;
  for (const Edge& e : f.edges) {
    if (std::abs(e.desired_m - 2.0) < 1e-12) ++sides;
    if (std::abs(e.desired_m - 2.0 * std::sqrt(2.0)) < 1e-12) ++diagonals;
  }
  EXPECT_EQ(sides, 4);
  EXPECT_EQ(diagonals, 2);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(f.neighbours(i).size(), 3u);  // K4
  const auto lists = f.neighbourLists();
  for (int i = 0; i < 4; ++i) {
    for (const NeighbourRef& r : lists[static_cast<std::size_t>(i)]) {
      const Edge& e = f.edges[static_cast<std::size_t>(r.edge)];
      EXPECT_TRUE((e.i == i && e.j == r.j) || (e.j == i && e.i == r.j));
      EXPECT_EQ(e.desired_m, r.desired_m);
    }
  }
  EXPECT_EQ(planarRigidityRank(f), 2 * 4 - 3);
  // Scales with the edge.
  const Formation g = Formation::square(3.5);
  expectNominalConsistent(g);
  EXPECT_NEAR(g.edges[0].desired_m, 3.5, 1e-12);
}

TEST(Formation, TetrahedronIsExperimentTwo) {
  const Formation f = Formation::tetrahedron(2.0);
  EXPECT_EQ(f.num_agents, 4);
  ASSERT_EQ(f.edges.size(), 6u);
  expectNominalConsistent(f);
  for (const Edge& e : f.edges) EXPECT_NEAR(e.desired_m, 2.0, 1e-12);
  Vec3 centroid = Vec3::Zero();
  for (const Vec3& p : f.nominal_positions_ned_m) centroid += p / 4.0;
  EXPECT_LT(centroid.norm(), 1e-12);
  EXPECT_LT(f.nominal_positions_ned_m[3].z(), f.nominal_positions_ned_m[0].z());  // apex up (NED)
}

TEST(Formation, RingAndGridAreConnectedRigidAndSparse) {
  for (int n : {3, 4, 5, 6, 7, 10, 16, 33, 64}) {
    const Formation r = Formation::ring(n, 1.5);
    EXPECT_NO_THROW(r.validate());
    expectNominalConsistent(r);
    EXPECT_EQ(static_cast<int>(r.edges.size()), n == 3 ? 3 : (n == 4 ? 6 : 2 * n)) << n;
    EXPECT_EQ(planarRigidityRank(r), 2 * n - 3) << "ring " << n;
    for (const Edge& e : r.edges) EXPECT_LE(e.desired_m, 2.0 * 1.5 + 1e-12);
  }
  int max_degree = 0;
  for (int n : {1, 2, 3, 4, 5, 7, 9, 10, 17, 30, 64, 100, 256}) {
    const Formation g = Formation::grid(n, 2.0);
    EXPECT_NO_THROW(g.validate());
    expectNominalConsistent(g);
    EXPECT_LE(g.edges.size(), static_cast<std::size_t>(4 * n)) << n;
    for (int i = 0; i < n; ++i) {
      max_degree = std::max(max_degree, static_cast<int>(g.neighbours(i).size()));
    }
    if (n >= 2 && n <= 100) {
      EXPECT_EQ(planarRigidityRank(g), 2 * n - 3) << "grid " << n;
    }
    for (const Edge& e : g.edges) {
      EXPECT_TRUE(std::abs(e.desired_m - 2.0) < 1e-12 ||
                  std::abs(e.desired_m - 2.0 * std::sqrt(2.0)) < 1e-12);
    }
  }
  EXPECT_LE(max_degree, 8);
  std::printf("grid 256: %zu edges, max degree %d\n", Formation::grid(256, 2.0).edges.size(),
              max_degree);
}

TEST(Formation, RandomGraphsFromEdgesValidateAndDisconnectionIsDetected) {
  std::mt19937 rng(31337);
  for (int c = 0; c < 300; ++c) {
    const int n = 2 + static_cast<int>(rng() % 30);
    std::vector<Edge> edges;
    // Random spanning tree + random extra edges.
    for (int v = 1; v < n; ++v) edges.push_back({v, static_cast<int>(rng() % v), 1.0 + (rng() % 100) / 50.0});
    for (int extra = 0; extra < n; ++extra) {
      const int a = static_cast<int>(rng() % n), b = static_cast<int>(rng() % n);
      if (a == b) continue;
      bool dup = false;
      for (const Edge& e : edges) dup |= (e.i == a && e.j == b) || (e.i == b && e.j == a);
      if (!dup) edges.push_back({a, b, 2.0});
    }
    EXPECT_NO_THROW(Formation::fromEdges(n, edges));
    // Remove every edge incident to a random agent: it becomes unreachable.
    const int iso = 1 + static_cast<int>(rng() % (n - 1));
    std::vector<Edge> cut;
    for (const Edge& e : edges) if (e.i != iso && e.j != iso) cut.push_back(e);
    const std::string msg = errorOf([&] { Formation::fromEdges(n, cut); });
    EXPECT_NE(msg.find("disconnected"), std::string::npos) << msg;
    // The first unreachable agent is named; with one isolated agent, it is `iso` unless
    // removing it also disconnected others (then some lower index may be named).
    EXPECT_NE(msg.find("agent "), std::string::npos);
  }
}

TEST(Formation, ValidationErrorsNameTheProblem) {
  auto msg = [](int n, std::vector<Edge> e, std::vector<Vec3> p = {}) {
    return errorOf([&] { Formation::fromEdges(n, std::move(e), std::move(p)); });
  };
  EXPECT_NE(msg(0, {}).find("formation.num_agents"), std::string::npos);
  EXPECT_NE(msg(3, {{0, 1, 1.0}, {1, 3, 1.0}}).find("formation.edges[1].j = 3"), std::string::npos);
  EXPECT_NE(msg(3, {{-1, 1, 1.0}, {1, 2, 1.0}}).find("formation.edges[0].i = -1"), std::string::npos);
  EXPECT_NE(msg(3, {{0, 1, 1.0}, {2, 2, 1.0}}).find("self loop"), std::string::npos);
  EXPECT_NE(msg(3, {{0, 1, 1.0}, {1, 2, 1.0}, {1, 0, 1.0}}).find("formation.edges[2]"), std::string::npos);
  EXPECT_NE(msg(3, {{0, 1, 1.0}, {1, 2, 1.0}, {1, 0, 1.0}}).find("duplicate"), std::string::npos);
  EXPECT_NE(msg(3, {{0, 1, -2.0}, {1, 2, 1.0}}).find("formation.edges[0].desired_m"), std::string::npos);
  EXPECT_NE(msg(3, {{0, 1, std::nan("")}, {1, 2, 1.0}}).find("formation.edges[0].desired_m"),
            std::string::npos);
  EXPECT_NE(msg(4, {{0, 1, 1.0}, {2, 3, 1.0}}).find("disconnected (agent 2"), std::string::npos);
  EXPECT_NE(msg(2, {{0, 1, 1.0}}, {Vec3::Zero()}).find("formation.nominal_positions_ned_m has 1"),
            std::string::npos);
  EXPECT_NE(msg(2, {{0, 1, 1.0}}, {Vec3::Zero(), Vec3(2, 0, 0)}).find("inconsistent"), std::string::npos);
  EXPECT_NE(msg(2, {{0, 1, 1.0}}, {Vec3::Zero(), Vec3(std::nan(""), 0, 0)})
                .find("formation.nominal_positions_ned_m[1]"),
            std::string::npos);
  EXPECT_NO_THROW(Formation::fromEdges(2, {{0, 1, 1.0}}, {Vec3::Zero(), Vec3(0, 1, 0)}));
  EXPECT_NO_THROW(Formation::fromEdges(1, {}));  // a single VP is a (trivially) connected G
  EXPECT_NE(errorOf([] { Formation::square(0.0); }).find("formation.square.edge_m"), std::string::npos);
  EXPECT_NE(errorOf([] { Formation::ring(2, 1.0); }).find("formation.ring.num_agents"), std::string::npos);
  EXPECT_NE(errorOf([] { Formation::grid(4, -1.0); }).find("formation.grid.spacing_m"), std::string::npos);
}
