#!/usr/bin/python3
"""Defaults in one place: the YAML loaders (src/config/*.cpp, sim/src/*.cpp) take every default
from the parameter structs they fill, never from a literal of their own, so that a struct's
default and the file's default cannot disagree (test_loader_defaults checks the values). This
check fails on any `.num("key", 1.5, ...)`, `.integer("key", 3, ...)` or `.flag("key", true)`
whose default is a literal, except the keys of NO_STRUCT: values that only shape what the loader
builds (a generated formation's spacing, an obstacle's geometry), which no struct holds.

    check_loader_defaults.py PACKAGE_DIR JUNIT_XML_OUT
"""
import glob
import os
import re
import sys
from xml.sax.saxutils import escape

NO_STRUCT = {
    ("src/config/system_config.cpp", k) for k in (
        "edge_m", "spacing_m", "count", "yaw_deg",  # the generated formations
        "thickness_m", "center_east_m", "half_length_m", "height_m", "gap_center_east_m",  # a wall
        "z_min_ned_m", "z_max_ned_m")  # a cylinder
} | {("sim/src/scenario.cpp", "uav"), ("sim/src/scenario.cpp", "duration_s")}  # a fault's target, its length
CALL = re.compile(r'\.(num|integer|flag)\("([A-Za-z_]+)",\s*(-?[0-9][0-9.e+-]*|true|false)\s*[,)]')


def main(pkg, out):
    bad = []
    files = sorted(glob.glob(os.path.join(pkg, "src/config/*.cpp")) + glob.glob(os.path.join(pkg, "sim/src/*.cpp")))
    for path in files:
        rel = os.path.relpath(path, pkg)
        text = open(path).read()
        for m in CALL.finditer(text):
            if (rel, m.group(2)) not in NO_STRUCT:
                line = text.count("\n", 0, m.start()) + 1
                bad.append("%s:%d: key %s has the literal default %s: take it from the struct it fills"
                           % (rel, line, m.group(2), m.group(3)))
    msg = "\n".join(bad)
    print("loader_defaults: %s (%d files)" % ("OK" if not bad else "FAILED\n  " + msg.replace("\n", "\n  "), len(files)))
    os.makedirs(os.path.dirname(os.path.abspath(out)), exist_ok=True)
    with open(out, "w") as f:
        f.write('<?xml version="1.0"?>\n<testsuite name="loader_defaults" tests="1" failures="%d" errors="0">'
                '<testcase classname="loader_defaults" name="no_literal_defaults">%s</testcase></testsuite>\n'
                % (1 if bad else 0, '<failure message="literal defaults">%s</failure>' % escape(msg) if bad else ""))
    return 1 if bad or not files else 0


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit("usage: check_loader_defaults.py PACKAGE_DIR JUNIT_XML_OUT")
    sys.exit(main(sys.argv[1], sys.argv[2]))
