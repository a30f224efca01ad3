"""JUnit output of the campaign tests (test_network_campaign.py, test_montecarlo_campaign.py):
named checks run one by one, a crashing check counted as its failure, one testcase each."""
import os
import time
import xml.etree.ElementTree as ET


def run_checks(cases, checks):
    """Appends (name, failure message or None, seconds) to `cases` for each (name, fn) of
    `checks`; fn returns None when the check holds, else the failure message."""
    for name, fn in checks:
        t = time.time()
        try:
            msg = fn()
        except Exception as e:  # noqa: BLE001 -- a crash of the check is its failure
            msg = "%s: %s" % (type(e).__name__, e)
        cases.append((name, msg, time.time() - t))


def write_suite(suite_name, cases, xml_out, t0):
    """Prints one line per case and writes the JUnit file; returns the number of failures."""
    failures = sum(1 for _, m, _ in cases if m)
    suite = ET.Element("testsuite", {"name": suite_name, "tests": str(len(cases)), "failures": str(failures),
                                     "errors": "0", "time": "%.3f" % (time.time() - t0)})
    for name, msg, dt in cases:
        tc = ET.SubElement(suite, "testcase", {"classname": suite_name, "name": name, "time": "%.3f" % dt})
        if msg:
            ET.SubElement(tc, "failure", {"message": msg[:500]})
        print("%s %s%s" % ("FAIL" if msg else "ok  ", name, (": " + msg) if msg else ""))
    os.makedirs(os.path.dirname(os.path.abspath(xml_out)), exist_ok=True)
    ET.ElementTree(suite).write(xml_out, encoding="utf-8", xml_declaration=True)
    return failures
