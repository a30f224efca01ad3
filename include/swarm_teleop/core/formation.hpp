// The connectivity graph G of the VP layer and its desired edge lengths, as data
// (paper Section II-C: "the undirected connectivity graph G, with the N VPs as its nodes";
// N_i := {j | (j, i) in E(G)} of eq. (11); G assumed connected, time invariant and dense
// enough (e.g. rigid) to define the undeformed shape).
//
// Agents are 0-based indices 0..num_agents-1 here (the scenario files use the UAV ids, and the
// loader converts them with core::UavId). Each undirected edge is listed once.
#pragma once

#include "swarm_teleop/core/common.hpp"

#include <vector>

namespace swarm_teleop {
namespace core {

/// One undirected edge (i, j) of G with its desired inter-VP distance d_des (phi^c minimum).
struct Edge {
  int i = 0;               ///< agent index in [0, num_agents)
  int j = 0;               ///< agent index in [0, num_agents), != i
  double desired_m = 1.0;  ///< d_des [m], (0, 1e4]
};

/// One entry of a neighbour list N_i: the neighbour's index and the edge's desired distance.
struct NeighbourRef {
  int j = 0;               ///< neighbour agent index
  double desired_m = 1.0;  ///< d_des of edge (i, j) [m]
  int edge = 0;            ///< index of the edge in Formation::edges
};

struct Formation {
  int num_agents = 0;                         ///< N >= 1
  std::vector<Edge> edges;                    ///< E(G), each undirected edge once
  /// Undeformed shape, NED [m], centred near the origin: empty, or one per agent. When given,
  /// every edge's desired distance must equal ||nominal_i - nominal_j|| (to 1e-6 m).
  std::vector<Vec3> nominal_positions_ned_m;

  /// Throws ParamError naming the problem: "formation.num_agents", "formation.edges[k].i"
  /// (index out of range), "... self loop", "... duplicate of edge m", "...desired_m",
  /// "formation: graph G is disconnected (agent j unreachable from agent 0)",
  /// "formation.nominal_positions_ned_m" size / non-finite / inconsistent with edge k.
  void validate() const;

  /// N_i for every agent (eq. 11), in edge order. Allocates: call once at set-up.
  std::vector<std::vector<NeighbourRef>> neighbourLists() const;
  /// Indices of N_i (allocates).
  std::vector<int> neighbours(int i) const;

  /// Experiment 1: 4 agents on a square of side `edge_m` in the horizontal plane (z = 0),
  /// 4 sides + 2 diagonals (K4, rigid). Agents 0..3 counter-clockwise seen from above
  /// starting at (-e/2, -e/2, 0).
  static Formation square(double edge_m);
  /// Experiment 2: regular tetrahedron of edge `edge_m`, 6 edges (K4), centroid at origin,
  /// base triangle horizontal (z = +h/4, below), apex up (z = -3h/4).
  static Formation tetrahedron(double edge_m);
  /// Any graph given as data; validates (throws ParamError).
  static Formation fromEdges(int num_agents, std::vector<Edge> edges,
                             std::vector<Vec3> nominal_positions_ned_m = {});
  /// Builds the edges from nominal positions and an edge list of index pairs (desired =
  /// nominal distance); validates.
  static Formation fromNominal(std::vector<Vec3> nominal_positions_ned_m,
                               const std::vector<std::pair<int, int>>& pairs);
  /// N >= 3 agents on a horizontal circle with neighbour spacing `spacing_m`; edges to the
  /// next and the next-but-one agent (the squared cycle C_N^2: rigid in the plane, 2N edges
  /// for N >= 5). Chord of a second-neighbour edge ~ 2 spacing for large N.
  static Formation ring(int num_agents, double spacing_m);
  /// N >= 1 agents on a horizontal grid with ceil(sqrt(N)) columns and spacing `spacing_m`;
  /// edges: grid neighbours (N-S, E-W) and both diagonals of every cell whose corners exist
  /// (rigid in the plane, degree <= 8, about 4N edges). Diagonals = sqrt(2) spacing.
  static Formation grid(int num_agents, double spacing_m);
};

}  // namespace core
}  // namespace swarm_teleop
