// Formations as data: the shipped YAML files load and satisfy their desired distances, and
// malformed files are rejected with errors that name the file and the key.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>

#include "swarm_teleop/config/formation_yaml.hpp"

using namespace swarm_teleop;

namespace {

std::string writeTemp(const std::string& text) {
  static int n = 0;
  const std::string path = "/tmp/swarm_teleop_test_formation_" + std::to_string(::getpid()) +
                           "_" + std::to_string(n++) + ".yaml";
  std::ofstream(path) << text;
  return path;
}

std::string errorOf(const std::string& text) {
  try {
    config::loadFormationFile(writeTemp(text));
  } catch (const config::ConfigError& e) {
    return e.what();
  }
  return "";
}

void expectShapeMatchesDesired(const core::Formation& f) {
  ASSERT_EQ(static_cast<int>(f.nominal_positions_ned_m.size()), f.num_agents);
  for (const auto& e : f.edges) {
    const double d = (f.nominal_positions_ned_m[e.i] - f.nominal_positions_ned_m[e.j]).norm();
    EXPECT_NEAR(d, e.desired_m, 1e-9) << "edge " << e.i << "-" << e.j;
  }
}

}  // namespace

TEST(FormationYaml, ShippedSquareIsThePapersExperiment1) {
  const auto f = config::loadFormationFile("config/formations/square.yaml");
  EXPECT_EQ(f.num_agents, 4);
  EXPECT_EQ(f.edges.size(), 6u);  // 4 sides + 2 diagonals
  int sides = 0, diagonals = 0;
  for (const auto& e : f.edges) {
    if (std::abs(e.desired_m - 2.0) < 1e-12) ++sides;
    if (std::abs(e.desired_m - 2.0 * std::sqrt(2.0)) < 1e-12) ++diagonals;
  }
  EXPECT_EQ(sides, 4);
  EXPECT_EQ(diagonals, 2);
  expectShapeMatchesDesired(f);
  for (const auto& p : f.nominal_positions_ned_m) EXPECT_NEAR(p.z(), -1.5, 1e-9);  // altitude
}

TEST(FormationYaml, ShippedTetrahedronAndGraphLoad) {
  const auto t = config::loadFormationFile("config/formations/tetrahedron.yaml");
  EXPECT_EQ(t.num_agents, 4);
  EXPECT_EQ(t.edges.size(), 6u);
  expectShapeMatchesDesired(t);
  const auto g = config::loadFormationFile("config/formations/triangle.yaml");
  EXPECT_EQ(g.num_agents, 3);
  EXPECT_EQ(g.edges.size(), 3u);
  EXPECT_EQ(g.edges[0].i, 0);  // 1-based in YAML, 0-based in the core
  EXPECT_EQ(g.edges[0].j, 1);
  expectShapeMatchesDesired(g);
}

TEST(FormationYaml, ErrorsNameTheFileAndTheKey) {
  std::string e = errorOf("formation: {type: square, edge_m: -2}\n");
  EXPECT_NE(e.find("formation.edge_m"), std::string::npos) << e;
  EXPECT_NE(e.find("/tmp/swarm_teleop_test_formation_"), std::string::npos) << e;

  e = errorOf("formation: {type: square, edge_m: 2, edgee: 3}\n");
  EXPECT_NE(e.find("unknown key 'edgee'"), std::string::npos) << e;

  e = errorOf("formation: {type: pentagon, edge_m: 2}\n");
  EXPECT_NE(e.find("formation.type"), std::string::npos) << e;
  EXPECT_NE(e.find("pentagon"), std::string::npos) << e;

  e = errorOf("formation: {type: graph, agents: 3, edges: [{i: 1, j: 4, desired_m: 2}]}\n");
  EXPECT_NE(e.find("formation.edges[0].j"), std::string::npos) << e;

  e = errorOf("formation: {type: graph, agents: 3, edges: [{i: 1, j: 2, desired_m: abc}]}\n");
  EXPECT_NE(e.find("formation.edges[0].desired_m"), std::string::npos) << e;

  e = errorOf("formation: {type: square, edge_m: .nan}\n");
  EXPECT_NE(e.find("finite"), std::string::npos) << e;

  // A disconnected graph is refused by core::Formation::validate(), reported with the file.
  e = errorOf(
      "formation: {type: graph, agents: 4, edges: [{i: 1, j: 2, desired_m: 2},"
      " {i: 3, j: 4, desired_m: 2}]}\n");
  EXPECT_FALSE(e.empty());
  EXPECT_NE(e.find("formation"), std::string::npos) << e;

  e = errorOf("formation: [1, 2\n");
  EXPECT_NE(e.find("syntax"), std::string::npos) << e;
  EXPECT_NE(errorOf("formation: {type: square}\n").find("formation.edge_m: missing"),
            std::string::npos);
  EXPECT_THROW(config::loadFormationFile("/nonexistent/formation.yaml"), config::ConfigError);
}
