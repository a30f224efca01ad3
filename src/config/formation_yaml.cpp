#include "swarm_teleop/config/formation_yaml.hpp"

#include <vector>

#include "swarm_teleop/core/uav_id.hpp"

namespace swarm_teleop {
namespace config {

namespace {

// Nominal shapes are built at the origin; the altitude shifts them up (NED z = -altitude).
core::Formation atAltitude(core::Formation f, double altitude_m) {
  for (auto& p : f.nominal_positions_ned_m) p.z() -= altitude_m;
  return f;
}

}  // namespace

core::Formation parseFormation(const Node& n) {
  const std::string type = n.getString("type");
  core::Formation f;
  try {
    if (type == "square" || type == "tetrahedron") {
      n.allowOnlyKeys({"name", "type", "edge_m", "altitude_m"});
      const double edge = n.getDouble("edge_m");
      if (!(edge > 0.0 && edge <= 20.0)) n.child("edge_m").fail("must be in (0, 20] m");
      const double alt = n.getDouble("altitude_m", 1.5);
      f = atAltitude(type == "square" ? core::Formation::square(edge)
                                      : core::Formation::tetrahedron(edge),
                     alt);
    } else if (type == "graph") {
      n.allowOnlyKeys({"name", "type", "agents", "edges", "nominal_positions_ned_m"});
      const int agents = n.getInt("agents");
      if (agents < 1 || agents > 100000) n.child("agents").fail("must be in [1, 100000]");
      const Node edges = n.child("edges");
      if (!edges.isSequence()) edges.fail("expected a list of {i, j, desired_m}");
      std::vector<core::Edge> es;
      for (std::size_t k = 0; k < edges.size(); ++k) {
        const Node e = edges.at(k);
        e.allowOnlyKeys({"i", "j", "desired_m"});
        core::Edge edge;
        const core::UavId id_i(e.getInt("i")), id_j(e.getInt("j"));
        if (!id_i.inTeam(agents)) e.child("i").fail("id must be in [1, agents]");
        if (!id_j.inTeam(agents)) e.child("j").fail("id must be in [1, agents]");
        edge.i = id_i.indexInt();
        edge.j = id_j.indexInt();
        edge.desired_m = e.getDouble("desired_m");
        es.push_back(edge);
      }
      std::vector<core::Vec3> nominal;
      if (n.has("nominal_positions_ned_m")) {
        const Node np = n.child("nominal_positions_ned_m");
        if (!np.isSequence() || static_cast<int>(np.size()) != agents)
          np.fail("expected a list of " + std::to_string(agents) + " positions [n, e, d]");
        for (std::size_t k = 0; k < np.size(); ++k) nominal.push_back(np.at(k).asVec3());
      }
      f = core::Formation::fromEdges(agents, es, nominal);
    } else {
      n.child("type").fail("unknown formation type '" + type +
                           "' (allowed: square, tetrahedron, graph)");
    }
  } catch (const core::ParamError& e) {
    n.fail(e.what());
  }
  return f;
}

core::Formation loadFormationFile(const std::string& file) {
  const Node root = Node::loadFile(file);
  root.allowOnlyKeys({"formation"});
  return parseFormation(root.child("formation"));
}

}  // namespace config
}  // namespace swarm_teleop
