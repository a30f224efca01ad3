#!/usr/bin/python3
"""The test of the layering test: check_layering.py passes on the tree as it is, and fails,
naming the rule and the offending file, on copies of the tree in which one rule is broken:
the core including the simulator, the stack including ROS, the wire types including LCM, the
links including the simulator, a node including the simulator, the simulator including ROS,
the renderer including the ROS adapters, a layer including nodes/, a new folder of C++ with no
layer, and a dependency that the build does not declare (the configuration's link to the wire
types removed from CMakeLists.txt).

    test_check_layering.py PACKAGE_SOURCE_DIR JUNIT_XML_OUT
"""
import os
import shutil
import subprocess
import sys
import tempfile
import unittest
import xml.etree.ElementTree as ET

import unittest_junit  # test/scripts

PKG = os.path.abspath(sys.argv[1]) if len(sys.argv) > 1 else os.getcwd()
CHECK = os.path.join(PKG, "test", "scripts", "check_layering.py")
TREE = ("CMakeLists.txt", "cmake", "include", "src", "sim", "nodes")


def run_check(pkg):
    out = os.path.join(pkg, "layering.xml")
    p = subprocess.run([sys.executable, CHECK, pkg, out], capture_output=True, text=True)
    failed = {c.get("name") for c in ET.parse(out).getroot() if c.find("failure") is not None}
    return p.returncode, failed, p.stdout


class BrokenTree(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="layering_")
        for t in TREE:
            src = os.path.join(PKG, t)
            (shutil.copytree if os.path.isdir(src) else shutil.copy)(src, os.path.join(self.tmp, t))

    def tearDown(self):
        shutil.rmtree(self.tmp)

    def prepend(self, rel, line):
        path = os.path.join(self.tmp, rel)
        with open(path) as f:
            text = f.read()
        with open(path, "w") as f:
            f.write(line + "\n" + text)

    def assert_fails(self, rule, needle):
        rc, failed, out = run_check(self.tmp)
        self.assertNotEqual(rc, 0, "check_layering.py passed a broken tree:\n" + out)
        # The include rule, and with it (when the include crosses to a layer the target does not
        # link) the build's declaration: nothing else.
        self.assertIn(rule, failed, "expected the rule %s to fail:\n%s" % (rule, out))
        self.assertLessEqual(failed, {rule, "build_declares_includes"}, "other rules failed too:\n%s" % out)
        self.assertIn(needle, out, "the failure does not name %s:\n%s" % (needle, out))

    def test_intact_tree_passes(self):
        rc, failed, out = run_check(self.tmp)
        self.assertEqual((rc, failed), (0, set()), out)

    def test_core_including_the_simulator(self):
        self.prepend("src/core/pspm.cpp", '#include "swarm_teleop/sim/plant.hpp"')
        self.assert_fails("core_includes", "src/core/pspm.cpp:1")

    def test_core_including_eigen_is_fine_but_ros_is_not(self):
        self.prepend("include/swarm_teleop/core/common.hpp", "#include <ros/ros.h>")
        self.assert_fails("core_includes", "include/swarm_teleop/core/common.hpp:1")

    def test_stack_including_ros(self):
        self.prepend("src/stack/master_side.cpp", "#include <ros/time.h>")
        self.assert_fails("stack_includes", "src/stack/master_side.cpp:1")

    def test_wire_including_lcm(self):
        self.prepend("include/swarm_teleop/wire/samples.hpp", '#include "swarm_teleop/links/lcm_link.hpp"')
        self.assert_fails("wire_includes", "layer wire may not include links")

    def test_links_including_the_simulator(self):
        self.prepend("src/links/channels.cpp", '#include "swarm_teleop/sim/plant.hpp"')
        self.assert_fails("links_includes", "src/links/channels.cpp:1")

    def test_lockstep_participant_including_ros(self):
        self.prepend("src/links/lockstep_participant.cpp", "#include <ros/time.h>")
        self.assert_fails("links_includes", "src/links/lockstep_participant.cpp:1")

    def test_node_including_the_simulator(self):
        self.prepend("nodes/vp_node.cpp", '#include "swarm_teleop/sim/plant.hpp"')
        self.assert_fails("nodes_includes", "nodes/vp_node.cpp:1")

    def test_simulator_including_ros(self):
        self.prepend("sim/src/plant.cpp", "#include <ros/ros.h>")
        self.assert_fails("sim_includes", "sim/src/plant.cpp:1")

    def test_renderer_including_the_ros_adapters(self):
        self.prepend("src/render/camera.cpp", '#include "swarm_teleop/adapters/ros_conversions.hpp"')
        self.assert_fails("render_includes", "layer render may not include adapters")

    def test_including_a_node(self):
        self.prepend("src/ros/params.cpp", '#include "../../nodes/uav_layers.hpp"')
        self.assert_fails("ros_includes", "layer ros may not include nodes")

    def test_new_folder_without_a_layer(self):
        os.makedirs(os.path.join(self.tmp, "src", "planner"))
        with open(os.path.join(self.tmp, "src", "planner", "planner.cpp"), "w") as f:
            f.write('#include "swarm_teleop/core/common.hpp"\n')
        self.assert_fails("every_folder_has_a_layer", "src/planner: no layer")

    def test_undeclared_dependency(self):
        path = os.path.join(self.tmp, "CMakeLists.txt")
        with open(path) as f:
            text = f.read()
        old = "swarm_teleop_config PUBLIC swarm_teleop_core swarm_teleop_stack swarm_teleop_wire"
        self.assertIn(old, text, "CMakeLists.txt changed: update this test")
        with open(path, "w") as f:
            f.write(text.replace(old, "swarm_teleop_config PUBLIC swarm_teleop_core swarm_teleop_stack"))
        self.assert_fails("build_declares_includes", "does not link swarm_teleop_wire")


if __name__ == "__main__":
    sys.exit(unittest_junit.run("check_layering", [BrokenTree], sys.argv[2] if len(sys.argv) > 2
                                else "test_check_layering.xml"))
