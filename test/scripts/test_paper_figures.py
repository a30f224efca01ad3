#!/usr/bin/python3
"""Test of scripts/paper_figures.py (docs/pictures.md): the paper's figures from a run.

    test_paper_figures.py PATH_TO_scenario_runner PACKAGE_SOURCE_DIR JUNIT_XML_OUT
    env PAPER_FIGURES_BAG=/path/to/flight.bag   (optional: also the ROS flight bag)

Runs scenario_runner on square_passage (full length, it takes about a second) and on
tetrahedron_ground_obstacle (12 s), then paper_figures.py on each, and checks:
  * every PNG exists, is a valid PNG (signature, IHDR, decodable) of the expected pixel size
    (figure size x 150 dpi), is not blank (grey-level variance, share of non-white pixels) and
    stays under 200 kB;
  * figures.json's numbers agree with the run's own summary.json: min inter-UAV distance and max
    VP-UAV tracking error to 1e-6 relative (the runner samples both at its 100 Hz log ticks),
    min E(k) not below the runner's (2.5 kHz) minimum and within 0.005 J of it, the final
    int f^T qdot within 5 % (+2 mJ; trapezoid of the 100 Hz rows), the filter RMS within 5 %;
    the start centroid is the scenario's start_ned_m (frame check);
  * errors exit 2 with a message naming the offender: missing log.csv, a missing column, a missing
    bag, a bag without the needed topics, a bad command line;
  * with PAPER_FIGURES_BAG: the bag's figures (no Fig. 4, said so), numbers against the
    flight_report.json / flight_truth.json beside the bag, the ENU->NED conversion (start centroid).
    Without it those cases are reported as skipped, not passed.
Each check is one JUnit testcase. Exit 1 on any failure or error.
"""
import json
import os
import shutil
import struct
import subprocess
import sys
import tempfile
import time
import unittest
import xml.etree.ElementTree as ET
import zlib
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from checks import check  # noqa: E402  (test/scripts/checks.py: raises also under python -O)

TIMEOUT_S = 120
FIGS = ("fig4_filter.png", "fig7_teleop.png", "fig8_tracking.png", "fig9_trajectories.png", "energy.png")
# Pixel sizes at 150 dpi (figsize in scripts/swarm_figures/plots.py and fig9.py); Fig. 9's height follows the trajectories' extent.
SIZES = {"fig4_filter.png": (1350, 1200), "fig7_teleop.png": (1350, 1950), "fig8_tracking.png": (1350, 675),
         "energy.png": (1350, 900), "fig9_trajectories.png": (1500, None)}
MAX_BYTES = 200 * 1024

RUNNER = PKG = None
TMP = None
RUNS = {}  # name -> (run dir, figures dir, paper_figures stdout, stderr)


def script():
    return os.path.join(PKG, "scripts", "paper_figures.py")


def figures_cmd(*args):
    p = subprocess.run(["/usr/bin/python3", script()] + list(args), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                       universal_newlines=True, timeout=TIMEOUT_S)
    return p.returncode, p.stdout, p.stderr


def runner_run(name, scenario, *args):
    d = os.path.join(TMP, name)
    p = subprocess.run([RUNNER, "--scenario", os.path.join(PKG, "config", "scenarios", scenario), "--out", d,
                        "--quiet"] + list(args), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                       universal_newlines=True, timeout=TIMEOUT_S)
    if p.returncode != 0:
        raise RuntimeError("scenario_runner %s exited %d: %s" % (scenario, p.returncode, p.stderr.strip()))
    out = os.path.join(TMP, name + "_fig")
    rc, so, se = figures_cmd("--runner", d, "--out", out)
    RUNS[name] = (d, out, rc, so, se)


def read_png(path):
    """(width, height, colour type, grey array in [0, 1]) of a PNG, decoded with matplotlib."""
    with open(path, "rb") as f:
        data = f.read()
    check(data[:8] == b"\x89PNG\r\n\x1a\n", "%s: not a PNG signature" % path)
    length, ctype = struct.unpack(">I4s", data[8:16])
    check(ctype == b"IHDR" and length == 13, "%s: first chunk is not IHDR" % path)
    w, h, depth, colour = struct.unpack(">IIBB", data[16:26])
    crc = struct.unpack(">I", data[29:33])[0]
    check(crc == zlib.crc32(data[12:29]) & 0xffffffff, "%s: IHDR CRC mismatch" % path)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.image as mpimg
    img = mpimg.imread(path)
    check(img.shape[0] == h and img.shape[1] == w, "%s: decoded %s, IHDR says %dx%d" % (path, img.shape, w, h))
    grey = img[..., :3].mean(axis=2) if img.ndim == 3 else img
    return w, h, colour, grey


def load(path):
    with open(path) as f:
        return json.load(f)


def rel(a, b):
    return abs(a - b) / max(abs(b), 1e-12)


def check_pngs(tc, out, expect):
    """Each PNG exists, is valid, has the expected size, is not blank and is within the budget."""
    for f in expect:
        path = os.path.join(out, f)
        tc.assertTrue(os.path.isfile(path), "%s missing" % f)
        size = os.path.getsize(path)
        w, h, _, grey = read_png(path)
        want_w, want_h = SIZES[f]
        tc.assertEqual(w, want_w, "%s: width %d px, expected %d" % (f, w, want_w))
        if want_h is None:
            tc.assertTrue(400 <= h <= 2400, "%s: height %d px out of [400, 2400]" % (f, h))
        else:
            tc.assertEqual(h, want_h, "%s: height %d px, expected %d" % (f, h, want_h))
        var, ink = float(grey.var()), float((grey < 0.9).mean())
        print("    %-22s %4d x %4d px, %6.1f kB, grey variance %.4f, non-white %.1f %%" % (
            f, w, h, size / 1024.0, var, 100 * ink))
        tc.assertGreater(var, 0.01, "%s looks blank (grey variance %.5f)" % (f, var))
        tc.assertGreater(ink, 0.02, "%s looks blank (%.2f %% non-white pixels)" % (f, 100 * ink))
        tc.assertLess(size, MAX_BYTES, "%s is %.0f kB (budget %d kB)" % (f, size / 1024.0, MAX_BYTES // 1024))


class RunnerFigures(unittest.TestCase):
    """The figures of a scenario_runner run and their numbers against summary.json."""

    def check_run(self, name):
        self.assertIn(name, RUNS, "the run was not made (see main(): scenario_runner or paper_figures.py failed)")
        d, out, rc, so, se = RUNS[name]
        self.assertEqual(rc, 0, "paper_figures.py exited %d: %s" % (rc, se.strip()))
        return d, out

    def check_pngs(self, name, expect=FIGS):
        _, out = self.check_run(name)
        check_pngs(self, out, expect)

    def check_numbers(self, name):
        d, out = self.check_run(name)
        fj, sj = load(os.path.join(out, "figures.json")), load(os.path.join(d, "summary.json"))
        print("    %s: figures.json vs summary.json" % name)
        for key in ("min_interdistance_m", "max_tracking_error_m", "min_energy_reservoir_J", "master_energy_in_J",
                    "cf_rms_error_deg"):
            print("      %-24s %.9g vs %.9g (rel %.2e)" % (key, fj[key], sj[key], rel(fj[key], sj[key])))
        self.assertLess(rel(fj["min_interdistance_m"], sj["min_interdistance_m"]), 1e-6)
        self.assertLess(rel(fj["max_tracking_error_m"], sj["max_tracking_error_m"]), 1e-6)
        self.assertAlmostEqual(fj["max_tracking_error_m"], max(fj["max_tracking_error_per_uav_m"].values()), 12)
        self.assertGreaterEqual(fj["min_energy_reservoir_J"], sj["min_energy_reservoir_J"] - 1e-9,
                                "the log's min E is below the runner's minimum over every master step")
        self.assertLess(fj["min_energy_reservoir_J"] - sj["min_energy_reservoir_J"], 0.005)
        self.assertLess(abs(fj["master_energy_in_J"] - sj["master_energy_in_J"]),
                        0.05 * abs(sj["master_energy_in_J"]) + 0.002)
        self.assertLess(rel(fj["cf_rms_error_deg"], sj["cf_rms_error_deg"]), 0.05)
        self.assertEqual(fj["num_uavs"], sj["num_uavs"])
        start = sj["params"]["uavs"]["start_ned_m"]
        for k in range(3):
            self.assertAlmostEqual(fj["start_centroid_ned_m"][k], start[k], delta=0.01,
                                   msg="start centroid %s vs start_ned_m %s" % (fj["start_centroid_ned_m"], start))
        self.assertEqual(fj["frame"].split()[0], "NED")
        self.assertIsNotNone(fj["figures"]["fig4_filter.png"])
        return fj, sj

    def test_square_passage_pngs(self):
        self.check_pngs("square")

    def test_square_passage_numbers_match_summary(self):
        fj, _ = self.check_numbers("square")
        inst = fj["instants_s"]
        self.assertTrue(inst["before"] < inst["in"] < inst["after"], "instants %s not ordered" % inst)
        self.assertEqual(fj["formation"], "square")

    def test_tetrahedron_pngs(self):
        self.check_pngs("tetra")

    def test_tetrahedron_numbers_match_summary(self):
        fj, _ = self.check_numbers("tetra")
        self.assertEqual(fj["formation"], "tetrahedron")

    def test_scenario_file_option(self):
        d, _ = self.check_run("square")
        out = os.path.join(TMP, "square_scen_fig")
        rc, so, se = figures_cmd("--runner", d, "--out", out, "--scenario-file",
                                 os.path.join(PKG, "config", "scenarios", "square_passage.yaml"))
        self.assertEqual(rc, 0, se)
        fj = load(os.path.join(out, "figures.json"))
        self.assertTrue(fj["scenario_source"].endswith("square_passage.yaml"), fj["scenario_source"])


class Errors(unittest.TestCase):
    """Bad inputs: exit status 2 and a message that names the offender."""

    def expect(self, args, needle):
        rc, so, se = figures_cmd(*args)
        self.assertEqual(rc, 2, "exit %d (expected 2) for %s; stderr: %s" % (rc, " ".join(args), se.strip()))
        self.assertIn(needle, se, "stderr does not name %r: %s" % (needle, se.strip()))

    def test_missing_log_csv(self):
        d = os.path.join(TMP, "nolog")
        os.makedirs(d, exist_ok=True)
        shutil.copy(os.path.join(RUNS["square"][0], "summary.json"), d)
        self.expect(["--runner", d, "--out", os.path.join(TMP, "nolog_fig")], "log.csv")

    def test_missing_runner_dir(self):
        self.expect(["--runner", os.path.join(TMP, "no_such_dir"), "--out", os.path.join(TMP, "x")], "no_such_dir")

    def test_missing_column(self):
        src = RUNS["tetra"][0]
        d = os.path.join(TMP, "nocol")
        os.makedirs(d, exist_ok=True)
        shutil.copy(os.path.join(src, "summary.json"), d)
        with open(os.path.join(src, "log.csv")) as f, open(os.path.join(d, "log.csv"), "w") as g:
            header = f.readline().strip().split(",")
            k = header.index("p3_1")
            g.write(",".join(header[:k] + header[k + 1:]) + "\n")
            for n, line in enumerate(f):
                if n > 50:
                    break
                v = line.strip().split(",")
                g.write(",".join(v[:k] + v[k + 1:]) + "\n")
        self.expect(["--runner", d, "--out", os.path.join(TMP, "nocol_fig")], "p3_1")

    def test_missing_bag(self):
        self.expect(["--bag", os.path.join(TMP, "no_such.bag"), "--out", os.path.join(TMP, "x")], "no_such.bag")

    def test_bag_without_topics(self):
        try:
            import rosbag
            from std_msgs.msg import String
        except ImportError as e:
            self.skipTest("rosbag / std_msgs not importable: %s" % e)
        d = os.path.join(TMP, "emptybag")
        os.makedirs(d, exist_ok=True)
        path = os.path.join(d, "flight.bag")
        with rosbag.Bag(path, "w") as b:
            for i in range(3):
                b.write("/uav1/odom_not", String(data="x%d" % i))
        with open(os.path.join(d, "flight_truth.json"), "w") as f:
            json.dump({"scenario": "square_passage", "num_uavs": 4, "sim_time_s": 1.0}, f)
        self.expect(["--bag", path, "--out", os.path.join(TMP, "emptybag_fig")], "/master/state")

    def test_no_input(self):
        self.expect(["--out", os.path.join(TMP, "x")], "--runner")

    def test_missing_out(self):
        self.expect(["--runner", RUNS["square"][0]], "--out")


class BagFigures(unittest.TestCase):
    """A recorded ROS flight bag (PAPER_FIGURES_BAG): skipped when none is given."""

    @classmethod
    def setUpClass(cls):
        cls.bag = os.environ.get("PAPER_FIGURES_BAG", "")
        cls.result = None
        if cls.bag and os.path.isfile(cls.bag):
            cls.out = os.path.join(TMP, "bag_fig")
            t0 = time.monotonic()
            cls.result = figures_cmd("--bag", cls.bag, "--out", cls.out)
            cls.seconds = time.monotonic() - t0

    def setUp(self):
        if not self.bag:
            self.skipTest("PAPER_FIGURES_BAG is not set: no flight bag to plot")
        if not os.path.isfile(self.bag):
            self.skipTest("PAPER_FIGURES_BAG=%s does not exist" % self.bag)
        rc, so, se = self.result
        self.assertEqual(rc, 0, "paper_figures.py --bag exited %d: %s" % (rc, se.strip()))

    def test_bag_pngs(self):
        rc, so, se = self.result
        print("    bag %s plotted in %.1f s" % (self.bag, self.seconds))
        self.assertFalse(os.path.exists(os.path.join(self.out, "fig4_filter.png")), "Fig. 4 from a bag (no truth)")
        self.assertIn("fig4_filter.png", so)
        self.assertIn("no attitude truth", so)
        if os.path.getsize(self.bag) > 5e6:
            self.assertIn("reading bag", se, "no progress line on stderr for a large bag")
        check_pngs(self, self.out, [f for f in FIGS if f != "fig4_filter.png"])

    def test_bag_numbers_match_report(self):
        fj = load(os.path.join(self.out, "figures.json"))
        self.assertIsNone(fj["figures"]["fig4_filter.png"])
        self.assertIsNone(fj["cf_rms_error_deg"])
        ref = fj["reference"]
        d = os.path.dirname(os.path.abspath(self.bag))
        report = os.path.join(d, "flight_report.json")
        if not os.path.isfile(report):
            self.skipTest("no flight_report.json beside the bag")
        rep = load(report)
        print("    bag figures.json vs %s" % report)
        if "master" in rep:
            print("      min E %.6f vs %.6f J, int f^T qdot %.6f vs %.6f J" % (
                fj["min_energy_reservoir_J"], rep["master"]["min_energy_J"], fj["master_energy_in_J"],
                rep["master"]["energy_in_J"]))
            # flight_monitor reads the same /master/state messages.
            self.assertLess(abs(fj["min_energy_reservoir_J"] - rep["master"]["min_energy_J"]), 1e-6)
            self.assertLess(abs(fj["master_energy_in_J"] - rep["master"]["energy_in_J"]), 1e-3)
        for i, v in rep["tracking_error_m"].items():
            got = fj["max_tracking_error_per_uav_m"][i]
            print("      uav%s tracking %.4f vs %.4f m" % (i, got, v))
            # Same pairing rule as flight_monitor, but it pairs only with VPs already delivered to it.
            self.assertLess(abs(got - v), 0.03 * v + 0.002, "uav%s tracking %.4f vs report %.4f" % (i, got, v))
        truth = rep.get("truth", {})
        if "min_interdistance_m" in truth:
            print("      min inter-UAV %.4f (odometry) vs %.4f m (truth)" % (fj["min_interdistance_m"],
                                                                          truth["min_interdistance_m"]))
            self.assertLess(abs(fj["min_interdistance_m"] - truth["min_interdistance_m"]), 0.02)
        self.assertEqual(ref.get("file"), report)

    def test_bag_frame_is_ned(self):
        fj = load(os.path.join(self.out, "figures.json"))
        self.assertEqual(fj["frame"].split()[0], "NED")
        src = fj["scenario_source"]
        start = [-0.0, 0.0, -1.5]
        try:
            import yaml
            with open(src) as f:
                start = (yaml.safe_load(f).get("uavs") or {}).get("start_ned_m", start)
        except (ImportError, OSError):
            pass
        c = fj["start_centroid_ned_m"]
        print("    bag start centroid (NED) %s, scenario start_ned_m %s" % (["%.3f" % v for v in c], start))
        for k in range(3):
            self.assertAlmostEqual(c[k], start[k], delta=0.1, msg="bag start centroid %s vs start_ned_m %s (frame?)"
                                   % (c, start))


class EnuToNed(unittest.TestCase):
    def test_conversion(self):
        import importlib.util
        spec = importlib.util.spec_from_file_location("paper_figures", script())
        m = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(m)
        v = m.enu_to_ned([[1.0, 2.0, 3.0], [-4.0, 5.0, -6.0]])
        self.assertEqual(v.tolist(), [[2.0, 1.0, -3.0], [5.0, -4.0, 6.0]])
        # ENU <-> NED is its own inverse (swap x/y, negate z).
        self.assertEqual(m.enu_to_ned(m.enu_to_ned([0.1, 0.2, 0.3])).tolist(), [0.1, 0.2, 0.3])


# ------------------------------------------------------------------------------------------------
# A JUnit writer over unittest (the layout of test_scenario_runner_cli.py's, plus skipped).

class JUnitResult(unittest.TextTestResult):
    def __init__(self, *a, **k):
        super().__init__(*a, **k)
        self.cases = []  # (classname, name, seconds, kind, message)
        self._t0 = None

    def startTest(self, test):
        self._t0 = time.monotonic()
        super().startTest(test)

    def _add(self, test, kind, msg=None):
        cls, name = test.id().split(".")[-2:]
        self.cases.append((cls, name, time.monotonic() - (self._t0 or time.monotonic()), kind, msg))

    def addSuccess(self, test):
        super().addSuccess(test)
        self._add(test, "ok")

    def addFailure(self, test, err):
        super().addFailure(test, err)
        self._add(test, "failure", self._exc_info_to_string(err, test))

    def addError(self, test, err):
        super().addError(test, err)
        self._add(test, "error", self._exc_info_to_string(err, test))

    def addSkip(self, test, reason):
        super().addSkip(test, reason)
        self._add(test, "skipped", reason)


def write_junit(cases, path):
    count = {k: sum(1 for c in cases if c[3] == k) for k in ("failure", "error", "skipped")}
    suite = ET.Element("testsuite", {"name": "paper_figures", "tests": str(len(cases)),
                                     "failures": str(count["failure"]), "errors": str(count["error"]),
                                     "skipped": str(count["skipped"]), "time": "%.3f" % sum(c[2] for c in cases)})
    for cls, name, dt, kind, msg in cases:
        tc = ET.SubElement(suite, "testcase", {"classname": "paper_figures.%s" % cls, "name": name,
                                               "time": "%.3f" % dt})
        if kind != "ok":
            el = ET.SubElement(tc, kind, {"message": (msg or "").strip().splitlines()[-1][:200] if msg else ""})
            el.text = msg
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    ET.ElementTree(suite).write(path, encoding="utf-8", xml_declaration=True)
    return count


def main():
    global RUNNER, PKG, TMP
    if len(sys.argv) != 4:
        print(__doc__, file=sys.stderr)
        return 2
    RUNNER, PKG, junit = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2]), sys.argv[3]
    TMP = tempfile.mkdtemp(prefix="paper_figures_test.")
    t0 = time.monotonic()
    setup_error = None
    # The bag cases run where a recorded flight exists: test/scripts/test_ros_flight.sh calls this
    # script after the clean flight with PAPER_FIGURES_BAG set (and the runner cases off); the
    # plain ctest run has no bag and leaves them out instead of reporting them skipped.
    bag_only = os.environ.get("PAPER_FIGURES_BAG_ONLY", "") == "1"
    classes = (BagFigures,) if bag_only else (RunnerFigures, Errors, EnuToNed)
    if os.environ.get("PAPER_FIGURES_BAG") and not bag_only:
        classes += (BagFigures,)
    try:
        if not bag_only:
            runner_run("square", "square_passage.yaml")
            runner_run("tetra", "tetrahedron_ground_obstacle.yaml", "--duration", "12")
    except Exception as e:  # reported as an error of every case that needs the runs
        setup_error = "%s: %s" % (type(e).__name__, e)
    print("runs and figures made in %.1f s%s" % (time.monotonic() - t0, "" if not setup_error else ": " + setup_error))
    suite = unittest.TestSuite()
    loader = unittest.TestLoader()
    for cls in classes:
        suite.addTests(loader.loadTestsFromTestCase(cls))
    runner = unittest.TextTestRunner(verbosity=2, resultclass=JUnitResult, stream=sys.stdout)
    result = runner.run(suite)
    count = write_junit(result.cases, junit)
    shutil.rmtree(TMP, ignore_errors=True)
    print("%d checks, %d failures, %d errors, %d skipped; JUnit: %s" % (
        len(result.cases), count["failure"], count["error"], count["skipped"], junit))
    return 1 if count["failure"] or count["error"] else 0


if __name__ == "__main__":
    sys.exit(main())
