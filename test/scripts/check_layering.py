#!/usr/bin/python3
"""The layering of the C++ code (docs/architecture.md, "Layers of code"), checked on the sources
and on the build's declarations.

    check_layering.py PACKAGE_DIR JUNIT_XML_OUT

Every folder of src/, sim/, nodes/ and include/ that holds C++ belongs to one layer of LAYERS
(a file can be a layer of its own, e.g. the ROS-free viz_geometry among the adapters; the most
specific entry wins). Each layer names the project layers it may include and the outside
headers it may use; the standard C++ library and POSIX headers are allowed everywhere. The
rules, one JUnit testcase each:
  every_folder_has_a_layer   a new folder of C++ must be given a layer here first;
  <layer>_includes           each #include of the layer's files is allowed by its row;
  build_declares_includes    the CMake target that compiles a file (or, for a header, its layer's
                             library) links, directly or through its dependencies, the library
                             of every project layer the file includes: nothing compiles only
                             because a header happens to be header-only.
Dependencies point one way: core <- {stack, wire} <- config <- {sim, nodes}; wire <- links <-
{sim_lcm, nodes}; core <- frames <- {viz_geometry, adapters, render}; nobody includes nodes/. test_check_layering.py breaks each rule on a copy of
the tree and checks that this script fails with the rule named (the test of the test).
"""
import os
import re
import sys
from xml.sax.saxutils import escape

ROS_EXT = r"(ros|rosbag|tf2|tf2_ros|tf2_geometry_msgs|geometry_msgs|nav_msgs|sensor_msgs|std_msgs|visualization_msgs|" \
          r"diagnostic_msgs|diagnostic_updater|dynamic_reconfigure|rosgraph_msgs|xmlrpcpp)/"
# layer: (paths, project layers it may include, outside headers it may include (regex), library)
LAYERS = {
    "core": (["include/swarm_teleop/core", "src/core"], [], r"Eigen/", "swarm_teleop_core"),
    "stack": (["include/swarm_teleop/stack", "src/stack"], ["core"], r"Eigen/", "swarm_teleop_stack"),
    "wire": (["include/swarm_teleop/wire"], ["core"], r"Eigen/", "swarm_teleop_wire"),
    "config": (["include/swarm_teleop/config", "src/config"], ["core", "stack", "wire"], r"(Eigen|yaml-cpp)/",
               "swarm_teleop_config"),
    "links": (["include/swarm_teleop/links", "src/links"], ["core", "wire", "lcm_types"], r"lcm/",
              "swarm_teleop_links"),
    "sim": (["sim/include/swarm_teleop/sim", "sim/src"], ["core", "stack", "wire", "config"],
            r"(Eigen/|yaml-cpp/|btBulletDynamicsCommon\.h)", "swarm_teleop_sim"),
    "sim_lcm": (["sim/include/swarm_teleop/sim/lcm", "sim/lcm"],
                ["core", "stack", "wire", "config", "sim", "links", "lcm_types"], r"lcm/", "swarm_teleop_sim_lcm"),
    "sim_python": (["sim/python"], ["core", "stack", "wire", "config", "sim"], r"(Eigen/|pybind11/)", None),
    "sim_tools": (["sim/tools"], ["core", "stack", "wire", "config", "sim", "links", "sim_lcm", "lcm_types"],
                  r"(lcm/|btBulletDynamicsCommon\.h)", None),
    "frames": (["include/swarm_teleop/adapters/frames.hpp"], ["core"], r"Eigen/", "swarm_teleop_frames"),
    "viz_geometry": (["include/swarm_teleop/adapters/viz_geometry.hpp", "src/adapters/viz_geometry.cpp"], ["core", "frames"],
                     r"Eigen/", "swarm_teleop_viz_geometry"),
    "adapters": (["include/swarm_teleop/adapters", "src/adapters"], ["core", "frames", "viz_geometry", "ros_msgs"],
                 r"(Eigen/|%s)" % ROS_EXT, "swarm_teleop_adapters"),
    "ros": (["include/swarm_teleop/ros", "src/ros"], ["core", "ros_msgs"], ROS_EXT, "swarm_teleop_ros"),
    "node_support": (["include/swarm_teleop/ros/node_support.hpp", "src/ros/node_support.cpp",
                      "include/swarm_teleop/ros/node_lcm.hpp", "src/ros/node_lcm.cpp",
                      "include/swarm_teleop/ros/lockstep_clock.hpp", "src/ros/lockstep_clock.cpp"],
                     ["core", "stack", "wire", "config", "links", "adapters", "ros", "ros_msgs", "lcm_types"],
                     r"(lcm/|%s)" % ROS_EXT, "swarm_teleop_node_support"),
    "nodes": (["nodes"], ["core", "stack", "wire", "config", "links", "frames", "adapters", "viz_geometry", "ros",
                          "node_support", "ros_msgs", "lcm_types"], r"(Eigen/|lcm/|%s)" % ROS_EXT,
              "swarm_teleop_node_support"),
    "render": (["include/swarm_teleop/render", "src/render"], ["core", "frames", "viz_geometry"], r"(Eigen/|GL/|png\.h)",
               "swarm_teleop_render"),
    "render_ros": (["src/render/ros"], ["core", "frames", "viz_geometry", "render", "adapters", "ros_msgs"],
                   r"(Eigen/|%s)" % ROS_EXT, "swarm_teleop_render_bag"),
    "tools": (["src/tools"], ["core", "stack", "wire", "config", "sim", "render", "viz_geometry"], r"(Eigen/|yaml-cpp/)",
              None),
}
# Included but not folders of C++ sources: the generated ROS messages and dynamic_reconfigure
# configs (swarm_teleop/Name.h) and the generated LCM types (swarm_teleop_lcm/name_t.hpp).
GENERATED = {"ros_msgs": (r"swarm_teleop/[A-Z][A-Za-z]*\.h$", None),
             "lcm_types": (r"swarm_teleop_lcm/[a-z_]+\.hpp$", "swarm_teleop_lcm_types")}
# The standard library (no extension) and POSIX / C headers: allowed in every layer.
STD = re.compile(r"^([a-z_]+|[a-z]+\.h|(sys|arpa|netinet)/[a-z_]+\.h)$")
INCLUDE = re.compile(r'^\s*#\s*include\s*([<"])([^>"]+)[>"]', re.M)
SOURCES = (".cpp", ".hpp", ".h")


def cxx_files(pkg):
    for top in ("src", "sim", "nodes", "include"):
        for d, _, names in os.walk(os.path.join(pkg, top)):
            for n in sorted(names):
                if n.endswith(SOURCES):
                    yield os.path.relpath(os.path.join(d, n), pkg)


def layer_of(path):
    """The most specific LAYERS entry holding path, or None."""
    best, depth = None, -1
    for name, (paths, _, _, _) in LAYERS.items():
        for p in paths:
            if (path == p or path.startswith(p + "/")) and len(p) > depth:
                best, depth = name, len(p)
    return best


def header_layer(inc, includer, pkg):
    """The project layer an #include names ("" for a project header in no layer), or None for
    an outside header."""
    for name, (pattern, _) in GENERATED.items():
        if re.match(pattern, inc):
            return name
    if inc.startswith("swarm_teleop/"):
        root = "sim/include" if inc.startswith("swarm_teleop/sim/") else "include"
        return layer_of(os.path.join(root, inc)) or ""
    beside = os.path.normpath(os.path.join(os.path.dirname(includer), inc))
    if os.path.exists(os.path.join(pkg, beside)):  # a header beside the includer ("uav_layers.hpp")
        return layer_of(beside) or ""
    return None


def check_includes(pkg, files):
    """layer -> list of offending 'file:line: #include' strings; and file -> project layers used."""
    bad, used = {name: [] for name in LAYERS}, {}
    for f in files:
        layer = layer_of(f)
        if layer is None:
            continue
        _, allowed, ext, _ = LAYERS[layer]
        text = open(os.path.join(pkg, f), encoding="utf-8", errors="replace").read()
        used[f] = set()
        for m in INCLUDE.finditer(text):
            inc = m.group(2)
            line = text.count("\n", 0, m.start()) + 1
            target = header_layer(inc, f, pkg)
            if target == "":
                bad[layer].append("%s:%d: #include %s (no layer has this header)" % (f, line, inc))
            elif target is not None:
                used[f].add(target)
                if target != layer and target not in allowed:
                    bad[layer].append("%s:%d: #include %s (layer %s may not include %s)" % (f, line, inc, layer, target))
            elif not STD.match(inc) and not re.match(ext, inc):
                bad[layer].append("%s:%d: #include <%s> (an outside header layer %s may not use)" % (f, line, inc, layer))
    return bad, used


def cmake_text(pkg):
    texts = [open(os.path.join(pkg, "CMakeLists.txt")).read()]
    cm = os.path.join(pkg, "cmake")
    for n in sorted(os.listdir(cm)) if os.path.isdir(cm) else []:
        if n.endswith(".cmake"):
            texts.append(open(os.path.join(cm, n)).read())
    text = "\n".join(texts)
    text = re.sub(r"#[^\n]*", "", text)
    return text.replace("${PROJECT_SOURCE_DIR}/", "").replace("${SWARM_TELEOP_LCM_ROOT}/", "")


def cmake_calls(text, command):
    for m in re.finditer(r"\b%s\s*\(([^)]*)\)" % command, text):
        yield m.group(1).split()


def parse_cmake(pkg):
    """(target -> set of source files, target -> set of linked targets)."""
    text = cmake_text(pkg)
    globs = {}
    for args in cmake_calls(text, "file"):
        if args and args[0] == "GLOB":
            pats = [a for a in args[2:] if a != "CONFIGURE_DEPENDS"]
            found = set()
            for pat in pats:
                d, suffix = os.path.dirname(pat), os.path.basename(pat).replace("*", "")
                if os.path.isdir(os.path.join(pkg, d)):
                    found |= {os.path.join(d, n) for n in os.listdir(os.path.join(pkg, d)) if n.endswith(suffix)}
            globs[args[1]] = found
    for args in cmake_calls(text, "list"):
        if len(args) > 2 and args[0] == "REMOVE_ITEM" and args[1] in globs:
            globs[args[1]] -= set(args[2:])
    sources, links = {}, {}
    for cmd in ("add_library", "add_executable", "pybind11_add_module"):
        for args in cmake_calls(text, cmd):
            files = set()
            for a in args[1:]:
                v = re.match(r"\$\{(\w+)\}$", a)
                files |= globs.get(v.group(1), set()) if v else ({a} if a.endswith(SOURCES) else set())
            sources.setdefault(args[0], set()).update(files)
    for args in cmake_calls(text, "target_link_libraries"):
        links.setdefault(args[0], set()).update(a for a in args[1:] if a.startswith(("swarm_teleop", "${")))
    return sources, links


def closure(target, links):
    seen, todo = {target}, [target]
    while todo:
        for t in links.get(todo.pop(), ()):
            if t not in seen:
                seen.add(t)
                todo.append(t)
    return seen


def check_declared(pkg, used):
    sources, links = parse_cmake(pkg)
    library = {name: row[3] for name, row in LAYERS.items()}
    library.update({name: lib for name, (_, lib) in GENERATED.items()})
    compiled_by = {}
    for t, files in sources.items():
        for f in files:
            compiled_by.setdefault(f, set()).add(t)
    bad = []
    for f, layers in sorted(used.items()):
        own = layer_of(f)
        targets = compiled_by.get(f) or ({library[own]} if library[own] else set())
        if not f.endswith(".cpp"):
            targets = {library[own]} if library[own] else targets
        for t in sorted(targets):
            reach = closure(t, links)
            for L in sorted(layers):
                lib = library.get(L)
                if lib and L != own and lib not in reach:
                    bad.append("%s: includes layer %s, but its target %s does not link %s" % (f, L, t, lib))
    return bad


def junit(out, cases):
    body = "".join('<testcase classname="layering" name="%s">%s</testcase>' %
                   (n, '<failure message="%s">%s</failure>' % (escape(msg.splitlines()[0], {'"': "&quot;"}), escape(msg))
                    if msg else "") for n, msg in cases)
    fails = sum(1 for _, m in cases if m)
    with open(out, "w") as f:
        f.write('<?xml version="1.0"?>\n<testsuite name="layering" tests="%d" failures="%d" errors="0">%s</testsuite>\n'
                % (len(cases), fails, body))
    return fails


def main(pkg, out):
    files = list(cxx_files(pkg))
    cases = []
    orphans = sorted({os.path.dirname(f) for f in files if layer_of(f) is None})
    cases.append(("every_folder_has_a_layer", "\n".join("%s: no layer (add it to LAYERS in %s)" %
                                                        (d, os.path.basename(__file__)) for d in orphans)))
    bad, used = check_includes(pkg, files)
    for name in LAYERS:
        n = sum(1 for f in files if layer_of(f) == name)
        cases.append(("%s_includes" % name, "\n".join(bad[name]) if n else "no file of layer %s found: the tree moved?" % name))
    cases.append(("build_declares_includes", "\n".join(check_declared(pkg, used))))
    for n, msg in cases:
        print("layering: %s: %s" % (n, "OK" if not msg else "FAILED\n  " + msg.replace("\n", "\n  ")))
    os.makedirs(os.path.dirname(os.path.abspath(out)), exist_ok=True)
    return 1 if junit(out, cases) else 0


def print_graph(pkg):
    """The project's link graph as the build declares it: one line per target, its direct links."""
    _, links = parse_cmake(pkg)
    for t in sorted(links):
        deps = sorted(d for d in links[t] if d.startswith("swarm_teleop") and d != t)
        if t.startswith(("swarm_teleop", "sim_node", "scenario_runner", "core_demo", "snapshot_renderer", "uav_stack")) \
                and deps:
            print("%-28s -> %s" % (t, ", ".join(d.replace("swarm_teleop_", "") for d in deps)))


if __name__ == "__main__":
    if len(sys.argv) == 3 and sys.argv[1] == "--graph":
        sys.exit(print_graph(sys.argv[2]))
    if len(sys.argv) != 3:
        sys.exit("usage: check_layering.py PACKAGE_DIR JUNIT_XML_OUT | check_layering.py --graph PACKAGE_DIR")
    sys.exit(main(sys.argv[1], sys.argv[2]))
