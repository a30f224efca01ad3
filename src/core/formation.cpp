#include "swarm_teleop/core/formation.hpp"

#include <algorithm>
#include <set>
#include <sstream>
#include <utility>

namespace swarm_teleop {
namespace core {

namespace {
std::string edgeKey(std::size_t k) { return "formation.edges[" + std::to_string(k) + "]"; }
}  // namespace

void Formation::validate() const {
  if (num_agents < 1 || num_agents > 100000) {
    std::ostringstream os;
    os << "formation.num_agents = " << num_agents << " is out of range [1, 100000]";
    throw ParamError(os.str());
  }
  std::set<std::pair<int, int>> seen;
  for (std::size_t k = 0; k < edges.size(); ++k) {
    const Edge& e = edges[k];
    for (int end = 0; end < 2; ++end) {
      const int v = end == 0 ? e.i : e.j;
      if (v < 0 || v >= num_agents) {
        std::ostringstream os;
        os << edgeKey(k) << (end == 0 ? ".i" : ".j") << " = " << v
           << " is out of range [0, " << num_agents - 1 << "] (bad agent index)";
        throw ParamError(os.str());
      }
    }
    if (e.i == e.j) {
      std::ostringstream os;
      os << edgeKey(k) << " = (" << e.i << ", " << e.j << ") is a self loop";
      throw ParamError(os.str());
    }
    const std::pair<int, int> key(std::min(e.i, e.j), std::max(e.i, e.j));
    if (!seen.insert(key).second) {
      std::ostringstream os;
      os << edgeKey(k) << " = (" << e.i << ", " << e.j
         << ") is a duplicate edge (G is undirected: list each edge once)";
      throw ParamError(os.str());
    }
    requireAbove(edgeKey(k) + ".desired_m", e.desired_m, 0.0, 1e4);
  }
  // Connectivity (Section II-C assumes G connected): BFS from agent 0.
  std::vector<std::vector<int>> adj(static_cast<std::size_t>(num_agents));
  for (const Edge& e : edges) {
    adj[static_cast<std::size_t>(e.i)].push_back(e.j);
    adj[static_cast<std::size_t>(e.j)].push_back(e.i);
  }
  std::vector<char> reached(static_cast<std::size_t>(num_agents), 0);
  std::vector<int> queue{0};
  reached[0] = 1;
  for (std::size_t h = 0; h < queue.size(); ++h) {
    for (int n : adj[static_cast<std::size_t>(queue[h])]) {
      if (!reached[static_cast<std::size_t>(n)]) {
        reached[static_cast<std::size_t>(n)] = 1;
        queue.push_back(n);
      }
    }
  }
  if (static_cast<int>(queue.size()) != num_agents) {
    int missing = 0;
    while (reached[static_cast<std::size_t>(missing)]) ++missing;
    std::ostringstream os;
    os << "formation: graph G is disconnected (agent " << missing
       << " is unreachable from agent 0; " << queue.size() << " of " << num_agents
       << " agents reachable)";
    throw ParamError(os.str());
  }
  if (!nominal_positions_ned_m.empty()) {
    if (static_cast<int>(nominal_positions_ned_m.size()) != num_agents) {
      std::ostringstream os;
      os << "formation.nominal_positions_ned_m has " << nominal_positions_ned_m.size()
         << " entries, expected 0 or num_agents = " << num_agents;
      throw ParamError(os.str());
    }
    for (std::size_t a = 0; a < nominal_positions_ned_m.size(); ++a) {
      requireAllInRange("formation.nominal_positions_ned_m[" + std::to_string(a) + "]",
                        nominal_positions_ned_m[a], -1e6, 1e6);
    }
    for (std::size_t k = 0; k < edges.size(); ++k) {
      const Edge& e = edges[k];
      const double d = (nominal_positions_ned_m[static_cast<std::size_t>(e.i)] -
                        nominal_positions_ned_m[static_cast<std::size_t>(e.j)]).norm();
      if (std::abs(d - e.desired_m) > 1e-6 + 1e-9 * e.desired_m) {
        std::ostringstream os;
        os.precision(10);
        os << edgeKey(k) << ".desired_m = " << e.desired_m
           << " is inconsistent with formation.nominal_positions_ned_m (distance " << d
           << " between agents " << e.i << " and " << e.j << ")";
        throw ParamError(os.str());
      }
    }
  }
}

std::vector<std::vector<NeighbourRef>> Formation::neighbourLists() const {
  std::vector<std::vector<NeighbourRef>> out(static_cast<std::size_t>(std::max(num_agents, 0)));
  for (std::size_t k = 0; k < edges.size(); ++k) {
    const Edge& e = edges[k];
    if (e.i < 0 || e.j < 0 || e.i >= num_agents || e.j >= num_agents) continue;
    out[static_cast<std::size_t>(e.i)].push_back({e.j, e.desired_m, static_cast<int>(k)});
    out[static_cast<std::size_t>(e.j)].push_back({e.i, e.desired_m, static_cast<int>(k)});
  }
  return out;
}

std::vector<int> Formation::neighbours(int i) const {
  std::vector<int> out;
  for (const Edge& e : edges) {
    if (e.i == i) out.push_back(e.j);
    if (e.j == i) out.push_back(e.i);
  }
  return out;
}

Formation Formation::fromEdges(int num_agents, std::vector<Edge> edges,
                               std::vector<Vec3> nominal_positions_ned_m) {
  Formation f;
  f.num_agents = num_agents;
  f.edges = std::move(edges);
  f.nominal_positions_ned_m = std::move(nominal_positions_ned_m);
  f.validate();
  return f;
}

Formation Formation::fromNominal(std::vector<Vec3> nominal,
                                 const std::vector<std::pair<int, int>>& pairs) {
  const int n = static_cast<int>(nominal.size());
  std::vector<Edge> edges;
  edges.reserve(pairs.size());
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    const auto& pr = pairs[k];
    double d = 0.0;
    if (pr.first >= 0 && pr.second >= 0 && pr.first < n && pr.second < n) {
      d = (nominal[static_cast<std::size_t>(pr.first)] -
           nominal[static_cast<std::size_t>(pr.second)]).norm();
    }
    edges.push_back({pr.first, pr.second, d});  // validate() names bad indices / zero length
  }
  return fromEdges(n, std::move(edges), std::move(nominal));
}

Formation Formation::square(double edge_m) {
  requireAbove("formation.square.edge_m", edge_m, 0.0, 1e4);
  const double h = 0.5 * edge_m;
  std::vector<Vec3> p = {Vec3(-h, -h, 0.0), Vec3(h, -h, 0.0), Vec3(h, h, 0.0), Vec3(-h, h, 0.0)};
  return fromNominal(std::move(p), {{0, 1}, {1, 2}, {2, 3}, {3, 0}, {0, 2}, {1, 3}});
}

Formation Formation::tetrahedron(double edge_m) {
  requireAbove("formation.tetrahedron.edge_m", edge_m, 0.0, 1e4);
  const double a = edge_m;
  const double rc = a / std::sqrt(3.0);         // circumradius of the base triangle
  const double h = a * std::sqrt(2.0 / 3.0);    // height
  std::vector<Vec3> p;
  for (int k = 0; k < 3; ++k) {
    const double ang = 2.0 * kPi * k / 3.0;
    p.emplace_back(rc * std::cos(ang), rc * std::sin(ang), 0.25 * h);  // base below (NED +z)
  }
  p.emplace_back(0.0, 0.0, -0.75 * h);  // apex up
  return fromNominal(std::move(p), {{0, 1}, {1, 2}, {2, 0}, {0, 3}, {1, 3}, {2, 3}});
}

Formation Formation::ring(int num_agents, double spacing_m) {
  if (num_agents < 3 || num_agents > 100000) {
    std::ostringstream os;
    os << "formation.ring.num_agents = " << num_agents << " is out of range [3, 100000]";
    throw ParamError(os.str());
  }
  requireAbove("formation.ring.spacing_m", spacing_m, 0.0, 1e4);
  const int n = num_agents;
  const double R = spacing_m / (2.0 * std::sin(kPi / n));
  std::vector<Vec3> p;
  p.reserve(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) {
    const double ang = 2.0 * kPi * k / n;
    p.emplace_back(R * std::cos(ang), R * std::sin(ang), 0.0);
  }
  std::set<std::pair<int, int>> seen;
  std::vector<std::pair<int, int>> pairs;
  for (int step = 1; step <= 2; ++step) {
    for (int k = 0; k < n; ++k) {
      const int a = k, b = (k + step) % n;
      const std::pair<int, int> key(std::min(a, b), std::max(a, b));
      if (a != b && seen.insert(key).second) pairs.emplace_back(a, b);
    }
  }
  return fromNominal(std::move(p), pairs);
}

Formation Formation::grid(int num_agents, double spacing_m) {
  if (num_agents < 1 || num_agents > 100000) {
    std::ostringstream os;
    os << "formation.grid.num_agents = " << num_agents << " is out of range [1, 100000]";
    throw ParamError(os.str());
  }
  requireAbove("formation.grid.spacing_m", spacing_m, 0.0, 1e4);
  const int n = num_agents;
  const int cols = static_cast<int>(std::ceil(std::sqrt(static_cast<double>(n)) - 1e-12));
  const int rows = (n + cols - 1) / cols;
  auto idx = [&](int r, int c) { return (r < 0 || c < 0 || c >= cols || r * cols + c >= n)
                                            ? -1 : r * cols + c; };
  std::vector<Vec3> p;
  p.reserve(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) {
    p.emplace_back(((k / cols) - 0.5 * (rows - 1)) * spacing_m,
                   ((k % cols) - 0.5 * (cols - 1)) * spacing_m, 0.0);
  }
  std::vector<std::pair<int, int>> pairs;
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const int a = idx(r, c);
      if (a < 0) continue;
      const int east = idx(r, c + 1), south = idx(r + 1, c), se = idx(r + 1, c + 1);
      if (east >= 0) pairs.emplace_back(a, east);
      if (south >= 0) pairs.emplace_back(a, south);
      if (se >= 0) pairs.emplace_back(a, se);
      if (east >= 0 && south >= 0) pairs.emplace_back(east, south);  // anti-diagonal
    }
  }
  return fromNominal(std::move(p), pairs);
}

}  // namespace core
}  // namespace swarm_teleop
