"""run(): the Python unittest scripts' runner, writing the JUnit XML that catkin and colcon read.

    sys.exit(unittest_junit.run("SUITE", [TestCaseClass, ...], "out.xml"))

Every test method becomes one <testcase classname="SUITE.Class" name="test_...">; a failure or an
error gives it a <failure> with the last line of its traceback as message and the traceback as text.
"""
import os
import unittest
from xml.sax.saxutils import escape, quoteattr


def run(suite_name, classes, junit_path):
    """Runs every test of CLASSES (verbose, to stdout), writes JUNIT_PATH, returns 0 when all passed, else 1."""
    suite = unittest.TestSuite([t for c in classes for t in unittest.defaultTestLoader.loadTestsFromTestCase(c)])
    tests = list(suite)  # before the run, which empties the suite
    result = unittest.TextTestRunner(verbosity=2).run(suite)
    bad = {id(t): tb for t, tb in result.failures + result.errors}
    os.makedirs(os.path.dirname(os.path.abspath(junit_path)), exist_ok=True)
    lines = []
    for t in tests:
        cls, name = t.id().split(".")[-2:]
        head = '  <testcase classname=%s name=%s' % (quoteattr("%s.%s" % (suite_name, cls)), quoteattr(name))
        if id(t) in bad:
            tb = bad[id(t)].strip()
            lines.append('%s><failure message=%s>%s</failure></testcase>' % (head, quoteattr(tb.splitlines()[-1]),
                                                                               escape(tb)))
        else:
            lines.append(head + "/>")
    with open(junit_path, "w") as f:
        f.write('<?xml version="1.0" encoding="UTF-8"?>\n<testsuite name=%s tests="%d" failures="%d" errors="0">\n'
                % (quoteattr(suite_name), len(tests), len(bad)))
        f.write("\n".join(lines) + "\n</testsuite>\n")
    return 0 if result.wasSuccessful() else 1
